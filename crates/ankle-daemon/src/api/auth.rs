//! Bearer-token guard: when the daemon has a token, every mutating request
//! (any method but GET, HEAD, OPTIONS) must carry `Authorization: Bearer <token>`;
//! with `protect_reads` (`--protect-reads`, on by default beyond loopback)
//! every request does, but `GET /api/v1/health` (liveness probes).

use std::sync::Arc;

use axum::extract::{Request, State};
use axum::http::{Method, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use super::error::ApiError;

/// The token the daemon requires, if any.
#[derive(Debug, Clone, Default)]
pub struct Token(pub Option<Arc<str>>);

/// The token and what it protects.
#[derive(Debug, Clone, Default)]
pub struct Access {
    /// The token, if any (no token: nothing is protected).
    pub token: Token,
    /// Whether reads need the token too.
    pub protect_reads: bool,
}

/// The one endpoint that never needs a token.
pub const UNPROTECTED_PATH: &str = "/api/v1/health";

/// Middleware: reject a mutating request without the right bearer token.
pub async fn require_token(State(access): State<Access>, request: Request, next: Next) -> Response {
    let Some(expected) = access.token.0.as_deref() else {
        return next.run(request).await;
    };
    // The console viewer's gRPC-web reads of the live stream are reads.
    let read = matches!(
        *request.method(),
        Method::GET | Method::HEAD | Method::OPTIONS
    ) || crate::viewer::is_grpc_read(request.uri().path(), request.headers());
    let safe = (read && !access.protect_reads) || request.uri().path() == UNPROTECTED_PATH;
    if safe || presented(&request).is_some_and(|t| same(t.as_bytes(), expected.as_bytes())) {
        next.run(request).await
    } else {
        ApiError::Unauthorized.into_response()
    }
}

fn presented(request: &Request) -> Option<&str> {
    let value = request
        .headers()
        .get(header::AUTHORIZATION)?
        .to_str()
        .ok()?;
    let (scheme, token) = value.split_once(' ')?;
    scheme.eq_ignore_ascii_case("bearer").then(|| token.trim())
}

/// Comparison whose time does not depend on where the inputs differ.
fn same(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

#[cfg(test)]
mod tests {
    use super::same;

    #[test]
    fn comparison_is_exact() {
        assert!(same(b"secret", b"secret"));
        assert!(!same(b"secret", b"secreT"));
        assert!(!same(b"secret", b"secret2"));
    }
}
