from http import HTTPStatus
from typing import Any

import httpx

from ... import errors
from ...client import AuthenticatedClient, Client
from ...models.error_body import ErrorBody
from ...models.run_page import RunPage
from ...models.run_state import RunState
from ...models.verdict import Verdict
from ...types import UNSET, Response, Unset


def _get_kwargs(
    *,
    page: int | Unset = UNSET,
    per_page: int | Unset = UNSET,
    bench: str | Unset = UNSET,
    profile: str | Unset = UNSET,
    state: RunState | Unset = UNSET,
    verdict: Verdict | Unset = UNSET,
) -> dict[str, Any]:

    params: dict[str, Any] = {}

    params["page"] = page

    params["per_page"] = per_page

    params["bench"] = bench

    params["profile"] = profile

    json_state: str | Unset = UNSET
    if not isinstance(state, Unset):
        json_state = state.value

    params["state"] = json_state

    json_verdict: str | Unset = UNSET
    if not isinstance(verdict, Unset):
        json_verdict = verdict.value

    params["verdict"] = json_verdict

    params = {k: v for k, v in params.items() if v is not UNSET and v is not None}

    _kwargs: dict[str, Any] = {
        "method": "get",
        "url": "/api/v1/runs",
        "params": params,
    }

    return _kwargs


def _parse_response(
    *, client: AuthenticatedClient | Client, response: httpx.Response
) -> ErrorBody | RunPage | None:
    if response.status_code == 200:
        response_200 = RunPage.from_dict(response.json())

        return response_200

    if response.status_code == 400:
        response_400 = ErrorBody.from_dict(response.json())

        return response_400

    if response.status_code == 401:
        response_401 = ErrorBody.from_dict(response.json())

        return response_401

    if response.status_code == 403:
        response_403 = ErrorBody.from_dict(response.json())

        return response_403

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
) -> Response[ErrorBody | RunPage]:
    return Response(
        status_code=HTTPStatus(response.status_code),
        content=response.content,
        headers=response.headers,
        parsed=_parse_response(client=client, response=response),
    )


def sync_detailed(
    *,
    client: AuthenticatedClient | Client,
    page: int | Unset = UNSET,
    per_page: int | Unset = UNSET,
    bench: str | Unset = UNSET,
    profile: str | Unset = UNSET,
    state: RunState | Unset = UNSET,
    verdict: Verdict | Unset = UNSET,
) -> Response[ErrorBody | RunPage]:
    """Runs, newest first, paged; optionally only those of one bench,
    profile, state or verdict (`total` counts the runs selected).

    Args:
        page (int | Unset):
        per_page (int | Unset):
        bench (str | Unset):
        profile (str | Unset):
        state (RunState | Unset): Life cycle of a run.
        verdict (Verdict | Unset): Outcome of the measurements.

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        Response[ErrorBody | RunPage]
    """

    kwargs = _get_kwargs(
        page=page,
        per_page=per_page,
        bench=bench,
        profile=profile,
        state=state,
        verdict=verdict,
    )

    response = client.get_httpx_client().request(
        **kwargs,
    )

    return _build_response(client=client, response=response)


def sync(
    *,
    client: AuthenticatedClient | Client,
    page: int | Unset = UNSET,
    per_page: int | Unset = UNSET,
    bench: str | Unset = UNSET,
    profile: str | Unset = UNSET,
    state: RunState | Unset = UNSET,
    verdict: Verdict | Unset = UNSET,
) -> ErrorBody | RunPage | None:
    """Runs, newest first, paged; optionally only those of one bench,
    profile, state or verdict (`total` counts the runs selected).

    Args:
        page (int | Unset):
        per_page (int | Unset):
        bench (str | Unset):
        profile (str | Unset):
        state (RunState | Unset): Life cycle of a run.
        verdict (Verdict | Unset): Outcome of the measurements.

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        ErrorBody | RunPage
    """

    return sync_detailed(
        client=client,
        page=page,
        per_page=per_page,
        bench=bench,
        profile=profile,
        state=state,
        verdict=verdict,
    ).parsed


async def asyncio_detailed(
    *,
    client: AuthenticatedClient | Client,
    page: int | Unset = UNSET,
    per_page: int | Unset = UNSET,
    bench: str | Unset = UNSET,
    profile: str | Unset = UNSET,
    state: RunState | Unset = UNSET,
    verdict: Verdict | Unset = UNSET,
) -> Response[ErrorBody | RunPage]:
    """Runs, newest first, paged; optionally only those of one bench,
    profile, state or verdict (`total` counts the runs selected).

    Args:
        page (int | Unset):
        per_page (int | Unset):
        bench (str | Unset):
        profile (str | Unset):
        state (RunState | Unset): Life cycle of a run.
        verdict (Verdict | Unset): Outcome of the measurements.

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        Response[ErrorBody | RunPage]
    """

    kwargs = _get_kwargs(
        page=page,
        per_page=per_page,
        bench=bench,
        profile=profile,
        state=state,
        verdict=verdict,
    )

    response = await client.get_async_httpx_client().request(**kwargs)

    return _build_response(client=client, response=response)


async def asyncio(
    *,
    client: AuthenticatedClient | Client,
    page: int | Unset = UNSET,
    per_page: int | Unset = UNSET,
    bench: str | Unset = UNSET,
    profile: str | Unset = UNSET,
    state: RunState | Unset = UNSET,
    verdict: Verdict | Unset = UNSET,
) -> ErrorBody | RunPage | None:
    """Runs, newest first, paged; optionally only those of one bench,
    profile, state or verdict (`total` counts the runs selected).

    Args:
        page (int | Unset):
        per_page (int | Unset):
        bench (str | Unset):
        profile (str | Unset):
        state (RunState | Unset): Life cycle of a run.
        verdict (Verdict | Unset): Outcome of the measurements.

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        ErrorBody | RunPage
    """

    return (
        await asyncio_detailed(
            client=client,
            page=page,
            per_page=per_page,
            bench=bench,
            profile=profile,
            state=state,
            verdict=verdict,
        )
    ).parsed
