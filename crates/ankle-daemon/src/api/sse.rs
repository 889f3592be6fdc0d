//! `GET /api/v1/events`: server-sent events (run state changes, bench
//! events, link events and live samples, decimated per client).

use std::collections::HashMap;
use std::convert::Infallible;
use std::time::Duration;

use axum::extract::{Query, State};
use axum::response::sse::{Event, KeepAlive, Sse};
use futures::Stream;
use tokio_stream::StreamExt;
use tokio_stream::wrappers::BroadcastStream;
use tokio_stream::wrappers::errors::BroadcastStreamRecvError;

use super::AppState;
use super::error::{ApiError, ErrorBody};
use super::handlers::query_u64;
use crate::events::DaemonEvent;

/// Live events. Each SSE `event:` is `run`, `bench`, `link` or `sample`
/// with a JSON `data:`; `lagged` says how many events a slow client missed.
#[utoipa::path(get, path = "/events", tag = "events",
    params(
        ("decimate" = Option<u64>, Query, description = "Send every N-th sample (default 10; 1 = all)"),
        ("samples" = Option<bool>, Query, description = "Include samples (default true)"),
    ),
    responses(
        (status = 200, content_type = "text/event-stream", body = DaemonEvent),
        (status = 400, body = ErrorBody)))]
pub async fn events(
    State(s): State<AppState>,
    Query(q): Query<HashMap<String, String>>,
) -> Result<Sse<impl Stream<Item = Result<Event, Infallible>>>, ApiError> {
    let decimate = query_u64(&q, "decimate", 10, 1..=1_000_000)?;
    let samples = match q.get("samples").map(String::as_str) {
        None | Some("true") | Some("1") => true,
        Some("false") | Some("0") => false,
        Some(_) => {
            return Err(ApiError::BadQuery {
                field: "samples".into(),
                message: "must be true or false".into(),
            });
        }
    };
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
        Err(BroadcastStreamRecvError::Lagged(n)) => {
            Some(Ok(Event::default().event("lagged").data(n.to_string())))
        }
    });
    let stream = futures::StreamExt::take_until(stream, closed);
    Ok(Sse::new(stream).keep_alive(KeepAlive::new().interval(Duration::from_secs(5))))
}

fn to_sse(event: &DaemonEvent) -> Result<Event, Infallible> {
    let data = serde_json::to_string(event).unwrap_or_else(|e| format!("{{\"error\":\"{e}\"}}"));
    Ok(Event::default().event(event.name()).data(data))
}
