from http import HTTPStatus
from typing import Any

import httpx

from ... import errors
from ...client import AuthenticatedClient, Client
from ...models.error_body import ErrorBody
from ...models.events_response_200 import EventsResponse200
from ...types import UNSET, Response, Unset


def _get_kwargs(
    *,
    decimate: int | Unset = 10,
    samples: bool | Unset = UNSET,
    max_events: int | Unset = UNSET,
) -> dict[str, Any]:

    params: dict[str, Any] = {}

    params["decimate"] = decimate

    params["samples"] = samples

    params["max_events"] = max_events

    params = {k: v for k, v in params.items() if v is not UNSET and v is not None}

    _kwargs: dict[str, Any] = {
        "method": "get",
        "url": "/api/v1/events",
        "params": params,
    }

    return _kwargs


def _parse_response(
    *, client: AuthenticatedClient | Client, response: httpx.Response
) -> ErrorBody | EventsResponse200 | None:
    if response.status_code == 200:
        response_200 = EventsResponse200.from_dict(response.text)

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
) -> Response[ErrorBody | EventsResponse200]:
    return Response(
        status_code=HTTPStatus(response.status_code),
        content=response.content,
        headers=response.headers,
        parsed=_parse_response(client=client, response=response),
    )


def sync_detailed(
    *,
    client: AuthenticatedClient | Client,
    decimate: int | Unset = 10,
    samples: bool | Unset = UNSET,
    max_events: int | Unset = UNSET,
) -> Response[ErrorBody | EventsResponse200]:
    """Live events. Each SSE `event:` is `run`, `bench`, `link` or `sample`
    with a JSON `data:` (a `DaemonEvent`); `lagged` (data: a count) says how
    many events a slow client missed (data: `{"missed": N}`); comment lines
    keep the stream alive.
    With `max_events` the stream ends after that many events.

    Args:
        decimate (int | Unset):  Default: 10.
        samples (bool | Unset):
        max_events (int | Unset):

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        Response[ErrorBody | EventsResponse200]
    """

    kwargs = _get_kwargs(
        decimate=decimate,
        samples=samples,
        max_events=max_events,
    )

    response = client.get_httpx_client().request(
        **kwargs,
    )

    return _build_response(client=client, response=response)


def sync(
    *,
    client: AuthenticatedClient | Client,
    decimate: int | Unset = 10,
    samples: bool | Unset = UNSET,
    max_events: int | Unset = UNSET,
) -> ErrorBody | EventsResponse200 | None:
    """Live events. Each SSE `event:` is `run`, `bench`, `link` or `sample`
    with a JSON `data:` (a `DaemonEvent`); `lagged` (data: a count) says how
    many events a slow client missed (data: `{"missed": N}`); comment lines
    keep the stream alive.
    With `max_events` the stream ends after that many events.

    Args:
        decimate (int | Unset):  Default: 10.
        samples (bool | Unset):
        max_events (int | Unset):

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        ErrorBody | EventsResponse200
    """

    return sync_detailed(
        client=client,
        decimate=decimate,
        samples=samples,
        max_events=max_events,
    ).parsed


async def asyncio_detailed(
    *,
    client: AuthenticatedClient | Client,
    decimate: int | Unset = 10,
    samples: bool | Unset = UNSET,
    max_events: int | Unset = UNSET,
) -> Response[ErrorBody | EventsResponse200]:
    """Live events. Each SSE `event:` is `run`, `bench`, `link` or `sample`
    with a JSON `data:` (a `DaemonEvent`); `lagged` (data: a count) says how
    many events a slow client missed (data: `{"missed": N}`); comment lines
    keep the stream alive.
    With `max_events` the stream ends after that many events.

    Args:
        decimate (int | Unset):  Default: 10.
        samples (bool | Unset):
        max_events (int | Unset):

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        Response[ErrorBody | EventsResponse200]
    """

    kwargs = _get_kwargs(
        decimate=decimate,
        samples=samples,
        max_events=max_events,
    )

    response = await client.get_async_httpx_client().request(**kwargs)

    return _build_response(client=client, response=response)


async def asyncio(
    *,
    client: AuthenticatedClient | Client,
    decimate: int | Unset = 10,
    samples: bool | Unset = UNSET,
    max_events: int | Unset = UNSET,
) -> ErrorBody | EventsResponse200 | None:
    """Live events. Each SSE `event:` is `run`, `bench`, `link` or `sample`
    with a JSON `data:` (a `DaemonEvent`); `lagged` (data: a count) says how
    many events a slow client missed (data: `{"missed": N}`); comment lines
    keep the stream alive.
    With `max_events` the stream ends after that many events.

    Args:
        decimate (int | Unset):  Default: 10.
        samples (bool | Unset):
        max_events (int | Unset):

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        ErrorBody | EventsResponse200
    """

    return (
        await asyncio_detailed(
            client=client,
            decimate=decimate,
            samples=samples,
            max_events=max_events,
        )
    ).parsed
