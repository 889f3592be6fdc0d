//! Every error response is JSON: responses that a layer or the router
//! produced with a plain-text or empty body (405 from the router, 408 from
//! the request timeout, 413 from the body limit, 416 from file serving)
//! get an [`ErrorBody`](super::model::ErrorBody) instead, headers (`Allow`,
//! `Content-Range`) kept.

use axum::Json;
use axum::extract::Request;
use axum::http::{StatusCode, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use super::error::ApiError;
use super::extract::is_json;
use super::model::ErrorBody;

/// Middleware: give a non-JSON error response a JSON error body.
pub async fn json_errors(request: Request, next: Next) -> Response {
    let response = next.run(request).await;
    let status = response.status();
    if !(status.is_client_error() || status.is_server_error()) || is_json(response.headers()) {
        return response;
    }
    let body = match ApiError::for_status(status) {
        Some(e) => e.body(),
        None => generic(status),
    };
    let (mut parts, _) = response.into_parts();
    parts.headers.remove(header::CONTENT_LENGTH);
    parts.headers.remove(header::CONTENT_TYPE);
    let fresh = (status, Json(body)).into_response();
    let (fresh_parts, fresh_body) = fresh.into_parts();
    parts.headers.extend(fresh_parts.headers);
    Response::from_parts(parts, fresh_body)
}

fn generic(status: StatusCode) -> ErrorBody {
    let reason = status.canonical_reason().unwrap_or("error");
    ErrorBody {
        error: reason.to_ascii_lowercase().replace([' ', '-'], "_"),
        field: None,
        message: reason.to_owned(),
    }
}
