//! The filters of `GET /runs` (`bench`, `profile`, `state`, `verdict`).

use super::error::ApiError;
use super::extract::ApiQuery;
use crate::runs::model::{RunState, Verdict};
use crate::store::run_filter::RunFilter;

/// Longest `bench` / `profile` value, characters.
const MAX_NAME_CHARS: usize = 128;

fn name(q: &ApiQuery, field: &str) -> Result<Option<String>, ApiError> {
    match q.0.get(field) {
        None => Ok(None),
        Some(v) if v.is_empty() || v.chars().count() > MAX_NAME_CHARS => Err(ApiError::BadQuery {
            field: field.into(),
            message: format!("must be 1 to {MAX_NAME_CHARS} characters"),
        }),
        Some(v) if v.chars().any(char::is_control) => Err(ApiError::BadQuery {
            field: field.into(),
            message: "must not contain control characters".into(),
        }),
        Some(v) => Ok(Some(v.clone())),
    }
}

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
        bench: name(q, "bench")?,
        profile: name(q, "profile")?,
        state,
        verdict,
    })
}
