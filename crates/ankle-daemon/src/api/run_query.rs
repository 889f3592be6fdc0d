//! The filters of `GET /runs` (`bench`, `profile`, `state`, `verdict`).

use super::error::ApiError;
use super::extract::ApiQuery;
use crate::runs::model::{RunState, Verdict};
use crate::store::run_filter::RunFilter;

/// The filter a `GET /runs` query names (400 for an unknown state or verdict).
pub fn run_filter(q: &ApiQuery) -> Result<RunFilter, ApiError> {
    let state = match q.0.get("state") {
        None => None,
        Some(v) => Some(RunState::parse(v).ok_or_else(|| ApiError::BadQuery {
            field: "state".into(),
            message: "must be queued, running, completed, failed, aborted or interrupted".into(),
        })?),
    };
    let verdict = match q.0.get("verdict").map(String::as_str) {
        None => None,
        Some("pass") => Some(Verdict::Pass),
        Some("fail") => Some(Verdict::Fail),
        Some(_) => {
            return Err(ApiError::BadQuery {
                field: "verdict".into(),
                message: "must be pass or fail".into(),
            });
        }
    };
    Ok(RunFilter {
        bench: q.bounded_text(&super::bounds::RUNS_BENCH)?,
        profile: q.bounded_text(&super::bounds::RUNS_PROFILE)?,
        state,
        verdict,
    })
}
