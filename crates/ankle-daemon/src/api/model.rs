//! The API's own data types (what its handlers answer beside the run
//! model of [`crate::record`]). A leaf: it imports no handler, no
//! extractor and no error conversion.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::link::LinkHealth;
use crate::runs::manager::BenchView;

/// JSON body of every error response.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
pub struct ErrorBody {
    /// Stable code: `malformed_json`, `duplicate_key`, `bad_query`,
    /// `validation_failed`, `unauthorized`, `cross_origin`, `not_found`,
    /// `method_not_allowed`, `timeout`, `conflict`, `payload_too_large`,
    /// `unsupported_media_type`, `misdirected_host`, `ambiguous_host`, `unavailable`, `disk_full`,
    /// `internal`.
    pub error: String,
    /// The request field at fault (dotted path), for validation errors.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub field: Option<String>,
    /// What is wrong.
    pub message: String,
}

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
