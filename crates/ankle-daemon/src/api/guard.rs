//! Cross-site and DNS-rebinding protection, always on.
//!
//! * `Host` must name this daemon: `localhost` (or a `*.localhost` name), a
//!   loopback address, the listen address (any IP literal when listening on
//!   an unspecified address: rebinding needs a DNS name), or a name given
//!   with `--allow-host`. Otherwise 421.
//! * A request carrying an `Origin` is refused (403) unless the origin is
//!   the daemon's own (`http://<Host>`) or given with `--allow-origin`.
//!   Browsers send `Origin` on every cross-origin POST, so a web page cannot
//!   press the e-stop or submit a run.
//! * A mutating request (any method but GET, HEAD, OPTIONS) with a body or a
//!   `Content-Type` must declare `application/json` (415): the "simple"
//!   cross-site content types (`text/plain`, forms) never reach a handler.

use std::net::{IpAddr, SocketAddr};
use std::sync::Arc;

use axum::extract::{Request, State};
use axum::http::{HeaderMap, Method, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use super::error::ApiError;
use super::extract::is_json;

/// What the guard lets through besides the loopback names.
#[derive(Debug, Clone, Default)]
pub struct SiteGuard {
    /// The address the daemon listens on.
    pub listen: Option<SocketAddr>,
    /// Host names (without port, lower case) also accepted in `Host`.
    pub allowed_hosts: Vec<String>,
    /// Origins (`scheme://host[:port]`, lower case) allowed to call the API.
    pub allowed_origins: Vec<String>,
}

impl SiteGuard {
    /// A guard for a daemon listening on `listen`.
    pub fn new(listen: SocketAddr, allowed_hosts: &[String], allowed_origins: &[String]) -> Self {
        let norm = |s: &String| s.trim().trim_end_matches('/').to_ascii_lowercase();
        Self {
            listen: Some(listen),
            allowed_hosts: allowed_hosts.iter().map(norm).collect(),
            allowed_origins: allowed_origins.iter().map(norm).collect(),
        }
    }

    /// Whether `host` (a `Host` header value) names this daemon.
    pub fn host_allowed(&self, host: &str) -> bool {
        let name = host_name(host).trim_end_matches('.').to_ascii_lowercase();
        if name == "localhost" || name.ends_with(".localhost") {
            return true;
        }
        if let Ok(ip) = name.parse::<IpAddr>() {
            return ip.is_loopback()
                || self
                    .listen
                    .is_some_and(|l| l.ip() == ip || l.ip().is_unspecified());
        }
        self.allowed_hosts.contains(&name)
    }

    /// Whether a request from `origin` to `host` may proceed.
    pub fn origin_allowed(&self, origin: &str, host: &str) -> bool {
        let origin = origin.trim().trim_end_matches('/').to_ascii_lowercase();
        let own = format!("http://{}", host.to_ascii_lowercase());
        origin == own || self.allowed_origins.contains(&origin)
    }

    fn check(&self, method: &Method, path: &str, headers: &HeaderMap) -> Result<(), ApiError> {
        if headers.get_all(header::HOST).iter().nth(1).is_some() {
            return Err(ApiError::AmbiguousHost(
                "more than one Host header: which names this daemon is ambiguous".into(),
            ));
        }
        let host = headers
            .get(header::HOST)
            .and_then(|h| h.to_str().ok())
            .unwrap_or_default();
        if !self.host_allowed(host) {
            return Err(ApiError::MisdirectedHost(
                "the Host header does not name this daemon (see --allow-host)".into(),
            ));
        }
        if let Some(origin) = headers.get(header::ORIGIN) {
            let allowed = origin.to_str().is_ok_and(|o| self.origin_allowed(o, host));
            if !allowed {
                return Err(ApiError::CrossOrigin(
                    "cross-origin requests are refused (see --allow-origin)".into(),
                ));
            }
        }
        let mutating = !matches!(*method, Method::GET | Method::HEAD | Method::OPTIONS);
        // The console's rerun viewer reads the live stream over gRPC-web
        // (`application/grpc-web`, not a content type a cross-site form can
        // send; the Origin check above still applies).
        let grpc_read = crate::viewer::is_grpc_read(path, headers);
        if mutating && has_body(headers) && !is_json(headers) && !grpc_read {
            return Err(ApiError::UnsupportedMediaType(
                "the body must be application/json".into(),
            ));
        }
        Ok(())
    }
}

/// The host part of a `Host` value: `[::1]:8080` → `::1`, `a:80` → `a`.
fn host_name(host: &str) -> &str {
    if let Some(rest) = host.strip_prefix('[') {
        return rest.split(']').next().unwrap_or_default();
    }
    host.rsplit_once(':').map_or(host, |(name, _)| name)
}

fn has_body(headers: &HeaderMap) -> bool {
    let length = headers
        .get(header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v.trim() != "0");
    length
        || headers.contains_key(header::TRANSFER_ENCODING)
        || headers.contains_key(header::CONTENT_TYPE)
}

/// Middleware: apply the [`SiteGuard`].
pub async fn site_guard(
    State(guard): State<Arc<SiteGuard>>,
    request: Request,
    next: Next,
) -> Response {
    match guard.check(request.method(), request.uri().path(), request.headers()) {
        Ok(()) => next.run(request).await,
        Err(e) => e.into_response(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn guard() -> SiteGuard {
        SiteGuard::new(
            "127.0.0.1:8080".parse().expect("addr"),
            &["bench.lab".into()],
            &["http://dash.lab:3000".into()],
        )
    }

    #[test]
    fn hosts() {
        let g = guard();
        for ok in [
            "localhost",
            "localhost:8080",
            "127.0.0.1:8080",
            "[::1]:8080",
            "bench.lab",
            "BENCH.lab:8080",
            "a.localhost",
        ] {
            assert!(g.host_allowed(ok), "{ok}");
        }
        for bad in [
            "evil.example",
            "evil.example:8080",
            "10.0.0.1",
            "",
            "bench.lab.evil",
        ] {
            assert!(!g.host_allowed(bad), "{bad}");
        }
        let any = SiteGuard::new("0.0.0.0:8080".parse().expect("addr"), &[], &[]);
        assert!(any.host_allowed("10.0.0.1:8080"));
        assert!(!any.host_allowed("rebound.example:8080"));
    }

    #[test]
    fn origins() {
        let g = guard();
        assert!(g.origin_allowed("http://localhost:8080", "localhost:8080"));
        assert!(g.origin_allowed("http://dash.lab:3000/", "localhost:8080"));
        assert!(!g.origin_allowed("http://evil.example", "localhost:8080"));
        assert!(!g.origin_allowed("null", "localhost:8080"));
        assert!(!g.origin_allowed("https://localhost:8080", "localhost:8080"));
    }
}
