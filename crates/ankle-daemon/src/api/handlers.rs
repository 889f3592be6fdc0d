//! The `/api/v1` handlers.

use std::collections::HashMap;

use axum::Json;
use axum::body::Bytes;
use axum::extract::{Path, Query, State};
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use utoipa::ToSchema;

use super::AppState;
use super::error::{ApiError, ErrorBody, parse_json};
use crate::link::LinkHealth;
use crate::runs::manager::BenchView;
use crate::runs::model::{Run, RunPage, RunRequest};
use crate::runs::plan::{ProfileSummary, build_plan};

/// `GET /health` answer.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct Health {
    /// Always `ok` when the daemon answers.
    pub status: String,
    /// Daemon version.
    pub version: String,
    /// Whether the bench is connected.
    pub bench_connected: bool,
}

/// `GET /bench` answer: the link and the run manager.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct BenchStatus {
    /// Link state, firmware, fingerprint, capabilities, counters.
    pub link: LinkHealth,
    /// MCU state, e-stop latch, current run, queue.
    pub runs: BenchView,
}

fn bench_status(s: &AppState) -> BenchStatus {
    BenchStatus {
        link: s.link.health(),
        runs: s.manager.view(),
    }
}

/// Daemon liveness.
#[utoipa::path(get, path = "/health", tag = "bench",
    responses((status = 200, body = Health)))]
pub async fn health(State(s): State<AppState>) -> Json<Health> {
    Json(Health {
        status: "ok".into(),
        version: env!("CARGO_PKG_VERSION").into(),
        bench_connected: s.link.health().state.is_connected(),
    })
}

/// Link state, firmware, schema fingerprint, capabilities and counters.
#[utoipa::path(get, path = "/bench", tag = "bench",
    responses((status = 200, body = BenchStatus)))]
pub async fn bench(State(s): State<AppState>) -> Json<BenchStatus> {
    Json(bench_status(&s))
}

/// The bench profiles.
#[utoipa::path(get, path = "/profiles", tag = "profiles",
    responses((status = 200, body = [ProfileSummary])))]
pub async fn list_profiles(State(s): State<AppState>) -> Json<Vec<ProfileSummary>> {
    Json(s.profiles.summaries())
}

/// One bench profile, every parameter with its unit in its key.
#[utoipa::path(get, path = "/profiles/{name}", tag = "profiles",
    params(("name" = String, Path, description = "Profile name")),
    responses((status = 200, body = Object), (status = 404, body = ErrorBody)))]
pub async fn get_profile(
    State(s): State<AppState>,
    Path(name): Path<String>,
) -> Result<Json<serde_json::Value>, ApiError> {
    s.profiles
        .detail(&name)
        .map(Json)
        .ok_or_else(|| ApiError::NotFound(format!("no profile {name:?}")))
}

/// Submit a run: validated against its profile, queued, started when the bench is free.
#[utoipa::path(post, path = "/runs", tag = "runs", request_body = RunRequest,
    responses(
        (status = 201, body = Run, headers(("location" = String, description = "URL of the run"))),
        (status = 400, body = ErrorBody, description = "Malformed JSON"),
        (status = 401, body = ErrorBody),
        (status = 409, body = ErrorBody, description = "E-stop latched"),
        (status = 422, body = ErrorBody, description = "Invalid request; `field` names the culprit"),
    ),
    security((), ("bearer" = [])))]
pub async fn create_run(State(s): State<AppState>, body: Bytes) -> Result<Response, ApiError> {
    let request: RunRequest = parse_json(&body)?;
    let (resolved, plan) = build_plan(&s.profiles, &s.plan_options, request)?;
    let run = s.manager.submit(resolved, plan).await?;
    let location = format!("/api/v1/runs/{}", run.id);
    Ok((
        StatusCode::CREATED,
        [(header::LOCATION, location)],
        Json(with_progress(&s, run)),
    )
        .into_response())
}

/// Runs, newest first, paged.
#[utoipa::path(get, path = "/runs", tag = "runs",
    params(
        ("page" = Option<u64>, Query, description = "Page number from 1 (default 1)"),
        ("per_page" = Option<u64>, Query, description = "Runs per page, 1..=200 (default 20)"),
    ),
    responses((status = 200, body = RunPage), (status = 400, body = ErrorBody)))]
pub async fn list_runs(
    State(s): State<AppState>,
    Query(q): Query<HashMap<String, String>>,
) -> Result<Json<RunPage>, ApiError> {
    let page = query_u64(&q, "page", 1, 1..=u64::MAX)?;
    let per_page = query_u64(&q, "per_page", 20, 1..=200)?;
    let mut runs = s.store.list_runs(page, per_page)?;
    runs.runs = runs
        .runs
        .into_iter()
        .map(|r| with_progress(&s, r))
        .collect();
    Ok(Json(runs))
}

/// A numeric query parameter within `range` (400 otherwise).
pub fn query_u64(
    q: &HashMap<String, String>,
    name: &str,
    default: u64,
    range: std::ops::RangeInclusive<u64>,
) -> Result<u64, ApiError> {
    let Some(raw) = q.get(name) else {
        return Ok(default);
    };
    match raw.parse::<u64>() {
        Ok(v) if range.contains(&v) => Ok(v),
        _ => Err(ApiError::BadQuery {
            field: name.to_owned(),
            message: format!("must be an integer in {}..={}", range.start(), range.end()),
        }),
    }
}

fn run_id(raw: &str) -> Result<i64, ApiError> {
    raw.parse()
        .map_err(|_| ApiError::NotFound(format!("no run {raw:?}")))
}

fn with_progress(s: &AppState, mut run: Run) -> Run {
    let view = s.manager.view();
    if view.current_run == Some(run.id) {
        run.progress = view.progress;
    }
    run
}

fn load_run(s: &AppState, raw: &str) -> Result<Run, ApiError> {
    let id = run_id(raw)?;
    s.store
        .get_run(id)?
        .map(|r| with_progress(s, r))
        .ok_or_else(|| ApiError::NotFound(format!("no run {id}")))
}

/// One run: request, state, timestamps, metrics, measurements, verdict, reason, events.
#[utoipa::path(get, path = "/runs/{id}", tag = "runs",
    params(("id" = i64, Path, description = "Run id")),
    responses((status = 200, body = Run), (status = 404, body = ErrorBody)))]
pub async fn get_run(
    State(s): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<Run>, ApiError> {
    load_run(&s, &id).map(Json)
}

/// The run's telemetry samples as CSV, one row per sample.
#[utoipa::path(get, path = "/runs/{id}/samples", tag = "runs",
    params(("id" = i64, Path, description = "Run id")),
    responses(
        (status = 200, content_type = "text/csv", body = String),
        (status = 404, body = ErrorBody)))]
pub async fn get_samples(
    State(s): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let run = load_run(&s, &id)?;
    let csv = match tokio::fs::read(s.store.samples_path(run.id)).await {
        Ok(bytes) => bytes,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Vec::new(),
        Err(e) => {
            return Err(ApiError::Internal(format!(
                "samples of run {}: {e}",
                run.id
            )));
        }
    };
    Ok(([(header::CONTENT_TYPE, "text/csv; charset=utf-8")], csv).into_response())
}

/// The run's rerun recording (`.rrd`), when a recorder wrote one.
#[utoipa::path(get, path = "/runs/{id}/recording.rrd", tag = "runs",
    params(("id" = i64, Path, description = "Run id")),
    responses(
        (status = 200, content_type = "application/octet-stream", body = Vec<u8>),
        (status = 404, body = ErrorBody)))]
pub async fn get_recording(
    State(s): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let run = load_run(&s, &id)?;
    match tokio::fs::read(s.store.recording_path(run.id)).await {
        Ok(bytes) => {
            Ok(([(header::CONTENT_TYPE, "application/octet-stream")], bytes).into_response())
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Err(ApiError::NotFound(format!(
            "run {} has no recording",
            run.id
        ))),
        Err(e) => Err(ApiError::Internal(format!(
            "recording of run {}: {e}",
            run.id
        ))),
    }
}

/// Abort a run: a queued run is dropped, a running one goes to the safe state.
#[utoipa::path(post, path = "/runs/{id}/abort", tag = "runs",
    params(("id" = i64, Path, description = "Run id")),
    responses(
        (status = 202, body = Run, description = "Abort sent; the run ends `aborted`"),
        (status = 401, body = ErrorBody),
        (status = 404, body = ErrorBody),
        (status = 409, body = ErrorBody, description = "The run has already ended")),
    security((), ("bearer" = [])))]
pub async fn abort_run(
    State(s): State<AppState>,
    Path(id): Path<String>,
) -> Result<(StatusCode, Json<Run>), ApiError> {
    let id = run_id(&id)?;
    s.manager.abort(id).await?;
    let run = load_run(&s, &id.to_string())?;
    Ok((StatusCode::ACCEPTED, Json(run)))
}

/// Emergency stop: the bench goes to the safe state and latches.
#[utoipa::path(post, path = "/estop", tag = "bench",
    responses(
        (status = 200, body = BenchStatus),
        (status = 401, body = ErrorBody),
        (status = 503, body = ErrorBody, description = "Bench not connected")),
    security((), ("bearer" = [])))]
pub async fn estop(State(s): State<AppState>) -> Result<Json<BenchStatus>, ApiError> {
    s.manager.estop().await?;
    Ok(Json(bench_status(&s)))
}

/// Release the e-stop latch.
#[utoipa::path(post, path = "/estop/reset", tag = "bench",
    responses(
        (status = 200, body = BenchStatus),
        (status = 401, body = ErrorBody),
        (status = 409, body = ErrorBody, description = "The MCU refused"),
        (status = 503, body = ErrorBody, description = "Bench not connected")),
    security((), ("bearer" = [])))]
pub async fn estop_reset(State(s): State<AppState>) -> Result<Json<BenchStatus>, ApiError> {
    s.manager.estop_reset().await?;
    Ok(Json(bench_status(&s)))
}

/// Fallback: JSON 404.
pub async fn not_found() -> ApiError {
    ApiError::NotFound("no such endpoint".into())
}
