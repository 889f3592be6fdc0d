//! The twin's endpoints (docs/model.md §5): a run's twin CSV, a bench's
//! calibration jobs, and the bench with its calibration in force.

use axum::Json;
use axum::extract::{Path, Request, State};
use axum::http::StatusCode;
use axum::response::Response;
use serde::Serialize;
use utoipa::ToSchema;

use super::AppState;
use super::error::{ApiError, ErrorBody};
use super::extract::{ApiJson, RunId, canonical_id};
use super::handlers::load_run;
use crate::record::RunState;
use crate::store::lab::BenchRow;
use crate::twin::calibration::{Job, MAX_RUNS, check_param, list_params};
use crate::twin_record::{CalibrationRequest, CalibrationView};

const CSV: &str = "text/csv; charset=utf-8";

/// The run's twin beside the bench, one row per matched sample (time,
/// desired angle, bench and twin angle, pressures, valve masks, recruited
/// counts); 404 until the twin check is done.
#[utoipa::path(get, path = "/runs/{id}/twin.csv", tag = "runs",
    params(("id" = i64, Path, minimum = 1, description = "Run id (a canonical decimal integer)")),
    responses(
        (status = 200, content_type = "text/csv", body = String),
        (status = 206, content_type = "text/csv", body = String, description = "The requested range"),
        (status = 404, body = ErrorBody, description = "No such run, or no twin (yet)"),
        (status = 416, body = ErrorBody, description = "Range not satisfiable")))]
pub async fn get_twin_csv(
    State(s): State<AppState>,
    id: RunId,
    request: Request,
) -> Result<Response, ApiError> {
    let run = load_run(&s, id).await?;
    let path = s.store.twin_csv_path(run.id);
    let done = s
        .store
        .get_twin(run.id)
        .await?
        .is_some_and(|t| t.state == crate::twin_record::TwinState::Done);
    if !path.exists()
        && let Some(gone) = super::records::pruned_error(&run, "twin")
    {
        return Err(gone);
    }
    if !done || !path.exists() {
        return Err(ApiError::NotFound(format!(
            "run {} has no twin (yet)",
            run.id
        )));
    }
    let what = format!("run {} twin.csv", run.id);
    super::handlers::serve_kept_file(path, request, CSV, what).await
}

/// A bench with the calibration of its model in force.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct BenchDetail {
    /// The bench.
    pub bench: BenchRow,
    /// Its newest calibration (`null`: the profile as it is).
    pub calibration: Option<CalibrationView>,
}

fn no_bench(id: &str) -> ApiError {
    ApiError::NotFound(format!("no bench {id:?}"))
}

/// One bench: its record and the calibration of its model in force.
#[utoipa::path(get, path = "/benches/{id}", tag = "lab",
    params(("id" = String, Path, description = "Bench id")),
    responses((status = 200, body = BenchDetail), (status = 404, body = ErrorBody)))]
pub async fn get_bench(
    State(s): State<AppState>,
    Path(bench): Path<String>,
) -> Result<Json<BenchDetail>, ApiError> {
    let row = s
        .store
        .bench(&bench)
        .await?
        .ok_or_else(|| no_bench(&bench))?;
    let calibration = s.store.latest_calibration(&bench).await?;
    Ok(Json(BenchDetail {
        bench: row,
        calibration,
    }))
}

/// Calibrate the bench's model from its recorded runs (a job: 202 with
/// the job; `GET /benches/{id}/calibrations/{job}` shows progress and
/// result). The runs must be this bench's, of one profile, with samples;
/// the parameters calibratable (`ankle-emulator calibrate --list-params`),
/// with bounds within their physical range. Nothing is stored on a refusal.
#[utoipa::path(post, path = "/benches/{id}/calibrations", tag = "lab",
    request_body = CalibrationRequest,
    params(("id" = String, Path, description = "Bench id")),
    responses(
        (status = 202, body = CalibrationView, description = "The job, running"),
        (status = 400, body = ErrorBody, description = "Malformed JSON"),
        (status = 401, body = ErrorBody),
        (status = 404, body = ErrorBody, description = "No such bench"),
        (status = 409, body = ErrorBody, description = "The bench's records are held by another daemon"),
        (status = 422, body = ErrorBody, description = "Invalid request; `field` names the culprit"),
        (status = 503, body = ErrorBody, description = "No emulator binary to calibrate with"),
    ),
    security((), ("bearer" = [])))]
pub async fn create_calibration(
    State(s): State<AppState>,
    Path(bench): Path<String>,
    ApiJson(req): ApiJson<CalibrationRequest>,
) -> Result<(StatusCode, Json<CalibrationView>), ApiError> {
    if s.store.bench(&bench).await?.is_none() {
        return Err(no_bench(&bench));
    }
    if bench != s.store.bench_id() {
        return Err(ApiError::Conflict(format!(
            "bench {bench:?} keeps its records on its own daemon: calibrate it there"
        )));
    }
    if req.runs.is_empty() || req.runs.len() > MAX_RUNS {
        return Err(ApiError::validation(
            "runs",
            format!("give 1 to {MAX_RUNS} run ids"),
        ));
    }
    if req.params.is_empty() || req.params.len() > 11 {
        return Err(ApiError::validation("params", "give 1 to 11 parameters"));
    }
    let mut profile: Option<String> = None;
    let mut samples = Vec::new();
    let ids: Vec<(String, i64)> = req
        .runs
        .iter()
        .enumerate()
        .map(|(i, id)| (format!("runs[{i}]"), *id))
        .chain(req.held_out.map(|id| ("held_out".to_owned(), id)))
        .collect();
    for (field, id) in &ids {
        let run = s
            .store
            .get_run(*id)
            .await?
            .ok_or_else(|| ApiError::validation(field, format!("no run {id}")))?;
        if run.bench_id.as_deref() != Some(bench.as_str()) {
            return Err(ApiError::validation(
                field,
                format!("run {id} did not run on bench {bench:?}"),
            ));
        }
        if matches!(run.state, RunState::Queued | RunState::Running) {
            return Err(ApiError::validation(
                field,
                format!("run {id} has not ended"),
            ));
        }
        let n = run.metrics.as_ref().map_or(0, |m| m.analysis.samples);
        let path = s
            .store
            .run_files(*id)
            .await?
            .map_or_else(|| s.store.samples_path(*id), |f| f.samples);
        if n == 0 || !path.exists() {
            return Err(ApiError::validation(
                field,
                format!("run {id} has no samples"),
            ));
        }
        match &profile {
            None => profile = Some(run.request.profile.clone()),
            Some(p) if *p != run.request.profile => {
                return Err(ApiError::validation(
                    field,
                    format!(
                        "run {id} is of profile {:?}, the others of {p:?}",
                        run.request.profile
                    ),
                ));
            }
            Some(_) => {}
        }
        samples.push(path);
    }
    let profile = profile.unwrap_or_default();
    let profile_path = s.twin.profiles_dir.join(format!("{profile}.toml"));
    let known = list_params(&s.twin, &profile_path)
        .await
        .map_err(ApiError::Unavailable)?;
    for (i, spec) in req.params.iter().enumerate() {
        check_param(spec, &known).map_err(|m| ApiError::validation(format!("params[{i}]"), m))?;
    }
    for (i, spec) in req.params.iter().enumerate() {
        let key = spec.split('=').next().unwrap_or_default().trim();
        if req.params[..i]
            .iter()
            .any(|o| o.split('=').next().unwrap_or_default().trim() == key)
        {
            return Err(ApiError::validation(
                format!("params[{i}]"),
                format!("parameter `{key}` named twice"),
            ));
        }
    }
    let held_out = req.held_out.and_then(|_| samples.pop());
    let id = s.store.insert_calibration(&bench, &profile, &req).await?;
    let job = Job {
        id,
        bench_id: bench.clone(),
        profile_path,
        samples,
        held_out,
        request: req,
    };
    tokio::spawn(crate::twin::calibration::run(s.twin.clone(), job));
    let view = s
        .store
        .get_calibration(&bench, id)
        .await?
        .ok_or_else(|| ApiError::NotFound(format!("no calibration {id}")))?;
    Ok((StatusCode::ACCEPTED, Json(view)))
}

/// One calibration job of a bench: progress while running, then the
/// report (fitted values with uncertainty, identifiability, residuals) and
/// the bench's calibration version it made.
#[utoipa::path(get, path = "/benches/{id}/calibrations/{job}", tag = "lab",
    params(
        ("id" = String, Path, description = "Bench id"),
        ("job" = i64, Path, minimum = 1, description = "Calibration job id")),
    responses((status = 200, body = CalibrationView), (status = 404, body = ErrorBody)))]
pub async fn get_calibration(
    State(s): State<AppState>,
    Path((bench, job)): Path<(String, String)>,
) -> Result<Json<CalibrationView>, ApiError> {
    let missing = || ApiError::NotFound(format!("no calibration {job:?} of bench {bench:?}"));
    let id = canonical_id(&job).ok_or_else(missing)?;
    s.store
        .get_calibration(&bench, id)
        .await?
        .map(Json)
        .ok_or_else(missing)
}
