//! `GET /api/v1/events`: server-sent events (run state changes, bench
//! events, link events and live samples, decimated per client).

use std::convert::Infallible;
use std::time::Duration;

use axum::extract::State;
use axum::response::sse::{Event, KeepAlive, Sse};
use futures::Stream;
use tokio_stream::StreamExt;
use tokio_stream::wrappers::BroadcastStream;
use tokio_stream::wrappers::errors::BroadcastStreamRecvError;

use super::AppState;
use super::error::{ApiError, ErrorBody};
use super::extract::ApiQuery;
use crate::events::DaemonEvent;

/// Live events. Each SSE `event:` is `run`, `bench`, `link` or `sample`
/// with a JSON `data:` (a `DaemonEvent`); `lagged` (data: a count) says how
/// many events a slow client missed (data: `{"missed": N}`); comment lines
/// keep the stream alive.
/// With `max_events` the stream ends after that many events.
#[utoipa::path(get, path = "/events", tag = "events",
    params(
        ("decimate" = Option<u64>, Query, description = "Send every N-th sample (1 = all)"),
        ("samples" = Option<bool>, Query, description = "Include samples (default true)"),
        ("max_events" = Option<u64>, Query, description = "End the stream after this many events (absent: never)"),
    ),
    responses(
        (status = 200, content_type = "text/event-stream", body = String,
            description = "Server-sent events; each `data:` of a `run`, `bench`, `link` or `sample` event is a `DaemonEvent` (see components)"),
        (status = 400, body = ErrorBody)))]
pub async fn events(
    State(s): State<AppState>,
    q: ApiQuery,
) -> Result<Sse<impl Stream<Item = Result<Event, Infallible>>>, ApiError> {
    let decimate = q.bounded(&super::bounds::SSE_DECIMATE)?;
    let samples = q.bool("samples", true)?;
    let max_events = q.bounded(&super::bounds::SSE_MAX_EVENTS)?;
    for name in q.0.keys() {
        if !["decimate", "samples", "max_events"].contains(&name.as_str()) {
            return Err(ApiError::BadQuery {
                field: name.chars().take(64).collect(),
                message: "unknown parameter (known: decimate, samples, max_events)".into(),
            });
        }
    }
    let mut closing = s.closing.clone();
    let closed = async move {
        let _ = closing.wait_for(|c| *c).await;
    };
    let mut seen = 0u64;
    let stream = BroadcastStream::new(s.bus.subscribe()).filter_map(move |item| match item {
        Ok(DaemonEvent::Sample(sample)) => {
            seen += 1;
            (samples && (seen - 1).is_multiple_of(decimate))
                .then(|| to_sse(&DaemonEvent::Sample(sample)))
        }
        Ok(event) => Some(to_sse(&event)),
        Err(BroadcastStreamRecvError::Lagged(n)) => Some(Ok(Event::default()
            .event("lagged")
            .data(serde_json::json!({ "missed": n }).to_string()))),
    });
    let stream = futures::StreamExt::take_until(
        stream.take(usize::try_from(max_events).unwrap_or(usize::MAX)),
        closed,
    );
    Ok(Sse::new(stream).keep_alive(KeepAlive::new().interval(Duration::from_secs(5))))
}

fn to_sse(event: &DaemonEvent) -> Result<Event, Infallible> {
    let data = serde_json::to_string(event).unwrap_or_else(|e| format!("{{\"error\":\"{e}\"}}"));
    Ok(Event::default().event(event.name()).data(data))
}

/// State in the OpenAPI document what each event of the stream is: an SSE
/// event whose `event` names the kind and whose `data` is JSON — a
/// `DaemonEvent`, or `{"missed": N}` for `lagged` (`contentMediaType` and
/// `contentSchema`, which schemathesis checks event by event).
pub fn document_event_schema(openapi: &mut serde_json::Value) {
    let schema = serde_json::json!({
        "type": "object",
        "required": ["event", "data"],
        "properties": {
            "event": {"type": "string", "enum": ["run", "bench", "link", "sample", "lagged"]},
            "data": {
                "type": "string",
                "contentMediaType": "application/json",
                "contentSchema": {"oneOf": [
                    {"$ref": "#/components/schemas/DaemonEvent"},
                    {
                        "type": "object",
                        "required": ["missed"],
                        "properties": {"missed": {"type": "integer", "minimum": 1}},
                        "additionalProperties": false
                    }
                ]}
            },
            "id": {"type": "string"},
            "retry": {"type": "integer"}
        }
    });
    if let Some(content) =
        openapi.pointer_mut("/paths/~1api~1v1~1events/get/responses/200/content/text~1event-stream")
    {
        content["schema"] = schema;
    }
}
