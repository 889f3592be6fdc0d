//! Live events for `GET /api/v1/events` (server-sent events).

use ankle_protocol::Telemetry;
use serde::Serialize;
use tokio::sync::broadcast;
use utoipa::ToSchema;

use crate::link::LinkState;
use crate::runs::model::RunState;

/// A live sample as sent on the event stream.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, ToSchema)]
pub struct LiveSample {
    /// Run the sample belongs to.
    pub run_id: i64,
    /// MCU time, µs.
    pub mcu_time_us: u64,
    /// Sample sequence.
    pub sample_seq: u32,
    /// Desired angle, degrees.
    pub desired_deg: f64,
    /// Measured angle, degrees.
    pub angle_deg: f64,
    /// Angle error, degrees.
    pub error_deg: f64,
    /// Force F_A − F_B, newtons.
    pub force_n: f64,
    /// Recruited PMAs, side A.
    pub recruited_a: u8,
    /// Recruited PMAs, side B.
    pub recruited_b: u8,
}

impl LiveSample {
    /// The live view of sample `t` of run `run_id`.
    pub fn new(run_id: i64, t: &Telemetry) -> Self {
        Self {
            run_id,
            mcu_time_us: t.mcu_time_us,
            sample_seq: t.sample_seq,
            desired_deg: t.desired_deg(),
            angle_deg: t.angle_deg(),
            error_deg: t.error_deg(),
            force_n: t.force_n(),
            recruited_a: t.recruited_a,
            recruited_b: t.recruited_b,
        }
    }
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
