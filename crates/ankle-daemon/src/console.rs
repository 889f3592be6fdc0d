//! The bench console: one page at `/` (sources in `console/src/`, built
//! into the binary with `include_bytes!`, so `cargo build` needs nothing
//! else), talking only to the public API under `/api/v1`.
//!
//! The page and its files are public (code, no data): with `--token
//! --protect-reads` the page loads and asks for the token, which it then
//! sends as `Authorization: Bearer` on every API call (no cookies). Every
//! response carries a Content-Security-Policy without `unsafe-inline`:
//! scripts, styles, frames and connections from this origin only.

use axum::Router;
use axum::body::{Body, Bytes};
use axum::extract::Request;
use axum::http::{HeaderName, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::get;

/// The Content-Security-Policy of the console page.
pub const CONSOLE_CSP: &str = "default-src 'self'; script-src 'self'; style-src 'self'; \
     img-src 'self' data:; connect-src 'self'; frame-src 'self'; object-src 'none'; \
     base-uri 'none'; form-action 'none'; frame-ancestors 'none'";

macro_rules! asset {
    ($name:literal, $mime:literal) => {
        (
            concat!("/console/", $name),
            $mime,
            include_bytes!(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../../console/src/",
                $name
            ))
            .as_slice(),
        )
    };
}

/// The console's files: path, content type, bytes.
const ASSETS: &[(&str, &str, &[u8])] = &[
    asset!("index.html", "text/html; charset=utf-8"),
    asset!("console.css", "text/css; charset=utf-8"),
    asset!("api.js", "text/javascript; charset=utf-8"),
    asset!("main.js", "text/javascript; charset=utf-8"),
    asset!("lab.js", "text/javascript; charset=utf-8"),
    asset!("runs.js", "text/javascript; charset=utf-8"),
    asset!("run.js", "text/javascript; charset=utf-8"),
    asset!("submit.js", "text/javascript; charset=utf-8"),
    asset!("suites.js", "text/javascript; charset=utf-8"),
    asset!("estop.js", "text/javascript; charset=utf-8"),
    asset!("dom.js", "text/javascript; charset=utf-8"),
    asset!("favicon.svg", "image/svg+xml"),
];

fn serve(path: &str) -> Response {
    let path = if path == "/" {
        "/console/index.html"
    } else {
        path
    };
    let Some(&(_, mime, bytes)) = ASSETS.iter().find(|(p, _, _)| *p == path) else {
        return (StatusCode::NOT_FOUND, "no such console file").into_response();
    };
    let mut response = Response::new(Body::from(Bytes::from_static(bytes)));
    let h = response.headers_mut();
    h.insert(header::CONTENT_TYPE, HeaderValue::from_static(mime));
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache"));
    h.insert(
        header::CONTENT_SECURITY_POLICY,
        HeaderValue::from_static(CONSOLE_CSP),
    );
    h.insert(
        HeaderName::from_static("x-content-type-options"),
        HeaderValue::from_static("nosniff"),
    );
    h.insert(
        header::REFERRER_POLICY,
        HeaderValue::from_static("no-referrer"),
    );
    response
}

/// The console's routes: `/` and `/console/*`, plus the viewer's files.
pub fn routes<S: Clone + Send + Sync + 'static>() -> Router<S> {
    Router::new()
        .route("/", get(|r: Request| async move { serve(r.uri().path()) }))
        .route(
            "/console/{file}",
            get(|r: Request| async move { serve(r.uri().path()) }),
        )
        .route(
            "/favicon.ico",
            get(|| async { serve("/console/favicon.svg") }),
        )
        .merge(crate::viewer::asset_routes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_script_and_style_of_the_page_is_a_file_of_its_own() {
        let (_, _, index) = ASSETS[0];
        let html = std::str::from_utf8(index).expect("utf-8");
        assert!(!html.contains("<script>"), "no inline script");
        assert!(!html.contains("<style"), "no inline style");
        assert!(!html.contains(" style="), "no style attribute");
        for (path, _, _) in ASSETS {
            let name = path.trim_start_matches("/console/");
            if name.ends_with(".js") || name.ends_with(".css") {
                assert!(
                    ASSETS.iter().any(|(p, _, b)| p == path && !b.is_empty()),
                    "{name}"
                );
            }
        }
        assert!(!CONSOLE_CSP.contains("unsafe"));
    }

    #[test]
    fn the_scripts_load_nothing_from_another_origin() {
        for (path, _, bytes) in ASSETS.iter().filter(|(p, _, _)| !p.ends_with(".svg")) {
            // A URL is allowed only on the page's own host.
            let text = String::from_utf8_lossy(bytes).replace("http://${location.host}", "");
            assert!(!text.contains("https://"), "{path} names another origin");
            assert!(!text.contains("http://"), "{path} names another origin");
        }
    }
}
