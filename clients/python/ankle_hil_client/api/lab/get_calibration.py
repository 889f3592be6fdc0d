from http import HTTPStatus
from typing import Any
from urllib.parse import quote

import httpx

from ... import errors
from ...client import AuthenticatedClient, Client
from ...models.calibration_view import CalibrationView
from ...models.error_body import ErrorBody
from ...types import Response


def _get_kwargs(
    id: str,
    job: int,
) -> dict[str, Any]:

    _kwargs: dict[str, Any] = {
        "method": "get",
        "url": "/api/v1/benches/{id}/calibrations/{job}".format(
            id=quote(str(id), safe=""),
            job=quote(str(job), safe=""),
        ),
    }

    return _kwargs


def _parse_response(
    *, client: AuthenticatedClient | Client, response: httpx.Response
) -> CalibrationView | ErrorBody | None:
    if response.status_code == 200:
        response_200 = CalibrationView.from_dict(response.json())

        return response_200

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

    if response.status_code == 421:
        response_421 = ErrorBody.from_dict(response.json())

        return response_421

    if response.status_code == 500:
        response_500 = ErrorBody.from_dict(response.json())

        return response_500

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
    job: int,
    *,
    client: AuthenticatedClient | Client,
) -> Response[CalibrationView | ErrorBody]:
    """One calibration job of a bench: progress while running, then the
    report (fitted values with uncertainty, identifiability, residuals) and
    the bench's calibration version it made.

    Args:
        id (str):
        job (int):

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        Response[CalibrationView | ErrorBody]
    """

    kwargs = _get_kwargs(
        id=id,
        job=job,
    )

    response = client.get_httpx_client().request(
        **kwargs,
    )

    return _build_response(client=client, response=response)


def sync(
    id: str,
    job: int,
    *,
    client: AuthenticatedClient | Client,
) -> CalibrationView | ErrorBody | None:
    """One calibration job of a bench: progress while running, then the
    report (fitted values with uncertainty, identifiability, residuals) and
    the bench's calibration version it made.

    Args:
        id (str):
        job (int):

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        CalibrationView | ErrorBody
    """

    return sync_detailed(
        id=id,
        job=job,
        client=client,
    ).parsed


async def asyncio_detailed(
    id: str,
    job: int,
    *,
    client: AuthenticatedClient | Client,
) -> Response[CalibrationView | ErrorBody]:
    """One calibration job of a bench: progress while running, then the
    report (fitted values with uncertainty, identifiability, residuals) and
    the bench's calibration version it made.

    Args:
        id (str):
        job (int):

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        Response[CalibrationView | ErrorBody]
    """

    kwargs = _get_kwargs(
        id=id,
        job=job,
    )

    response = await client.get_async_httpx_client().request(**kwargs)

    return _build_response(client=client, response=response)


async def asyncio(
    id: str,
    job: int,
    *,
    client: AuthenticatedClient | Client,
) -> CalibrationView | ErrorBody | None:
    """One calibration job of a bench: progress while running, then the
    report (fitted values with uncertainty, identifiability, residuals) and
    the bench's calibration version it made.

    Args:
        id (str):
        job (int):

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        CalibrationView | ErrorBody
    """

    return (
        await asyncio_detailed(
            id=id,
            job=job,
            client=client,
        )
    ).parsed
