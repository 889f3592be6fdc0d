//! The lab's endpoints: the benches (`GET /benches`), their leases
//! (`POST|DELETE /benches/{id}/lease`), and what every submission checks
//! first ([`admit`]: the bench exists and serves the profile, no lease of
//! someone else holds it, its e-stop is not latched).

use std::time::Duration;

use axum::Json;
use axum::extract::{Path, State};
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::AppState;
use super::error::{ApiError, ErrorBody};
use super::extract::ApiJson;
use crate::events::DaemonEvent;
use crate::record::{RunRequest, RunState};
use crate::runs::manager::ManagerError;
use crate::store::RunFiles;
use crate::store::lab::{BenchRow, Lease, LeaseReleased, LeaseTaken};

pub use super::bounds::{MAX_LEASE_S, MAX_NAME_CHARS, MAX_WHY_CHARS, check_name};

/// `GET /benches` answer.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct BenchList {
    /// Every bench of the lab, by id.
    pub benches: Vec<BenchRow>,
}

/// `POST /benches/{id}/lease` body.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct LeaseRequest {
    /// Who takes the lease (runs submitted by anyone else are refused).
    #[schema(example = "alice")]
    pub holder: String,
    /// Why (shown to whoever is refused).
    #[serde(default)]
    #[schema(example = "calibration")]
    pub why: String,
    /// How long, seconds.
    pub duration_s: u64,
}

/// `DELETE /benches/{id}/lease` body.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ReleaseRequest {
    /// Who holds the lease.
    #[schema(example = "alice")]
    pub holder: String,
}

fn leased(bench: &str, lease: &Lease) -> ApiError {
    ApiError::Conflict(format!(
        "bench {bench} is leased by {} until {} ({})",
        lease.holder, lease.until, lease.why
    ))
}

fn no_bench(bench: &str) -> ApiError {
    let shown: String = bench.chars().take(64).collect();
    ApiError::NotFound(format!("no bench {shown:?}"))
}

/// Check a validated run request before it is queued (`prefix` is where
/// the request sits in the body, for the `field` of an error): its bench
/// exists and serves its profile (404, 422), no lease of someone else than
/// its submitter holds the bench that will run it (409), and that bench,
/// when it is this daemon's, is not e-stopped (409). The bench to record
/// (`None`: any bench of the profile).
pub(super) async fn admit(
    s: &AppState,
    request: &RunRequest,
    prefix: &str,
) -> Result<Option<String>, ApiError> {
    let submitter = request.submitted_by.as_deref().unwrap_or("anonymous");
    if let Some(name) = &request.submitted_by {
        check_name(&format!("{prefix}submitted_by"), name)?;
    }
    let own = s.store.bench_id();
    let deciding = match &request.bench {
        Some(bench) => {
            check_name(&format!("{prefix}bench"), bench)?;
            if bench != own {
                if !s.store.is_lab() {
                    return Err(no_bench(bench));
                }
                let row = s.store.bench(bench).await?.ok_or_else(|| no_bench(bench))?;
                if !row.profiles().any(|p| p == request.profile) {
                    return Err(ApiError::validation(
                        format!("{prefix}bench"),
                        format!(
                            "bench {bench} does not serve profile {} (it serves {})",
                            request.profile, row.profile
                        ),
                    ));
                }
            }
            Some(bench.as_str())
        }
        // One bench: the run is this bench's.
        None if !s.store.is_lab() => Some(own),
        // The lab queue: the claim respects leases.
        None => None,
    };
    if let Some(bench) = deciding {
        if let Some(lease) = s.store.lease_of(bench).await?
            && lease.holder != submitter
        {
            return Err(leased(bench, &lease));
        }
        if bench == own && s.manager.view().estop_latched {
            return Err(ManagerError::EStopLatched.into());
        }
    }
    Ok(request.bench.clone())
}

/// Runs were recorded queued: announce them, then wake the lab's daemons
/// and this run manager — in that order, so no event stream shows a run
/// `running` before `queued`.
pub(super) async fn queued(s: &AppState, ids: &[i64]) {
    for &id in ids {
        let _ = s.bus.send(DaemonEvent::RunState {
            run_id: id,
            state: RunState::Queued,
            reason: None,
        });
    }
    if let Err(e) = s.store.wake_lab().await {
        // Recorded all the same: the managers' slow re-check takes them.
        tracing::warn!("queued runs {ids:?}: the lab was not woken: {e}");
    }
    s.manager.wake();
}

/// A run file this daemon does not have but another bench's daemon does:
/// a redirect to the same resource (`rel`, under `/api/v1/`) there.
pub(super) async fn held_elsewhere(
    s: &AppState,
    files: Option<&RunFiles>,
    rel: &str,
) -> Result<Option<Response>, ApiError> {
    let Some(bench) = files.and_then(|f| f.bench_id.as_deref()) else {
        return Ok(None);
    };
    if bench == s.store.bench_id() {
        return Ok(None);
    }
    let Some(row) = s.store.bench(bench).await? else {
        return Ok(None);
    };
    let location = format!("{}/api/v1/{rel}", row.api_url.trim_end_matches('/'));
    Ok(Some(
        (
            StatusCode::TEMPORARY_REDIRECT,
            [(header::LOCATION, location)],
        )
            .into_response(),
    ))
}

/// Every bench of the lab (from any daemon): profile, firmware, state,
/// link, API, current run, liveness, lease.
#[utoipa::path(get, path = "/benches", tag = "lab",
    responses((status = 200, body = BenchList)))]
pub async fn list_benches(State(s): State<AppState>) -> Result<Json<BenchList>, ApiError> {
    Ok(Json(BenchList {
        benches: s.store.benches().await?,
    }))
}

/// Lease a bench: runs submitted by anyone else than the holder are
/// refused (409) until it expires or is released.
#[utoipa::path(post, path = "/benches/{id}/lease", tag = "lab", request_body = LeaseRequest,
    params(("id" = String, Path, description = "Bench id")),
    responses(
        (status = 200, body = Lease, description = "The holder's lease, renewed"),
        (status = 201, body = Lease, description = "Leased"),
        (status = 400, body = ErrorBody, description = "Malformed JSON"),
        (status = 401, body = ErrorBody),
        (status = 404, body = ErrorBody, description = "No such bench"),
        (status = 409, body = ErrorBody, description = "Leased by someone else (named)"),
        (status = 422, body = ErrorBody, description = "Invalid request; `field` names the culprit"),
    ),
    security((), ("bearer" = [])))]
pub async fn take_lease(
    State(s): State<AppState>,
    Path(bench): Path<String>,
    ApiJson(req): ApiJson<LeaseRequest>,
) -> Result<(StatusCode, Json<Lease>), ApiError> {
    check_name("holder", &req.holder)?;
    super::bounds::check_text(
        "why",
        &req.why,
        super::bounds::Bound::Text {
            min: 0,
            max: MAX_WHY_CHARS,
        },
    )?;
    if !(1..=MAX_LEASE_S).contains(&req.duration_s) {
        return Err(ApiError::validation(
            "duration_s",
            format!("must be 1 to {MAX_LEASE_S} seconds"),
        ));
    }
    if s.store.bench(&bench).await?.is_none() {
        return Err(no_bench(&bench));
    }
    match s
        .store
        .take_lease(
            &bench,
            &req.holder,
            &req.why,
            Duration::from_secs(req.duration_s),
        )
        .await?
    {
        LeaseTaken::Granted { lease, renewed } => {
            let status = if renewed {
                StatusCode::OK
            } else {
                StatusCode::CREATED
            };
            Ok((status, Json(lease)))
        }
        LeaseTaken::HeldBy(lease) => Err(leased(&bench, &lease)),
    }
}

/// Release a lease (its holder only; no lease is no error).
#[utoipa::path(delete, path = "/benches/{id}/lease", tag = "lab", request_body = ReleaseRequest,
    params(("id" = String, Path, description = "Bench id")),
    responses(
        (status = 204, description = "Released"),
        (status = 400, body = ErrorBody, description = "Malformed JSON"),
        (status = 401, body = ErrorBody),
        (status = 404, body = ErrorBody, description = "No such bench"),
        (status = 409, body = ErrorBody, description = "Leased by someone else (named)"),
        (status = 422, body = ErrorBody, description = "Invalid request; `field` names the culprit"),
    ),
    security((), ("bearer" = [])))]
pub async fn release_lease(
    State(s): State<AppState>,
    Path(bench): Path<String>,
    ApiJson(req): ApiJson<ReleaseRequest>,
) -> Result<StatusCode, ApiError> {
    check_name("holder", &req.holder)?;
    if s.store.bench(&bench).await?.is_none() {
        return Err(no_bench(&bench));
    }
    match s.store.release_lease(&bench, &req.holder).await? {
        LeaseReleased::Released => {
            s.manager.wake();
            Ok(StatusCode::NO_CONTENT)
        }
        LeaseReleased::HeldBy(lease) => Err(leased(&bench, &lease)),
    }
}
