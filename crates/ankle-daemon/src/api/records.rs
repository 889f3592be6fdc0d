//! The run's samples as Parquet and MCAP, and a suite's as one Parquet
//! table: produced on request from the samples file, streamed
//! (`crate::records`).

use axum::extract::{Path, State};
use axum::http::header;
use axum::response::{IntoResponse, Response};

use super::AppState;
use super::error::{ApiError, ErrorBody};
use super::extract::{RunId, canonical_id};
use super::handlers::load_run;
use crate::records::parquet::SuiteMember;
use crate::records::{mcap, parquet, stream_body};
use crate::runs::model::Run;
use crate::runs::model::RunState;
use crate::store::pruning::PrunedFile;
use ankle_records::parquet::RunKey;

/// 404 naming when and why retention removed the run's `kind` file, if it did.
pub(super) fn pruned_error(run: &Run, kind: &str) -> Option<ApiError> {
    run.pruned.iter().find(|p| p.kind == kind).map(|p| {
        ApiError::NotFound(format!(
            "run {}'s {kind} file was removed by retention ({}) at {}",
            run.id, p.rule, p.pruned_at
        ))
    })
}

/// A file's bytes: OpenAPI `type: string, format: binary` (what generated
/// clients turn into a file, not a JSON array of numbers).
#[derive(Debug)]
pub struct FileBytes;

impl utoipa::PartialSchema for FileBytes {
    fn schema() -> utoipa::openapi::RefOr<utoipa::openapi::schema::Schema> {
        use utoipa::openapi::schema::{KnownFormat, ObjectBuilder, SchemaFormat, Type};
        ObjectBuilder::new()
            .schema_type(Type::String)
            .format(Some(SchemaFormat::KnownFormat(KnownFormat::Binary)))
            .into()
    }
}

impl utoipa::ToSchema for FileBytes {}

const PARQUET: &str = "application/vnd.apache.parquet";
const MCAP: &str = "application/x-mcap";

fn attachment(content_type: &'static str, name: String, body: axum::body::Body) -> Response {
    (
        [
            (header::CONTENT_TYPE, content_type.to_owned()),
            (
                header::CONTENT_DISPOSITION,
                format!("attachment; filename=\"{name}\""),
            ),
        ],
        body,
    )
        .into_response()
}

/// The run's samples as Parquet: the CSV's columns, names and units, typed
/// (integers stay integers; columns a producer cannot know are nullable),
/// zstd, one row group per 65 536 samples; streamed (a running run gives
/// the samples so far, a queued one an empty table).
#[utoipa::path(get, path = "/runs/{id}/samples.parquet", tag = "runs",
    params(("id" = i64, Path, minimum = 1, description = "Run id (a canonical decimal integer)")),
    responses(
        (status = 200, content_type = "application/vnd.apache.parquet", body = inline(FileBytes)),
        (status = 307, description = "The file is held by the daemon of another bench", headers(("location" = String, description = "The same resource on that daemon"))),
        (status = 404, body = ErrorBody)))]
pub async fn get_run_parquet(State(s): State<AppState>, id: RunId) -> Result<Response, ApiError> {
    let run = load_run(&s, id).await?;
    let files = s.store.run_files(run.id).await?;
    let path = files
        .as_ref()
        .map_or_else(|| s.store.samples_path(run.id), |f| f.samples.clone());
    if !path.exists()
        && let Some(elsewhere) = super::lab::held_elsewhere(
            &s,
            files.as_ref(),
            &format!("runs/{}/samples.parquet", run.id),
        )
        .await?
    {
        return Ok(elsewhere);
    }
    if !path.exists()
        && let Some(gone) = pruned_error(&run, "samples")
    {
        return Err(gone);
    }
    let running = run.state == RunState::Running;
    let body = stream_body(format!("run {} samples.parquet", run.id), move |out| {
        parquet::write_run(out, path, running)
    });
    Ok(attachment(PARQUET, format!("run-{}.parquet", run.id), body))
}

/// The run as MCAP (Foxglove, ROS 2 tools): channels `/ankle/joint_state`,
/// `/ankle/pressures`, `/ankle/valves`, `/ankle/force` (one message per
/// sample each) and `/ankle/events`, JSON messages with JSON Schemas,
/// stamped with MCU time; streamed.
#[utoipa::path(get, path = "/runs/{id}/recording.mcap", tag = "runs",
    params(("id" = i64, Path, minimum = 1, description = "Run id (a canonical decimal integer)")),
    responses(
        (status = 200, content_type = "application/x-mcap", body = inline(FileBytes)),
        (status = 307, description = "The file is held by the daemon of another bench", headers(("location" = String, description = "The same resource on that daemon"))),
        (status = 404, body = ErrorBody)))]
pub async fn get_run_mcap(State(s): State<AppState>, id: RunId) -> Result<Response, ApiError> {
    let run = load_run(&s, id).await?;
    let files = s.store.run_files(run.id).await?;
    let path = files
        .as_ref()
        .map_or_else(|| s.store.samples_path(run.id), |f| f.samples.clone());
    if !path.exists()
        && let Some(elsewhere) = super::lab::held_elsewhere(
            &s,
            files.as_ref(),
            &format!("runs/{}/recording.mcap", run.id),
        )
        .await?
    {
        return Ok(elsewhere);
    }
    if !path.exists()
        && let Some(gone) = pruned_error(&run, "samples")
    {
        return Err(gone);
    }
    let events = s
        .store
        .list_events(run.id, 1, crate::record::MAX_RUN_EVENTS)
        .await?
        .map(|p| p.events)
        .unwrap_or_default();
    let name = format!("run-{}.mcap", run.id);
    let body = stream_body(format!("run {} recording.mcap", run.id), move |out| {
        mcap::write_run(out, run, events, path)
    });
    Ok(attachment(MCAP, name, body))
}

/// Every sample of a suite's current runs as one Parquet table: the
/// columns `run_id`, `entry` (the suite entry's name) and `bench_id`, then
/// the samples' columns as in a run's table; entries in suite order,
/// streamed. 409 when a run's samples are on another machine (fetch that
/// run's `samples.parquet` from its daemon).
#[utoipa::path(get, path = "/suites/{id}/samples.parquet", tag = "lab",
    params(("id" = i64, Path, minimum = 1, description = "Suite id (a canonical decimal integer)")),
    responses(
        (status = 200, content_type = "application/vnd.apache.parquet", body = inline(FileBytes)),
        (status = 404, body = ErrorBody),
        (status = 409, body = ErrorBody, description = "A run's samples are held on another machine")))]
pub async fn get_suite_parquet(
    State(s): State<AppState>,
    Path(raw): Path<String>,
) -> Result<Response, ApiError> {
    let id = canonical_id(&raw)
        .ok_or_else(|| ApiError::NotFound("no such suite: ids are decimal integers".into()))?;
    let suite = s
        .store
        .get_suite(id)
        .await?
        .ok_or_else(|| ApiError::NotFound(format!("no suite {id}")))?;
    let mut members = Vec::with_capacity(suite.entries.len());
    for e in suite.entries {
        // A run retention deleted has no rows left to give.
        let Some(files) = s.store.run_files(e.run_id).await? else {
            continue;
        };
        let held_here = files
            .bench_id
            .as_deref()
            .is_none_or(|b| b == s.store.bench_id());
        if !files.samples.exists() && !held_here && e.state != Some(crate::record::RunState::Queued)
        {
            return Err(ApiError::Conflict(format!(
                "the samples of run {} (entry {:?}) are held by bench {}'s daemon; \
                 fetch its /runs/{}/samples.parquet there",
                e.run_id,
                e.name,
                files.bench_id.unwrap_or_default(),
                e.run_id
            )));
        }
        members.push(SuiteMember {
            key: RunKey {
                run_id: e.run_id,
                entry: e.name,
                bench_id: e.bench_id,
            },
            samples: files.samples,
            running: e.state == Some(crate::record::RunState::Running),
        });
    }
    let body = stream_body(format!("suite {id} samples.parquet"), move |out| {
        parquet::write_suite(out, members)
    });
    Ok(attachment(PARQUET, format!("suite-{id}.parquet"), body))
}

/// What retention removed, newest first.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize, utoipa::ToSchema)]
pub struct RetentionView {
    /// The newest 1000 files removed.
    pub pruned: Vec<PrunedFile>,
}

/// The files retention (`--keep-days`, `--keep-gb`) removed, newest first
/// (their runs' rows stay; each run's view lists its own).
#[utoipa::path(get, path = "/retention", tag = "runs",
    responses((status = 200, body = RetentionView)))]
pub async fn get_retention(
    State(s): State<AppState>,
) -> Result<axum::Json<RetentionView>, ApiError> {
    Ok(axum::Json(RetentionView {
        pruned: s.store.pruned_files(1000).await?,
    }))
}
