//! The HTTP API (axum, JSON) under `/api/v1`.
//!
//! Routes and the OpenAPI document are built together from the handlers'
//! `#[utoipa::path]` annotations by `utoipa-axum`, so `/api/v1/openapi.json`
//! cannot drift from what is served.

pub mod auth;
pub mod error;
mod handlers;
mod sse;

use std::sync::Arc;

use axum::routing::get;
use axum::{Json, Router, middleware};
use utoipa::openapi::security::{HttpAuthScheme, HttpBuilder, SecurityScheme};
use utoipa::{Modify, OpenApi};
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use crate::events::EventBus;
use crate::link::LinkHandle;
use crate::runs::manager::ManagerHandle;
use crate::runs::plan::{PlanOptions, ProfileCatalog};
use crate::store::Store;
pub use auth::Token;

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
}

#[derive(OpenApi)]
#[openapi(
    info(
        title = "ankle-hil daemon",
        description = "Hardware-in-the-loop bench for the multi-PMA bionic ankle: runs, records, live events."
    ),
    modifiers(&BearerAuth),
    tags(
        (name = "bench", description = "Link and bench state, e-stop"),
        (name = "profiles", description = "Bench profiles"),
        (name = "runs", description = "Runs and their records"),
        (name = "events", description = "Live server-sent events"),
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

/// The routes of `/api/v1` and their OpenAPI document.
pub fn api_parts() -> (Router<AppState>, utoipa::openapi::OpenApi) {
    let v1 = OpenApiRouter::new()
        .routes(routes!(handlers::health))
        .routes(routes!(handlers::bench))
        .routes(routes!(handlers::list_profiles))
        .routes(routes!(handlers::get_profile))
        .routes(routes!(handlers::list_runs, handlers::create_run))
        .routes(routes!(handlers::get_run))
        .routes(routes!(handlers::get_samples))
        .routes(routes!(handlers::get_recording))
        .routes(routes!(handlers::abort_run))
        .routes(routes!(handlers::estop))
        .routes(routes!(handlers::estop_reset))
        .routes(routes!(sse::events));
    OpenApiRouter::with_openapi(ApiDoc::openapi())
        .nest("/api/v1", v1)
        .split_for_parts()
}

/// The complete HTTP service.
pub fn router(state: AppState, token: Token) -> Router {
    let (api, openapi) = api_parts();
    let openapi = Arc::new(openapi);
    let doc = move || {
        let openapi = openapi.clone();
        async move { Json(openapi.as_ref().clone()) }
    };
    api.route("/api/v1/openapi.json", get(doc.clone()))
        .route("/openapi.json", get(doc))
        .fallback(handlers::not_found)
        .layer(middleware::from_fn_with_state(token, auth::require_token))
        .with_state(state)
}
