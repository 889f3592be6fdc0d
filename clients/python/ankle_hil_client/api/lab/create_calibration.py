from http import HTTPStatus
from typing import Any
from urllib.parse import quote

import httpx

from ... import errors
from ...client import AuthenticatedClient, Client
from ...models.calibration_request import CalibrationRequest
from ...models.calibration_view import CalibrationView
from ...models.error_body import ErrorBody
from ...types import Response


def _get_kwargs(
    id: str,
    *,
    body: CalibrationRequest,
) -> dict[str, Any]:
    headers: dict[str, Any] = {}

    _kwargs: dict[str, Any] = {
        "method": "post",
        "url": "/api/v1/benches/{id}/calibrations".format(
            id=quote(str(id), safe=""),
        ),
    }

    _kwargs["json"] = body.to_dict()

    headers["Content-Type"] = "application/json"

    _kwargs["headers"] = headers
    return _kwargs


def _parse_response(
    *, client: AuthenticatedClient | Client, response: httpx.Response
) -> CalibrationView | ErrorBody | None:
    if response.status_code == 202:
        response_202 = CalibrationView.from_dict(response.json())

        return response_202

    if response.status_code == 400:
        response_400 = ErrorBody.from_dict(response.json())

        return response_400

    if response.status_code == 401:
        response_401 = ErrorBody.from_dict(response.json())

        return response_401

    if response.status_code == 403:
        response_403 = ErrorBody.from_dict(response.json())

        return response_403

    if response.status_code == 404:
        response_404 = ErrorBody.from_dict(response.json())

        return response_404

    if response.status_code == 408:
        response_408 = ErrorBody.from_dict(response.json())

        return response_408

    if response.status_code == 409:
        response_409 = ErrorBody.from_dict(response.json())

        return response_409

    if response.status_code == 413:
        response_413 = ErrorBody.from_dict(response.json())

        return response_413

    if response.status_code == 415:
        response_415 = ErrorBody.from_dict(response.json())

        return response_415

    if response.status_code == 421:
        response_421 = ErrorBody.from_dict(response.json())

        return response_421

    if response.status_code == 422:
        response_422 = ErrorBody.from_dict(response.json())

        return response_422

    if response.status_code == 500:
        response_500 = ErrorBody.from_dict(response.json())

        return response_500

    if response.status_code == 503:
        response_503 = ErrorBody.from_dict(response.json())

        return response_503

    if client.raise_on_unexpected_status:
        raise errors.UnexpectedStatus(response.status_code, response.content)
    else:
        return None


def _build_response(
    *, client: AuthenticatedClient | Client, response: httpx.Response
) -> Response[CalibrationView | ErrorBody]:
    return Response(
        status_code=HTTPStatus(response.status_code),
        content=response.content,
        headers=response.headers,
        parsed=_parse_response(client=client, response=response),
    )


def sync_detailed(
    id: str,
    *,
    client: AuthenticatedClient,
    body: CalibrationRequest,
) -> Response[CalibrationView | ErrorBody]:
    """Calibrate the bench's model from its recorded runs (a job: 202 with
    the job; `GET /benches/{id}/calibrations/{job}` shows progress and
    result). The runs must be this bench's, of one profile, with samples;
    the parameters calibratable (`ankle-emulator calibrate --list-params`),
    with bounds within their physical range. Nothing is stored on a refusal.

    Args:
        id (str):
        body (CalibrationRequest): `POST /benches/{id}/calibrations` body.

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        Response[CalibrationView | ErrorBody]
    """

    kwargs = _get_kwargs(
        id=id,
        body=body,
    )

    response = client.get_httpx_client().request(
        **kwargs,
    )

    return _build_response(client=client, response=response)


def sync(
    id: str,
    *,
    client: AuthenticatedClient,
    body: CalibrationRequest,
) -> CalibrationView | ErrorBody | None:
    """Calibrate the bench's model from its recorded runs (a job: 202 with
    the job; `GET /benches/{id}/calibrations/{job}` shows progress and
    result). The runs must be this bench's, of one profile, with samples;
    the parameters calibratable (`ankle-emulator calibrate --list-params`),
    with bounds within their physical range. Nothing is stored on a refusal.

    Args:
        id (str):
        body (CalibrationRequest): `POST /benches/{id}/calibrations` body.

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        CalibrationView | ErrorBody
    """

    return sync_detailed(
        id=id,
        client=client,
        body=body,
    ).parsed


async def asyncio_detailed(
    id: str,
    *,
    client: AuthenticatedClient,
    body: CalibrationRequest,
) -> Response[CalibrationView | ErrorBody]:
    """Calibrate the bench's model from its recorded runs (a job: 202 with
    the job; `GET /benches/{id}/calibrations/{job}` shows progress and
    result). The runs must be this bench's, of one profile, with samples;
    the parameters calibratable (`ankle-emulator calibrate --list-params`),
    with bounds within their physical range. Nothing is stored on a refusal.

    Args:
        id (str):
        body (CalibrationRequest): `POST /benches/{id}/calibrations` body.

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        Response[CalibrationView | ErrorBody]
    """

    kwargs = _get_kwargs(
        id=id,
        body=body,
    )

    response = await client.get_async_httpx_client().request(**kwargs)

    return _build_response(client=client, response=response)


async def asyncio(
    id: str,
    *,
    client: AuthenticatedClient,
    body: CalibrationRequest,
) -> CalibrationView | ErrorBody | None:
    """Calibrate the bench's model from its recorded runs (a job: 202 with
    the job; `GET /benches/{id}/calibrations/{job}` shows progress and
    result). The runs must be this bench's, of one profile, with samples;
    the parameters calibratable (`ankle-emulator calibrate --list-params`),
    with bounds within their physical range. Nothing is stored on a refusal.

    Args:
        id (str):
        body (CalibrationRequest): `POST /benches/{id}/calibrations` body.

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        CalibrationView | ErrorBody
    """

    return (
        await asyncio_detailed(
            id=id,
            client=client,
            body=body,
        )
    ).parsed
