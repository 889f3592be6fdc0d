//! The twin as the HTTP API and the records see it: a run's comparison
//! with its model, and a bench's calibrations. Beside `record.rs`, not in
//! `twin/`: the store and the API use these types, and `twin/` uses the
//! store, so they import nothing of ours.

use ankle_analysis::TwinComparison;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// Where a run's twin check is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum TwinState {
    /// The replay is running.
    Pending,
    /// The comparison is there.
    Done,
    /// The replay could not run (see `error`).
    Failed,
}

impl TwinState {
    /// The stored name.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Pending => "pending",
            Self::Done => "done",
            Self::Failed => "failed",
        }
    }

    /// The state of a stored name.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "pending" => Some(Self::Pending),
            "done" => Some(Self::Done),
            "failed" => Some(Self::Failed),
            _ => None,
        }
    }
}

/// A run held against its model (`GET /runs/{id}` → `twin`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct TwinView {
    /// `pending`, `done` or `failed`.
    pub state: TwinState,
    /// The bench's calibration the model used (0: the profile as it is).
    pub params_version: i64,
    /// The comparison once done (`angle_rmse_deg`, `angle_max_abs_deg`,
    /// `pressure_rmse_kpa` {a, b}, `valve_agreement`,
    /// `recruitment_agreement`, `largest_divergence_s`, sample counts), flattened.
    #[serde(flatten, default, skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Object)]
    pub comparison: Option<TwinComparison>,
    /// The profile's `[twin] max_angle_rmse_deg`, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_angle_rmse_deg: Option<f64>,
    /// `pass` / `fail` against that limit, once done.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub outcome: Option<crate::record::Verdict>,
    /// Why the replay failed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// `POST /benches/{id}/calibrations` body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CalibrationRequest {
    /// Recorded runs of this bench to fit (1..=16, all of one profile, each
    /// with samples).
    pub runs: Vec<i64>,
    /// Parameters to fit (`ankle-emulator calibrate --list-params`):
    /// `KEY` or `KEY=MIN:MAX` (1..=11).
    pub params: Vec<String>,
    /// A run to report the RMSE on, not fitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub held_out: Option<i64>,
}

/// Where a calibration job is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum CalibrationState {
    /// Fitting.
    Running,
    /// Fitted: a new version of the bench's calibration.
    Done,
    /// The fit could not run (see `error`).
    Failed,
}

impl CalibrationState {
    /// The stored name.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Running => "running",
            Self::Done => "done",
            Self::Failed => "failed",
        }
    }

    /// The state of a stored name.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "running" => Some(Self::Running),
            "done" => Some(Self::Done),
            "failed" => Some(Self::Failed),
            _ => None,
        }
    }
}

/// A calibration job of a bench and, once done, its result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct CalibrationView {
    /// Job id.
    pub id: i64,
    /// The bench.
    pub bench_id: String,
    /// The profile of its runs.
    pub profile: String,
    /// `running`, `done` or `failed`.
    pub state: CalibrationState,
    /// The bench's calibration version it made (once done; 1, 2, …).
    pub version: Option<i64>,
    /// What was asked.
    pub request: CalibrationRequest,
    /// Progress while running: `evaluations`, `budget`, `best_cost`.
    #[schema(value_type = Object)]
    pub progress: Option<serde_json::Value>,
    /// The report once done (fitted values with uncertainty, correlations,
    /// identifiability, residuals before/after, held-out RMSE, replays).
    #[schema(value_type = Object)]
    pub report: Option<serde_json::Value>,
    /// The plant file it made (`--emulate-plant` format).
    pub plant_toml: Option<String>,
    /// Why it failed.
    pub error: Option<String>,
    /// When it was asked, RFC 3339.
    pub created_at: String,
    /// When it ended, RFC 3339.
    pub finished_at: Option<String>,
}
