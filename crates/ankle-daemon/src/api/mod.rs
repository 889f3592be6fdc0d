//! The HTTP API (axum, JSON) under `/api/v1`.
//!
//! Routes and the OpenAPI document are built together from the handlers'
//! `#[utoipa::path]` annotations by `utoipa-axum`, so `/api/v1/openapi.json`
//! cannot drift from what is served.

pub mod auth;
pub mod bounds;
pub mod conn;
pub mod error;
pub mod extract;
pub mod guard;
mod handlers;
pub mod json;
pub mod lab;
pub mod model;
pub mod normalize;
mod records;
mod run_query;
mod sse;
pub mod suites;
#[cfg(test)]
mod tests;
pub mod twin;

use std::sync::Arc;
use std::time::Duration;

use axum::extract::DefaultBodyLimit;
use axum::http::{HeaderName, Method, StatusCode, header};
use axum::routing::get;
use axum::{Json, Router, middleware};
use tower_http::cors::{AllowOrigin, CorsLayer};
use tower_http::limit::RequestBodyLimitLayer;
use tower_http::timeout::TimeoutLayer;
use utoipa::openapi::security::{HttpAuthScheme, HttpBuilder, SecurityScheme};
use utoipa::{Modify, OpenApi};
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use crate::events::EventBus;
use crate::link::LinkHandle;
use crate::runs::manager::ManagerHandle;
use crate::runs::plan::{PlanOptions, ProfileCatalog};
use crate::store::Store;
use crate::store::disk::DiskGuard;
pub use auth::{Access, Token};
pub use guard::SiteGuard;

/// Largest request body, bytes: `POST /runs` with the largest point table
/// (100 000 points at up to 83 bytes of JSON each). The other endpoints
/// take no body.
pub const MAX_BODY_BYTES: usize = 8 * 1024 * 1024;
/// A request (headers read to response headers, body upload included)
/// that takes longer is answered 408.
pub const REQUEST_TIMEOUT: Duration = Duration::from_secs(30);
/// A connection that has not sent a complete request head this long after
/// it opened (or after its last response) is closed.
pub const HEADER_READ_TIMEOUT: Duration = Duration::from_secs(10);
/// Connections served at once; further connections are closed at accept.
pub const MAX_CONNECTIONS: usize = 512;

/// Shared state of the handlers.
#[derive(Debug, Clone)]
pub struct AppState {
    /// Run records.
    pub store: Arc<Store>,
    /// The run manager.
    pub manager: ManagerHandle,
    /// The link (for `GET /bench`).
    pub link: LinkHandle,
    /// Bench profiles.
    pub profiles: Arc<ProfileCatalog>,
    /// Options applied to every run's plan.
    pub plan_options: Arc<PlanOptions>,
    /// Live events.
    pub bus: EventBus,
    /// Turns true when the daemon stops (ends the event streams).
    pub closing: tokio::sync::watch::Receiver<bool>,
    /// Free space of the data directory.
    pub disk: Arc<DiskGuard>,
    /// The twin check and calibrations (the emulator binary, profiles).
    pub twin: Arc<crate::twin::TwinConfig>,
}

/// How the daemon is exposed: token, read protection, hosts and origins.
#[derive(Debug, Clone, Default)]
pub struct Exposure {
    /// Token and what it protects.
    pub access: Access,
    /// Host / Origin / content-type guard.
    pub guard: SiteGuard,
}

#[derive(OpenApi)]
#[openapi(
    info(
        title = "ankle-hil daemon",
        description = "Hardware-in-the-loop bench for the multi-PMA bionic ankle: runs, records, live events."
    ),
    modifiers(&BearerAuth),
    components(schemas(
        crate::events::DaemonEvent,
        crate::events::LiveSample,
        ankle_analysis::SampleRow
    )),
    tags(
        (name = "bench", description = "Link and bench state, e-stop"),
        (name = "profiles", description = "Bench profiles"),
        (name = "runs", description = "Runs and their records"),
        (name = "events", description = "Live server-sent events"),
        (name = "lab", description = "The lab: benches, leases, suites"),
    )
)]
struct ApiDoc;

struct BearerAuth;

impl Modify for BearerAuth {
    fn modify(&self, openapi: &mut utoipa::openapi::OpenApi) {
        if let Some(components) = openapi.components.as_mut() {
            components.add_security_scheme(
                "bearer",
                SecurityScheme::Http(HttpBuilder::new().scheme(HttpAuthScheme::Bearer).build()),
            );
        }
    }
}

/// The statuses any operation can answer besides its own (each with the
/// JSON [`error::ErrorBody`]): 401 (with a token; every endpoint with
/// `--protect-reads`), 403 (cross-origin), 408 (request timeout), 421
/// (foreign `Host`), 500; a mutating operation also 413 and 415.
struct CommonErrors;

impl Modify for CommonErrors {
    fn modify(&self, openapi: &mut utoipa::openapi::OpenApi) {
        use utoipa::openapi::{ContentBuilder, RefOr, ResponseBuilder};
        let response = |text: &str| {
            RefOr::T(
                ResponseBuilder::new()
                    .description(text)
                    .content(
                        "application/json",
                        ContentBuilder::new()
                            .schema(Some(utoipa::openapi::Ref::from_schema_name("ErrorBody")))
                            .build(),
                    )
                    .build(),
            )
        };
        let common: &[(&str, &str)] = &[
            ("401", "A valid bearer token is required"),
            ("403", "Cross-origin request refused (see --allow-origin)"),
            ("408", "The request took longer than the request timeout"),
            (
                "421",
                "The Host header does not name this daemon (see --allow-host)",
            ),
            (
                "500",
                "Internal error (logged by the daemon; no detail here)",
            ),
        ];
        let mutating: &[(&str, &str)] = &[
            ("413", "The body exceeds the endpoint's limit"),
            ("415", "The body is not application/json"),
        ];
        for item in openapi.paths.paths.values_mut() {
            let ops = [
                (&mut item.get, false),
                (&mut item.post, true),
                (&mut item.put, true),
                (&mut item.delete, true),
                (&mut item.patch, true),
            ];
            for (op, is_mutating) in ops {
                let Some(op) = op.as_mut() else { continue };
                let extra = if is_mutating { mutating } else { &[] };
                for (code, text) in common.iter().chain(extra) {
                    op.responses
                        .responses
                        .entry((*code).to_owned())
                        .or_insert_with(|| response(text));
                }
            }
        }
    }
}

/// The routes of `/api/v1` and their OpenAPI document.
pub fn api_parts() -> (Router<AppState>, utoipa::openapi::OpenApi) {
    let v1 = OpenApiRouter::new()
        .routes(routes!(handlers::health))
        .routes(routes!(handlers::bench))
        .routes(routes!(handlers::list_profiles))
        .routes(routes!(handlers::get_profile))
        .routes(routes!(handlers::list_runs, handlers::create_run))
        .routes(routes!(handlers::get_run))
        .routes(routes!(handlers::get_run_events))
        .routes(routes!(handlers::get_samples))
        .routes(routes!(handlers::get_recording))
        .routes(routes!(handlers::abort_run))
        .routes(routes!(handlers::estop))
        .routes(routes!(handlers::estop_reset))
        .routes(routes!(sse::events))
        .routes(routes!(lab::list_benches))
        .routes(routes!(lab::take_lease, lab::release_lease))
        .routes(routes!(suites::create_suite))
        .routes(routes!(suites::get_suite))
        .routes(routes!(twin::get_twin_csv))
        .routes(routes!(twin::get_bench))
        .routes(routes!(twin::create_calibration))
        .routes(routes!(twin::get_calibration))
        .routes(routes!(records::get_run_parquet))
        .routes(routes!(records::get_run_mcap))
        .routes(routes!(records::get_suite_parquet))
        .routes(routes!(records::get_retention));
    let (router, mut openapi) = OpenApiRouter::with_openapi(ApiDoc::openapi())
        .nest("/api/v1", v1)
        .split_for_parts();
    // After the routes: their operations exist only now.
    CommonErrors.modify(&mut openapi);
    (router, openapi)
}

/// The complete HTTP service, with its guards and limits (outermost
/// first): JSON error bodies, the Host/Origin/content-type guard, CORS (only
/// with `--allow-origin`), the request timeout, the body limit, the token.
pub fn router(state: AppState, exposure: Exposure) -> Router {
    router_with(state, exposure, Router::new(), Router::new())
}

/// [`router`] with more routes: `public` ones (the console's files: no
/// token needed) and `protected` ones (the token guard applies, as to the
/// API), both behind the same Host/Origin guard, limits and timeout.
pub fn router_with(
    state: AppState,
    exposure: Exposure,
    public: Router<AppState>,
    protected: Router<AppState>,
) -> Router {
    let (api, mut openapi) = api_parts();
    profile_enum(&mut openapi, &state.profiles);
    let mut openapi = serde_json::to_value(&openapi).unwrap_or_default();
    sse::document_event_schema(&mut openapi);
    bounds::document(&mut openapi);
    let openapi = Arc::new(openapi);
    let doc = move || {
        let openapi = openapi.clone();
        async move { Json(openapi.as_ref().clone()) }
    };
    let router = api
        .route("/api/v1/openapi.json", get(doc.clone()))
        .route("/openapi.json", get(doc))
        .merge(protected)
        .route("/metrics", get(crate::metrics::scrape))
        .fallback(handlers::not_found)
        .layer(middleware::from_fn_with_state(
            exposure.access,
            auth::require_token,
        ))
        .merge(public)
        .layer(DefaultBodyLimit::disable())
        .layer(RequestBodyLimitLayer::new(MAX_BODY_BYTES));
    let router = router
        .layer(TimeoutLayer::with_status_code(
            StatusCode::REQUEST_TIMEOUT,
            REQUEST_TIMEOUT,
        ))
        .with_state(state);
    let router = match cors(&exposure.guard.allowed_origins) {
        Some(cors) => router.layer(cors),
        None => router,
    };
    router
        .layer(middleware::from_fn_with_state(
            Arc::new(exposure.guard),
            guard::site_guard,
        ))
        .layer(middleware::from_fn(normalize::json_errors))
        .layer(middleware::from_fn(crate::metrics::track_http))
        .layer(crate::tracing_http::layer())
}

/// CORS for the `--allow-origin` origins (none: no CORS headers at all).
fn cors(origins: &[String]) -> Option<CorsLayer> {
    if origins.is_empty() {
        return None;
    }
    let origins: Vec<_> = origins.iter().filter_map(|o| o.parse().ok()).collect();
    Some(
        CorsLayer::new()
            .allow_origin(AllowOrigin::list(origins))
            .allow_methods([Method::GET, Method::POST, Method::DELETE])
            .allow_headers([
                header::CONTENT_TYPE,
                header::AUTHORIZATION,
                HeaderName::from_static("last-event-id"),
            ]),
    )
}

/// The profiles the daemon has, as the enum of `RunRequest.profile`.
fn profile_enum(openapi: &mut utoipa::openapi::OpenApi, profiles: &ProfileCatalog) {
    use utoipa::openapi::{RefOr, Schema};
    let Some(components) = openapi.components.as_mut() else {
        return;
    };
    let Some(RefOr::T(Schema::Object(request))) = components.schemas.get_mut("RunRequest") else {
        return;
    };
    if let Some(RefOr::T(Schema::Object(profile))) = request.properties.get_mut("profile") {
        profile.enum_values = Some(profiles.names().into_iter().map(Into::into).collect());
    }
}
