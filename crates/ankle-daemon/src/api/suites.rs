//! Suites: `POST /suites` queues a named list of runs in one transaction
//! (each validated like `POST /runs`, the first refusal answers for all),
//! `GET /suites/{id}` tells where each entry is and the suite's verdict,
//! `GET /suites` lists them (paged, newest first) with their counts.

use axum::Json;
use axum::extract::{Path, State};
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::AppState;
use super::error::{ApiError, ErrorBody};
use super::extract::{ApiJson, ApiQuery, canonical_id};
use super::lab::{admit, check_name, queued};
use crate::record::{RunRequest, RunState, Verdict};
use crate::runs::plan::build_plan;
use crate::store::suites::{NewEntry, OnInterrupt, StoredSuite};

/// Most suites per page of `GET /suites`.
pub use super::bounds::MAX_SUITE_RUNS;

/// `POST /suites` body (what `ankle-daemon suite FILE` sends, from
/// `suite_file`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SuiteRequest {
    /// Suite name.
    #[schema(example = "paper")]
    pub name: String,
    /// What a run that ends `interrupted` (its daemon died) does: `requeue`
    /// (a new attempt) or `report` (the entry fails). Default `report`.
    #[serde(default = "default_on_interrupt")]
    pub on_interrupt: OnInterrupt,
    /// The runs, in order (1 to 1000).
    pub runs: Vec<SuiteEntryRequest>,
}

fn default_on_interrupt() -> OnInterrupt {
    OnInterrupt::Report
}

/// One run of a suite.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SuiteEntryRequest {
    /// Entry name, unique in the suite.
    #[schema(example = "case-1-sine")]
    pub name: String,
    /// The run (as `POST /runs` takes it).
    pub request: RunRequest,
}

/// `POST /suites` answer.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct SuiteCreated {
    /// Suite id.
    pub id: i64,
    /// Suite name.
    pub name: String,
    /// Each entry and its run.
    pub runs: Vec<SuiteRunRef>,
}

/// An entry and its run.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct SuiteRunRef {
    /// Entry name.
    pub name: String,
    /// Run id.
    pub run_id: i64,
}

/// Where a suite is: `GET /suites/{id}`.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct SuiteView {
    /// Suite id.
    pub id: i64,
    /// Name.
    pub name: String,
    /// What a run that ends `interrupted` does.
    pub on_interrupt: OnInterrupt,
    /// `running` until every entry's run has ended, then `finished`.
    pub state: SuiteState,
    /// `pending` until finished; `passed` when every entry passed, else `failed`.
    pub verdict: SuiteVerdict,
    /// Entries by where their current run is.
    pub counts: SuiteCounts,
    /// The entries, in order.
    pub runs: Vec<SuiteEntryView>,
}

impl SuiteView {
    /// Whether every entry's run has ended.
    pub fn is_finished(&self) -> bool {
        self.state == SuiteState::Finished
    }
}

/// Where a suite is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum SuiteState {
    /// Some entry's run is queued or running.
    Running,
    /// Every entry's run has ended.
    Finished,
}

/// What a suite's runs say together.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum SuiteVerdict {
    /// Not finished yet.
    Pending,
    /// Finished, and every entry's run completed and passed.
    Passed,
    /// Finished, and some entry's run did not pass.
    Failed,
}

impl SuiteVerdict {
    /// Its name.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Pending => "pending",
            Self::Passed => "passed",
            Self::Failed => "failed",
        }
    }
}

/// Entries by state of their current run (`requeued`: re-queues made).
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
pub struct SuiteCounts {
    /// Entries.
    pub total: u64,
    /// Queued.
    pub queued: u64,
    /// Running.
    pub running: u64,
    /// Completed with a passing verdict.
    pub passed: u64,
    /// Failed, or completed out of its limits.
    pub failed: u64,
    /// Aborted.
    pub aborted: u64,
    /// Interrupted and not re-queued (policy `report`, or attempts used up).
    pub interrupted: u64,
    /// Re-queues made (attempts beyond the first, over all entries).
    pub requeued: u64,
}

/// One entry of a suite and its current run.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct SuiteEntryView {
    /// Entry name.
    pub name: String,
    /// Its current run.
    pub run_id: i64,
    /// The run's bench.
    pub bench_id: Option<String>,
    /// The run's state (`null` when retention deleted the run).
    pub state: Option<RunState>,
    /// `pass` / `fail` once ended.
    pub verdict: Option<Verdict>,
    /// Why it failed, was aborted or interrupted.
    pub reason: Option<String>,
    /// RMSE of the angle, degrees.
    pub rmse_deg: Option<f64>,
    /// Attempt of this run, from 1.
    pub attempt: i64,
}

/// One suite in `GET /suites`: its state, verdict and counts (its entries:
/// `GET /suites/{id}`).
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct SuiteSummary {
    /// Suite id.
    pub id: i64,
    /// Name.
    pub name: String,
    /// What a run that ends `interrupted` does.
    pub on_interrupt: OnInterrupt,
    /// When it was submitted, RFC 3339.
    pub created_at: String,
    /// `running` until every entry's run has ended, then `finished`.
    pub state: SuiteState,
    /// `pending` until finished; `passed` when every entry passed, else `failed`.
    pub verdict: SuiteVerdict,
    /// Entries by where their current run is.
    pub counts: SuiteCounts,
}

/// A page of suites, newest first.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct SuitePage {
    /// The suites of this page.
    pub suites: Vec<SuiteSummary>,
    /// Suites in the store.
    pub total: u64,
    /// Page number, from 1.
    pub page: u64,
    /// Suites per page.
    pub per_page: u64,
}

/// The summary of a stored suite (what [`suite_view`] says of it, without
/// its entries).
pub fn suite_summary(suite: StoredSuite) -> SuiteSummary {
    let created_at = suite.created_at.clone();
    let view = suite_view(suite);
    SuiteSummary {
        id: view.id,
        name: view.name,
        on_interrupt: view.on_interrupt,
        created_at,
        state: view.state,
        verdict: view.verdict,
        counts: view.counts,
    }
}

/// The view of a stored suite.
pub fn suite_view(suite: StoredSuite) -> SuiteView {
    let mut counts = SuiteCounts::default();
    let mut all_passed = true;
    let runs: Vec<SuiteEntryView> = suite
        .entries
        .into_iter()
        .map(|e| {
            let state = e.state;
            counts.total += 1;
            counts.requeued += u64::try_from(e.attempt.saturating_sub(1)).unwrap_or(0);
            let passed = state == Some(RunState::Completed) && e.verdict == Some(Verdict::Pass);
            match state {
                Some(RunState::Queued) => counts.queued += 1,
                Some(RunState::Running) => counts.running += 1,
                Some(RunState::Aborted) => counts.aborted += 1,
                Some(RunState::Interrupted) => counts.interrupted += 1,
                _ if passed => counts.passed += 1,
                _ => counts.failed += 1,
            }
            all_passed &= passed;
            SuiteEntryView {
                name: e.name,
                run_id: e.run_id,
                bench_id: e.bench_id,
                state,
                verdict: e.verdict,
                reason: e.reason,
                rmse_deg: e.rmse_deg,
                attempt: e.attempt,
            }
        })
        .collect();
    let finished = counts.queued == 0 && counts.running == 0;
    SuiteView {
        id: suite.id,
        name: suite.name,
        on_interrupt: suite.on_interrupt,
        state: if finished {
            SuiteState::Finished
        } else {
            SuiteState::Running
        },
        verdict: match (finished, all_passed) {
            (false, _) => SuiteVerdict::Pending,
            (true, true) => SuiteVerdict::Passed,
            (true, false) => SuiteVerdict::Failed,
        },
        counts,
        runs,
    }
}

/// Submit a suite: every run validated (as `POST /runs`), then all queued
/// together, fanned out over the free benches serving their profiles.
#[utoipa::path(post, path = "/suites", tag = "lab", request_body = SuiteRequest,
    responses(
        (status = 201, body = SuiteCreated, headers(("location" = String, description = "URL of the suite"))),
        (status = 400, body = ErrorBody, description = "Malformed JSON"),
        (status = 401, body = ErrorBody),
        (status = 404, body = ErrorBody, description = "A run names no known bench"),
        (status = 409, body = ErrorBody, description = "A run's bench is leased by someone else, or e-stopped"),
        (status = 422, body = ErrorBody, description = "Invalid suite; `field` names the culprit (e.g. `runs[3].request.trajectory`)"),
        (status = 507, body = ErrorBody, description = "Disk full"),
    ),
    security((), ("bearer" = [])))]
pub async fn create_suite(
    State(s): State<AppState>,
    ApiJson(req): ApiJson<SuiteRequest>,
) -> Result<Response, ApiError> {
    check_name("name", &req.name)?;
    if req.runs.is_empty() || req.runs.len() > MAX_SUITE_RUNS {
        return Err(ApiError::validation(
            "runs",
            format!("a suite has 1 to {MAX_SUITE_RUNS} runs"),
        ));
    }
    s.disk.check_before_run()?;
    let mut names = std::collections::BTreeSet::new();
    let mut resolved = Vec::with_capacity(req.runs.len());
    for (i, entry) in req.runs.into_iter().enumerate() {
        check_name(&format!("runs[{i}].name"), &entry.name)?;
        if !names.insert(entry.name.clone()) {
            return Err(ApiError::validation(
                format!("runs[{i}].name"),
                "names must be unique in the suite",
            ));
        }
        let prefix = format!("runs[{i}].request.");
        let (request, _plan) = build_plan(&s.profiles, &s.plan_options, entry.request)
            .map_err(|e| ApiError::validation(format!("{prefix}{}", e.field), e.message))?;
        let bench = admit(&s, &request, &prefix).await?;
        resolved.push((entry.name, request, bench));
    }
    let entries: Vec<NewEntry<'_>> = resolved
        .iter()
        .map(|(name, request, bench)| NewEntry {
            name,
            request,
            bench_id: bench.as_deref(),
        })
        .collect();
    let (id, run_ids) = s
        .store
        .create_suite(&req.name, req.on_interrupt, &entries)
        .await?;
    queued(&s, &run_ids).await;

    let created = SuiteCreated {
        id,
        name: req.name,
        runs: resolved
            .into_iter()
            .zip(run_ids)
            .map(|((name, _, _), run_id)| SuiteRunRef { name, run_id })
            .collect(),
    };
    Ok((
        StatusCode::CREATED,
        [(header::LOCATION, format!("/api/v1/suites/{id}"))],
        Json(created),
    )
        .into_response())
}

/// A suite: its state, verdict, counts and each entry's current run.
#[utoipa::path(get, path = "/suites/{id}", tag = "lab",
    params(("id" = i64, Path, minimum = 1, description = "Suite id (a canonical decimal integer)")),
    responses((status = 200, body = SuiteView), (status = 404, body = ErrorBody)))]
pub async fn get_suite(
    State(s): State<AppState>,
    Path(raw): Path<String>,
) -> Result<Json<SuiteView>, ApiError> {
    let id = canonical_id(&raw)
        .ok_or_else(|| ApiError::NotFound("no such suite: ids are decimal integers".into()))?;
    s.store
        .get_suite(id)
        .await?
        .map(|suite| Json(suite_view(suite)))
        .ok_or_else(|| ApiError::NotFound(format!("no suite {id}")))
}

/// Suites, newest first, paged (`total` counts them all); each with its
/// state, verdict and counts.
#[utoipa::path(get, path = "/suites", tag = "lab",
    params(
        ("page" = Option<u64>, Query, description = "Page number from 1"),
        ("per_page" = Option<u64>, Query, description = "Suites per page"),
    ),
    responses((status = 200, body = SuitePage), (status = 400, body = ErrorBody, description = "A bad page or per_page")))]
pub async fn list_suites(
    State(s): State<AppState>,
    q: ApiQuery,
) -> Result<Json<SuitePage>, ApiError> {
    let page = q.bounded(&super::bounds::SUITES_PAGE)?;
    let per_page = q.bounded(&super::bounds::SUITES_PER_PAGE)?;
    let stored = s.store.list_suites(page, per_page).await?;
    Ok(Json(SuitePage {
        suites: stored.suites.into_iter().map(suite_summary).collect(),
        total: stored.total,
        page,
        per_page,
    }))
}
