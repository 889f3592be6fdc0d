//! Live events for `GET /api/v1/events` (server-sent events).

use ankle_analysis::SampleRow;
use serde::Serialize;
use tokio::sync::broadcast;
use utoipa::ToSchema;

use crate::link::LinkState;
use crate::record::RunState;

/// A live sample as sent on the event stream: the run's id and the
/// sample's [`SampleRow`] (the row of the run's samples CSV), flattened.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, ToSchema)]
pub struct LiveSample {
    /// Run the sample belongs to.
    pub run_id: i64,
    /// The sample, as in the run's samples CSV.
    #[serde(flatten)]
    pub row: SampleRow,
}

/// One event of the live stream; the SSE `event:` name is [`DaemonEvent::name`].
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum DaemonEvent {
    /// A run changed state.
    RunState {
        /// Run id.
        run_id: i64,
        /// New state.
        state: RunState,
        /// Reason, when it ended otherwise than completed.
        reason: Option<String>,
    },
    /// A sample of the running run (every one; the stream decimates per client).
    Sample(LiveSample),
    /// A bench event (state change, fault, log).
    Bench {
        /// Run id, when a run is on the bench.
        run_id: Option<i64>,
        /// Bench time, µs, when known.
        bench_time_us: Option<u64>,
        /// Text.
        text: String,
    },
    /// The link connected, went stale, answers again, or was lost.
    Link {
        /// `true` when connected and answering.
        connected: bool,
        /// The link's state (`connected`, `stale`, `disconnected`).
        state: LinkState,
        /// Detail.
        text: String,
    },
}

impl DaemonEvent {
    /// SSE event name.
    pub fn name(&self) -> &'static str {
        match self {
            Self::RunState { .. } => "run",
            Self::Sample(_) => "sample",
            Self::Bench { .. } => "bench",
            Self::Link { .. } => "link",
        }
    }
}

/// The live event bus (a slow subscriber misses events; it never blocks the bench).
pub type EventBus = broadcast::Sender<DaemonEvent>;
