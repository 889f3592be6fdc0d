//! The rerun web viewer inside the bench console, same origin as the API.
//!
//! * **The viewer** is rerun's own (HTML, JS and the wasm of
//!   `re_web_viewer_server`, the crate the `rerun` crate's `web_viewer`
//!   feature serves it from; same version as the SDK, 0.36.3, by the lock
//!   file): served from memory under `/viewer/`. Its `index.html` is served
//!   without the links to Google Fonts (no third-party origin) and with a
//!   Content-Security-Policy allowing exactly its inline scripts and style by
//!   their SHA-256 hashes (no `unsafe-inline`) and wasm compilation.
//! * **The live stream**: the daemon hosts rerun's gRPC message proxy
//!   (`re_grpc_server`) on a loopback port; every run's recorder streams to
//!   it. The viewer reads it over gRPC-web at the daemon's own origin
//!   (`?url=rerun+http://<daemon>/proxy`): the two read methods of the
//!   proxy service are forwarded to it (streamed), behind the daemon's Host,
//!   Origin and token guards. Nothing can write to the proxy from outside.
//! * A **recorded run**: `?url=/api/v1/runs/{id}/recording.rrd`.
//! * **With `--token --protect-reads`** both reads need the bearer token,
//!   and rerun's viewer has no way to send a header of ours (its proxy
//!   client sends none; a token in its URL would end in logs and history).
//!   So its page is served with one more script of its own first,
//!   `/viewer/auth.js` (`console/src/viewer-auth.js`): it wraps the page's
//!   `fetch` so that requests to the daemon's own origin carry the token
//!   the console keeps in the tab's `sessionStorage` (the viewer is a
//!   same-origin frame of the console). The guards stay as they are: every
//!   read still presents the token, no cookie, no other origin gets it.

use std::net::{Ipv4Addr, SocketAddr, TcpListener};
use std::sync::{Arc, OnceLock};

use axum::Router;
use axum::body::{Body, Bytes};
use axum::extract::Request;
use axum::http::{HeaderMap, HeaderName, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use base64::Engine as _;
use futures::TryStreamExt;
use rerun::external::re_grpc_server;
use sha2::{Digest, Sha256};

/// The proxy service's read methods, the only gRPC paths the daemon forwards.
pub const GRPC_READ_PATHS: [&str; 2] = [
    "/rerun.sdk_comms.v1alpha1.MessageProxyService/ReadMessages",
    "/rerun.sdk_comms.v1alpha1.MessageProxyService/ReadTables",
];

/// History the gRPC proxy keeps for a viewer that connects late, bytes
/// (older messages are dropped first).
const PROXY_HISTORY_BYTES: u64 = 128 * 1024 * 1024;
/// Largest gRPC-web request body forwarded (a read request is a few bytes).
const MAX_GRPC_REQUEST_BYTES: usize = 64 * 1024;

/// Whether a request is a gRPC-web read of the proxy (the guards let its
/// `application/grpc-web` body through and treat it as a read).
pub fn is_grpc_read(path: &str, headers: &HeaderMap) -> bool {
    GRPC_READ_PATHS.contains(&path)
        && headers
            .get(header::CONTENT_TYPE)
            .and_then(|v| v.to_str().ok())
            .is_some_and(|ct| ct.starts_with("application/grpc-web"))
}

/// The script the viewer's page runs first: the console's token on its
/// same-origin requests (see the module documentation).
pub const AUTH_JS: &[u8] = include_bytes!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../console/src/viewer-auth.js"
));
/// Where the viewer's page loads [`AUTH_JS`] from (before its own scripts).
const AUTH_SCRIPT_TAG: &str = "<script src=\"auth.js\"></script>";

/// The viewer's assets, once per process (they are built into the binary).
struct Assets {
    data: re_web_viewer_server::WebViewerData,
    /// `index.html` without third-party links, loading [`AUTH_JS`] first.
    index_html: Vec<u8>,
    /// The CSP of `index.html` (hashes of its inline scripts and styles).
    index_csp: String,
}

fn assets() -> Result<&'static Assets, String> {
    static ASSETS: OnceLock<Result<Assets, String>> = OnceLock::new();
    ASSETS
        .get_or_init(|| {
            let data = re_web_viewer_server::WebViewerData::load(None)
                .map_err(|e| format!("the rerun web viewer assets: {e}"))?;
            let html = String::from_utf8_lossy(data.index_html()).into_owned();
            let html = with_auth_script(&without_third_party_links(&html));
            let index_csp = viewer_csp(&html);
            Ok(Assets {
                data,
                index_html: html.into_bytes(),
                index_csp,
            })
        })
        .as_ref()
        .map_err(Clone::clone)
}

/// `html` without the `<link>` elements that point at another origin
/// (the viewer's web fonts; it falls back to its built-in fonts).
pub fn without_third_party_links(html: &str) -> String {
    let mut out = String::with_capacity(html.len());
    let mut rest = html;
    while let Some(start) = rest.find("<link") {
        out.push_str(&rest[..start]);
        let Some(len) = rest[start..].find('>') else {
            rest = &rest[start..];
            break;
        };
        let tag = &rest[start..=start + len];
        if !(tag.contains("https://") || tag.contains("http://")) {
            out.push_str(tag);
        }
        rest = &rest[start + len + 1..];
    }
    out.push_str(rest);
    out
}

/// `html` with [`AUTH_SCRIPT_TAG`] as the first element of its `<head>`
/// (before any script of the viewer; at the very start without a head).
pub fn with_auth_script(html: &str) -> String {
    match html.find("<head>") {
        Some(at) => {
            let at = at + "<head>".len();
            format!("{}{AUTH_SCRIPT_TAG}{}", &html[..at], &html[at..])
        }
        None => format!("{AUTH_SCRIPT_TAG}{html}"),
    }
}

/// The bodies of `<open>…</close>` elements without attributes in `html`.
fn inline_blocks<'a>(html: &'a str, open: &str, close: &str) -> Vec<&'a str> {
    let mut blocks = Vec::new();
    let mut rest = html;
    while let Some(start) = rest.find(open) {
        let body = &rest[start + open.len()..];
        let Some(end) = body.find(close) else { break };
        blocks.push(&body[..end]);
        rest = &body[end + close.len()..];
    }
    blocks
}

fn sha256_source(text: &str) -> String {
    let digest = Sha256::digest(text.as_bytes());
    format!(
        "'sha256-{}'",
        base64::engine::general_purpose::STANDARD.encode(digest)
    )
}

/// The Content-Security-Policy of the viewer's page: its own scripts and
/// styles by hash, wasm compilation, everything else from this origin only.
pub fn viewer_csp(html: &str) -> String {
    let scripts: Vec<String> = inline_blocks(html, "<script>", "</script>")
        .into_iter()
        .map(sha256_source)
        .collect();
    let styles: Vec<String> = inline_blocks(html, "<style>", "</style>")
        .into_iter()
        .map(sha256_source)
        .collect();
    format!(
        "default-src 'self'; script-src 'self' 'wasm-unsafe-eval' {}; style-src 'self' {}; \
         img-src 'self' data: blob:; font-src 'self' data:; connect-src 'self'; \
         worker-src 'self' blob:; object-src 'none'; base-uri 'none'; form-action 'none'; \
         frame-ancestors 'self'",
        scripts.join(" "),
        styles.join(" ")
    )
}

fn asset_response(mime: &'static str, body: Body, csp: Option<&str>) -> Response {
    let mut response = Response::new(body);
    let h = response.headers_mut();
    h.insert(header::CONTENT_TYPE, HeaderValue::from_static(mime));
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache"));
    h.insert(
        HeaderName::from_static("x-content-type-options"),
        HeaderValue::from_static("nosniff"),
    );
    if let Some(csp) = csp.and_then(|c| HeaderValue::from_str(c).ok()) {
        h.insert(header::CONTENT_SECURITY_POLICY, csp);
    }
    response
}

async fn viewer_asset(request: Request) -> Response {
    let assets = match assets() {
        Ok(a) => a,
        Err(e) => {
            tracing::error!("{e}");
            return (
                StatusCode::SERVICE_UNAVAILABLE,
                "the web viewer is unavailable",
            )
                .into_response();
        }
    };
    let data = &assets.data;
    let stat = |b: &'static [u8]| Body::from(Bytes::from_static(b));
    match request.uri().path() {
        "/viewer/" | "/viewer/index.html" => asset_response(
            "text/html; charset=utf-8",
            stat(&assets.index_html),
            Some(&assets.index_csp),
        ),
        "/viewer/re_viewer.js" => asset_response("text/javascript", stat(data.viewer_js()), None),
        "/viewer/auth.js" => asset_response("text/javascript", stat(AUTH_JS), None),
        "/viewer/re_viewer_bg.wasm" => {
            asset_response("application/wasm", stat(data.viewer_wasm()), None)
        }
        "/viewer/favicon.ico" => asset_response("image/x-icon", stat(data.favicon()), None),
        "/viewer/apple-touch-icon.png" => {
            asset_response("image/png", stat(data.apple_touch_icon()), None)
        }
        _ => (StatusCode::NOT_FOUND, "no such viewer file").into_response(),
    }
}

/// The routes of the viewer's files (public: code, no data).
pub fn asset_routes<S: Clone + Send + Sync + 'static>() -> Router<S> {
    Router::new()
        .route(
            "/viewer",
            get(|| async { axum::response::Redirect::permanent("/viewer/") }),
        )
        .route("/viewer/", get(viewer_asset))
        .route("/viewer/{file}", get(viewer_asset))
}

/// The daemon's gRPC proxy: where recorders stream to, where viewers read.
#[derive(Debug, Clone)]
pub struct LiveProxy {
    addr: SocketAddr,
    client: reqwest::Client,
}

impl LiveProxy {
    /// Start rerun's gRPC message proxy on a free loopback port, for the
    /// life of the process (from within a tokio runtime).
    pub fn start() -> anyhow::Result<Self> {
        let port = TcpListener::bind((Ipv4Addr::LOCALHOST, 0))?
            .local_addr()?
            .port();
        let addr = SocketAddr::from((Ipv4Addr::LOCALHOST, port));
        let shutdown = re_grpc_server::shutdown::never();
        let options = re_grpc_server::ServerOptions {
            playback_behavior: re_grpc_server::PlaybackBehavior::OldestFirst,
            memory_limit: re_grpc_server::MemoryLimit::from_bytes(PROXY_HISTORY_BYTES),
            cors_allowed_origins: Vec::new(),
        };
        tokio::spawn(async move {
            if let Err(e) = re_grpc_server::serve(addr, options, shutdown).await {
                tracing::error!("the rerun gRPC proxy on {addr} stopped: {e}");
            }
        });
        let client = reqwest::Client::builder().http1_only().no_proxy().build()?;
        tracing::info!(%addr, "rerun gRPC proxy for the console's viewer");
        Ok(Self { addr, client })
    }

    /// Where the recorders stream to.
    pub fn recorder_url(&self) -> String {
        format!("rerun+http://{}/proxy", self.addr)
    }

    /// Forward one gRPC-web read to the proxy; the answer is streamed back.
    async fn forward(&self, request: Request) -> Response {
        let path = request.uri().path().to_owned();
        if !GRPC_READ_PATHS.contains(&path.as_str()) {
            return (StatusCode::NOT_FOUND, "no such gRPC method").into_response();
        }
        let (parts, body) = request.into_parts();
        let body = match axum::body::to_bytes(body, MAX_GRPC_REQUEST_BYTES).await {
            Ok(b) => b,
            Err(_) => return (StatusCode::PAYLOAD_TOO_LARGE, "request too large").into_response(),
        };
        let mut upstream = self
            .client
            .post(format!("http://{}{path}", self.addr))
            .body(body);
        for name in [
            header::CONTENT_TYPE,
            header::ACCEPT,
            HeaderName::from_static("x-grpc-web"),
            HeaderName::from_static("x-user-agent"),
            HeaderName::from_static("grpc-timeout"),
        ] {
            if let Some(v) = parts.headers.get(&name) {
                upstream = upstream.header(name, v.clone());
            }
        }
        let answer = match upstream.send().await {
            Ok(a) => a,
            Err(e) => {
                tracing::warn!("rerun gRPC proxy: {e}");
                return (
                    StatusCode::BAD_GATEWAY,
                    "the rerun gRPC proxy does not answer",
                )
                    .into_response();
            }
        };
        let status = answer.status();
        let headers = answer.headers().clone();
        let mut response = Response::new(Body::from_stream(
            answer.bytes_stream().map_err(std::io::Error::other),
        ));
        *response.status_mut() = status;
        for (name, value) in &headers {
            let hop = [
                header::CONNECTION,
                header::TRANSFER_ENCODING,
                header::CONTENT_LENGTH,
            ];
            if !hop.contains(name) && !name.as_str().starts_with("access-control-") {
                response.headers_mut().insert(name.clone(), value.clone());
            }
        }
        response
    }
}

/// The gRPC-web read routes (behind the token guard, as any read of run data).
pub fn proxy_routes<S: Clone + Send + Sync + 'static>(proxy: Option<LiveProxy>) -> Router<S> {
    let proxy = Arc::new(proxy);
    let mut router = Router::new();
    for path in GRPC_READ_PATHS {
        let proxy = proxy.clone();
        router = router.route(
            path,
            post(move |request: Request| {
                let proxy = proxy.clone();
                async move {
                    match proxy.as_ref() {
                        Some(p) => p.forward(request).await,
                        None => (
                            StatusCode::SERVICE_UNAVAILABLE,
                            "no live stream here (--rerun sends it to another viewer)",
                        )
                            .into_response(),
                    }
                }
            }),
        );
    }
    router
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn third_party_links_are_dropped_and_own_ones_kept() {
        let html = r#"<head><link rel="icon" href="favicon.ico" /><link rel="preconnect" href="https://fonts.googleapis.com" />
<link
  href="https://fonts.googleapis.com/css2?family=Inter"
  rel="stylesheet"
/><title>x</title></head>"#;
        let out = without_third_party_links(html);
        assert!(out.contains(r#"<link rel="icon" href="favicon.ico" />"#));
        assert!(!out.contains("googleapis"));
        assert!(out.contains("<title>x</title>"));
    }

    #[test]
    fn the_csp_hashes_each_inline_script_and_style() {
        let html = "<style>a{}</style><script>x()</script><script src=\"a.js\"></script><script>y()</script>";
        let csp = viewer_csp(html);
        assert!(csp.contains(&sha256_source("x()")));
        assert!(csp.contains(&sha256_source("y()")));
        assert!(csp.contains(&sha256_source("a{}")));
        assert!(!csp.contains("unsafe-inline"));
    }

    #[test]
    fn the_served_viewer_page_names_no_other_origin_in_a_link_and_every_inline_script_is_hashed() {
        let a = assets().expect("the viewer assets are built in");
        let html = String::from_utf8_lossy(&a.index_html);
        for link in html.match_indices("<link") {
            let tag = &html[link.0..];
            let tag = &tag[..tag.find('>').unwrap_or(tag.len())];
            assert!(!tag.contains("://"), "{tag}");
        }
        let auth = html
            .find(AUTH_SCRIPT_TAG)
            .expect("the auth script is loaded");
        let first_script = html.find("<script").expect("scripts");
        assert_eq!(
            auth, first_script,
            "auth.js runs before the viewer's scripts"
        );
        let n = inline_blocks(&html, "<script>", "</script>").len();
        assert!(n >= 2, "the viewer's index.html has its inline scripts");
        let styles = inline_blocks(&html, "<style>", "</style>").len();
        assert_eq!(a.index_csp.matches("'sha256-").count(), n + styles);
        assert!(
            a.data.viewer_wasm().len() > 1_000_000,
            "the wasm is built in"
        );
    }
}
