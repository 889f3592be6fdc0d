//! The `/api/v1` handlers.

use axum::Json;
use axum::extract::{Path, Request, State};
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use tower::ServiceExt;
use tower_http::services::ServeFile;

use super::AppState;
use super::bounds;
use super::error::{ApiError, ErrorBody};
use super::extract::{ApiJson, ApiQuery, RunId};
pub use super::model::{BenchStatus, Health};
use crate::record::{Run, RunEventPage, RunPage, RunRequest, RunState, Verdict};
use crate::runs::plan::{ProfileSummary, build_plan};
use crate::store::NewRun;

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
        bench_connected: s.link.state().is_connected(),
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
    s.profiles.detail(&name).map(Json).ok_or_else(|| {
        let shown: String = name.chars().take(64).collect();
        ApiError::NotFound(format!("no profile {shown:?}"))
    })
}

/// Submit a run: validated against its profile, queued, started when its
/// bench (or, in a lab, the first free bench serving its profile) is free.
#[utoipa::path(post, path = "/runs", tag = "runs", request_body = RunRequest,
    responses(
        (status = 201, body = Run, headers(("location" = String, description = "URL of the run"))),
        (status = 400, body = ErrorBody, description = "Malformed JSON"),
        (status = 401, body = ErrorBody),
        (status = 404, body = ErrorBody, description = "No such bench"),
        (status = 409, body = ErrorBody, description = "E-stop latched, or the bench is leased by someone else"),
        (status = 422, body = ErrorBody, description = "Invalid request; `field` names the culprit"),
        (status = 503, body = ErrorBody, description = "The run manager is stopping"),
        (status = 507, body = ErrorBody, description = "Disk full: the data directory has less than --min-free-mb free"),
    ),
    security((), ("bearer" = [])))]
pub async fn create_run(
    State(s): State<AppState>,
    ApiJson(request): ApiJson<RunRequest>,
) -> Result<Response, ApiError> {
    let (resolved, _plan) = build_plan(&s.profiles, &s.plan_options, request)?;
    s.disk.check_before_run()?;
    let bench = super::lab::admit(&s, &resolved, "").await?;
    let id = s
        .store
        .insert_run(NewRun {
            request: &resolved,
            bench_id: bench.as_deref(),
            suite_id: None,
        })
        .await?;
    super::lab::queued(&s, &[id]).await;
    let run = load_run(&s, RunId(id)).await?;
    let location = format!("/api/v1/runs/{}", run.id);
    Ok((
        StatusCode::CREATED,
        [(header::LOCATION, location)],
        Json(with_progress(&s, run)),
    )
        .into_response())
}

/// Runs, newest first, paged; optionally only those of one bench,
/// profile, state or verdict (`total` counts the runs selected).
#[utoipa::path(get, path = "/runs", tag = "runs",
    params(
        ("page" = Option<u64>, Query, description = "Page number from 1"),
        ("per_page" = Option<u64>, Query, description = "Runs per page"),
        ("bench" = Option<String>, Query, description = "Only runs of this bench (no control characters)"),
        ("profile" = Option<String>, Query, description = "Only runs of this profile (no control characters)"),
        ("state" = Option<RunState>, Query, description = "Only runs in this state"),
        ("verdict" = Option<Verdict>, Query, description = "Only runs with this verdict"),
    ),
    responses((status = 200, body = RunPage), (status = 400, body = ErrorBody)))]
pub async fn list_runs(State(s): State<AppState>, q: ApiQuery) -> Result<Json<RunPage>, ApiError> {
    let page = q.bounded(&bounds::RUNS_PAGE)?;
    let per_page = q.bounded(&bounds::RUNS_PER_PAGE)?;
    let filter = super::run_query::run_filter(&q)?;
    let mut runs = s.store.list_runs_filtered(&filter, page, per_page).await?;
    runs.runs = runs
        .runs
        .into_iter()
        .map(|r| with_progress(&s, r))
        .collect();
    Ok(Json(runs))
}

fn with_progress(s: &AppState, mut run: Run) -> Run {
    let view = s.manager.view();
    if view.current_run == Some(run.id) {
        run.progress = view.progress;
    }
    run
}

pub(super) async fn load_run(s: &AppState, RunId(id): RunId) -> Result<Run, ApiError> {
    s.store
        .get_run(id)
        .await?
        .map(|r| with_progress(s, r))
        .ok_or_else(|| ApiError::NotFound(format!("no run {id}")))
}

/// One run: request, state, timestamps, metrics, measurements, verdict, reason, events.
#[utoipa::path(get, path = "/runs/{id}", tag = "runs",
    params(("id" = i64, Path, minimum = 1, description = "Run id (a canonical decimal integer)")),
    responses((status = 200, body = Run), (status = 404, body = ErrorBody)))]
pub async fn get_run(State(s): State<AppState>, id: RunId) -> Result<Json<Run>, ApiError> {
    let mut run = load_run(&s, id).await?;
    run.twin = crate::twin::view_of(&s.store, &s.profiles, &run).await?;
    crate::twin::judge(&mut run);
    Ok(Json(run))
}

/// A page of the run's event log (state changes, faults, logs, operator
/// actions), oldest first. The log is bounded per run (at most 1000 events,
/// 200 of them `log`/`protocol`); events beyond are counted in `folded`.
#[utoipa::path(get, path = "/runs/{id}/events", tag = "runs",
    params(
        ("id" = i64, Path, minimum = 1, description = "Run id (a canonical decimal integer)"),
        ("page" = Option<u64>, Query, description = "Page number from 1"),
        ("per_page" = Option<u64>, Query, description = "Events per page"),
    ),
    responses((status = 200, body = RunEventPage), (status = 400, body = ErrorBody), (status = 404, body = ErrorBody)))]
pub async fn get_run_events(
    State(s): State<AppState>,
    RunId(id): RunId,
    q: ApiQuery,
) -> Result<Json<RunEventPage>, ApiError> {
    let page = q.bounded(&bounds::EVENTS_PAGE)?;
    let per_page = q.bounded(&bounds::EVENTS_PER_PAGE)?;
    s.store
        .list_events(id, page, per_page)
        .await?
        .map(Json)
        .ok_or_else(|| ApiError::NotFound(format!("no run {id}")))
}

/// The run's telemetry samples as CSV, one row per sample, streamed from
/// disk: decompressed as it is sent from the zstd stream the daemon keeps
/// (a running run's up to its last 100 ms), or with HTTP `Range` from a
/// plain file of older records; a queued run's CSV is empty. A run whose
/// file another daemon of the lab holds is a redirect to that daemon.
#[utoipa::path(get, path = "/runs/{id}/samples", tag = "runs",
    params(("id" = i64, Path, minimum = 1, description = "Run id (a canonical decimal integer)")),
    responses(
        (status = 200, content_type = "text/csv", body = String),
        (status = 206, content_type = "text/csv", body = String, description = "The requested range"),
        (status = 307, description = "The file is held by the daemon of another bench", headers(("location" = String, description = "The same resource on that daemon"))),
        (status = 404, body = ErrorBody),
        (status = 416, body = ErrorBody, description = "Range not satisfiable")))]
pub async fn get_samples(
    State(s): State<AppState>,
    id: RunId,
    request: Request,
) -> Result<Response, ApiError> {
    let run = load_run(&s, id).await?;
    let files = s.store.run_files(run.id).await?;
    let path = files
        .as_ref()
        .map_or_else(|| s.store.samples_path(run.id), |f| f.samples.clone());
    if !path.exists() {
        if let Some(elsewhere) =
            super::lab::held_elsewhere(&s, files.as_ref(), &format!("runs/{}/samples", run.id))
                .await?
        {
            return Ok(elsewhere);
        }
        if let Some(gone) = super::records::pruned_error(&run, "samples") {
            return Err(gone);
        }
        return Ok(([(header::CONTENT_TYPE, CSV)], "").into_response());
    }
    serve_kept_file(path, request, CSV, format!("run {} samples", run.id)).await
}

/// The run's rerun recording (`.rrd`), streamed from disk: decompressed as
/// it is sent from the zstd stream the daemon keeps, or with HTTP `Range`
/// from a plain `.rrd` of older records; 404 until a recorder wrote one (a
/// queued run has none).
#[utoipa::path(get, path = "/runs/{id}/recording.rrd", tag = "runs",
    params(("id" = i64, Path, minimum = 1, description = "Run id (a canonical decimal integer)")),
    responses(
        (status = 200, content_type = "application/octet-stream", body = Vec<u8>),
        (status = 206, content_type = "application/octet-stream", body = Vec<u8>, description = "The requested range"),
        (status = 307, description = "The file is held by the daemon of another bench", headers(("location" = String, description = "The same resource on that daemon"))),
        (status = 404, body = ErrorBody, description = "No such run, or the run has no recording (yet)"),
        (status = 416, body = ErrorBody, description = "Range not satisfiable")))]
pub async fn get_recording(
    State(s): State<AppState>,
    id: RunId,
    request: Request,
) -> Result<Response, ApiError> {
    let run = load_run(&s, id).await?;
    let files = s.store.run_files(run.id).await?;
    let path = files
        .as_ref()
        .map_or_else(|| s.store.recording_path(run.id), |f| f.recording.clone());
    if !path.exists() {
        if let Some(elsewhere) = super::lab::held_elsewhere(
            &s,
            files.as_ref(),
            &format!("runs/{}/recording.rrd", run.id),
        )
        .await?
        {
            return Ok(elsewhere);
        }
        if let Some(gone) = super::records::pruned_error(&run, "recording") {
            return Err(gone);
        }
        return Err(ApiError::NotFound(format!(
            "run {} has no recording",
            run.id
        )));
    }
    let what = format!("run {} recording.rrd", run.id);
    serve_kept_file(path, request, "application/octet-stream", what).await
}

/// A file the daemon keeps: a zstd stream is sent decompressed (a `Range`
/// is not served: the whole text comes, 200), a plain file (older records)
/// by [`serve_file`].
pub(super) async fn serve_kept_file(
    path: std::path::PathBuf,
    request: Request,
    content_type: &'static str,
    what: String,
) -> Result<Response, ApiError> {
    let probe = path.clone();
    let compressed =
        tokio::task::spawn_blocking(move || ankle_analysis::samples_file::is_zstd(&probe))
            .await
            .map_err(|e| ApiError::Internal(format!("{what}: {e}")))?
            .map_err(|e| ApiError::Internal(format!("{what}: {e}")))?;
    if !compressed {
        return serve_file(path, request, content_type).await;
    }
    let body = crate::records::decompressed_body(what, path);
    Ok(([(header::CONTENT_TYPE, content_type)], body).into_response())
}

const CSV: &str = "text/csv; charset=utf-8";

/// Stream `path` with tower-http's file service (constant memory, `Range`,
/// conditional requests), under `content_type`.
pub(super) async fn serve_file(
    path: std::path::PathBuf,
    request: Request,
    content_type: &'static str,
) -> Result<Response, ApiError> {
    let mut response = ServeFile::new(&path)
        .oneshot(request)
        .await
        .map_err(|e| ApiError::Internal(format!("serving {}: {e}", path.display())))?
        .into_response();
    if response.status().is_success() {
        response
            .headers_mut()
            .insert(header::CONTENT_TYPE, HeaderValue::from_static(content_type));
    }
    Ok(response)
}

/// Abort a run: a queued run is dropped, a running one goes to the safe state.
#[utoipa::path(post, path = "/runs/{id}/abort", tag = "runs",
    params(("id" = i64, Path, minimum = 1, description = "Run id (a canonical decimal integer)")),
    responses(
        (status = 202, body = Run, description = "Abort sent; the run ends `aborted`"),
        (status = 401, body = ErrorBody),
        (status = 404, body = ErrorBody),
        (status = 409, body = ErrorBody, description = "The run has already ended, or runs on another bench")),
    security((), ("bearer" = [])))]
pub async fn abort_run(
    State(s): State<AppState>,
    id: RunId,
) -> Result<(StatusCode, Json<Run>), ApiError> {
    s.manager.abort(id.0).await?;
    let run = load_run(&s, id).await?;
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
