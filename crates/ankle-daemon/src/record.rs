//! The run as the HTTP API and the records see it: request, state, metrics,
//! measurements, verdict.

use std::collections::BTreeMap;

use ankle_analysis::RunMetrics;
use ankle_profile::GainSet;
use ankle_protocol::ControllerKind;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// The ranges the daemon accepts for the numeric fields of a request
/// (inclusive). They keep every value meaningful to the MCU and exact
/// enough after the wire's conversion (f32; milliseconds as u32); the
/// OpenAPI schema states the same numbers (checked by a test).
pub mod bounds {
    /// Any angle, degrees (the profile's `[limits]` narrow it further).
    pub const ANGLE_DEG: (f64, f64) = (-180.0, 180.0);
    /// Run length, seconds: one control period at least; at most
    /// `ankle_profile::MAX_DURATION_S` (the profile's
    /// `limits.max_run_duration_s` narrows it).
    pub const DURATION_S: (f64, f64) = (0.001, 86_400.0);
    /// Sine angular frequency, rad/s.
    pub const OMEGA_RAD_S: (f64, f64) = (0.0, 1_000.0);
    /// Chirp frequencies, Hz (the 1 kHz control loop's Nyquist limit).
    pub const FREQUENCY_HZ: (f64, f64) = (0.0, 500.0);
    /// Ramp rate, degrees per second (and > 0).
    pub const RATE_DEG_S: (f64, f64) = (0.0, 100_000.0);
    /// Leak orifice diameter, mm (and > 0).
    pub const LEAK_ORIFICE_MM: (f64, f64) = (0.0, 10.0);
    /// Load mass, kg.
    pub const LOAD_KG: (f64, f64) = (0.0, 50.0);
    /// Most points of a point table.
    pub const MAX_POINTS: usize = 100_000;
    /// Largest accepted seed: the OpenAPI document's `int64` range (the
    /// plant takes any `u64`).
    pub const MAX_SEED: u64 = i64::MAX as u64;
    /// Most frames per million of a frame fault.
    pub const PER_MILLION_MAX: u64 = 1_000_000;
}

/// `POST /api/v1/runs` body: what to run on the bench.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RunRequest {
    /// Bench profile name (see `GET /api/v1/profiles`), e.g. `multi-pma-4`.
    #[schema(example = "multi-pma-4")]
    pub profile: String,
    /// The reference trajectory θd(t).
    pub trajectory: TrajectoryRequest,
    /// Load mass m2, kilograms (default: the profile's load).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub load_kg: Option<f64>,
    /// Seed of the plant's sensor noise (emulator only; default 1; at most
    /// 2⁶³ − 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// Gain set of the profile: `simulation` or `experiment` (default: the
    /// profile's default gain set).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<String>)]
    pub gains: Option<GainSet>,
    /// Control law: `paper` (the paper's PID + force matching) or `model`
    /// (model-based feed-forward, docs/model.md §3.5) (default: the profile's
    /// `[control] controller`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller: Option<Controller>,
    /// Measurement limits by measurement name (see [`MEASUREMENT_NAMES`]);
    /// they override the profile's and the daemon's defaults.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub limits: BTreeMap<String, MeasurementLimit>,
    /// Faults to inject into a virtual bench (emulator only).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub faults: Vec<FaultRequest>,
    /// The bench to run on (`GET /api/v1/benches`). Without it: this
    /// daemon's bench (SQLite), or the first free bench of the lab serving
    /// `profile` (PostgreSQL).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(example = "rig-2")]
    pub bench: Option<String>,
    /// Who submits the run (a bench leased by someone else refuses it);
    /// default `anonymous`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(example = "alice")]
    pub submitted_by: Option<String>,
}

/// A control law, by its name (`ankle_profile::CONTROLLER_NAMES`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Controller {
    /// The paper's PID + 20 Hz PWM + force-matching recruitment.
    Paper,
    /// Model-based feed-forward (docs/model.md §3.5).
    Model,
}

impl Controller {
    /// The firmware's law.
    pub fn kind(self) -> ControllerKind {
        match self {
            Self::Paper => ControllerKind::Paper,
            Self::Model => ControllerKind::ModelBased,
        }
    }

    /// The name of the firmware's law `kind`.
    pub fn of(kind: ControllerKind) -> Self {
        match kind {
            ControllerKind::Paper => Self::Paper,
            ControllerKind::ModelBased => Self::Model,
        }
    }

    /// Its name (`paper`, `model`).
    pub fn as_str(self) -> &'static str {
        ankle_profile::controller_name(self.kind())
    }
}

/// A reference trajectory, tagged by `kind`. Angles in degrees, times in seconds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum TrajectoryRequest {
    /// θd = offset + amplitude · sin(ω t).
    Sine {
        /// Amplitude, degrees.
        amplitude_deg: f64,
        /// Angular frequency ω, rad/s.
        omega_rad_s: f64,
        /// Offset, degrees.
        #[serde(default)]
        offset_deg: f64,
        /// Run length, seconds.
        duration_s: f64,
    },
    /// θd = from before `at_s`, `to` afterwards.
    Step {
        /// Angle before the step, degrees.
        from_deg: f64,
        /// Angle after the step, degrees.
        to_deg: f64,
        /// Time of the step, seconds.
        at_s: f64,
        /// Run length, seconds.
        duration_s: f64,
    },
    /// θd moves from `from_deg` towards `to_deg` at `rate_deg_s`, then holds.
    Ramp {
        /// Start angle, degrees.
        from_deg: f64,
        /// End angle, degrees.
        to_deg: f64,
        /// Rate magnitude, degrees per second.
        rate_deg_s: f64,
        /// Run length, seconds.
        duration_s: f64,
    },
    /// Linear chirp θd = amplitude · sin(2π (f0 t + (f1 − f0) t² / (2 T))).
    Chirp {
        /// Amplitude, degrees.
        amplitude_deg: f64,
        /// Start frequency, hertz.
        f0_hz: f64,
        /// End frequency (reached at t = duration), hertz.
        f1_hz: f64,
        /// Run length T, seconds.
        duration_s: f64,
    },
    /// Piecewise-linear table of points (sent to the MCU in chunks).
    Points {
        /// Vertices, strictly increasing in time.
        points: Vec<PointRequest>,
        /// Run length, seconds (θd holds after the last point).
        duration_s: f64,
    },
}

impl TrajectoryRequest {
    /// Run length, seconds.
    pub fn duration_s(&self) -> f64 {
        match self {
            Self::Sine { duration_s, .. }
            | Self::Step { duration_s, .. }
            | Self::Ramp { duration_s, .. }
            | Self::Chirp { duration_s, .. }
            | Self::Points { duration_s, .. } => *duration_s,
        }
    }
}

/// One vertex of a [`TrajectoryRequest::Points`] table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PointRequest {
    /// Time since start, seconds.
    pub t_s: f64,
    /// Desired angle, degrees.
    pub angle_deg: f64,
}

/// Lower and/or upper limit of one measurement (OpenHTF style: the
/// measurement passes when `min <= value <= max`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct MeasurementLimit {
    /// Lowest passing value (inclusive).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
    /// Highest passing value (inclusive).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
}

/// The measurements a run produces, by name (each with its unit in its name).
pub const MEASUREMENT_NAMES: &[&str] = &[
    "samples",
    "rmse_deg",
    "err_min_deg",
    "err_max_deg",
    "stall_time_s",
    "missing_samples",
    "corrupted_frames",
    "dropped_frames",
    "duplicate_samples",
    "reordered_samples",
    "surplus_samples",
    "rate_violations",
];

/// A fault injected into a virtual bench.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FaultRequest {
    /// Bench time after start at which to inject it, seconds (0 = before start).
    #[serde(default)]
    pub at_s: f64,
    /// The fault.
    pub fault: FaultKind,
}

/// Side of the antagonistic drive.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum SideName {
    /// Side A (agonist for positive rotation).
    A,
    /// Side B.
    B,
}

/// The faults a virtual bench can inject (mirrors the protocol's `FaultInjection`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum FaultKind {
    /// Flip a bit in this many of every million MCU → host frames.
    CorruptFrames {
        /// Frames per million.
        per_million: u32,
    },
    /// Drop this many of every million MCU → host frames.
    DropFrames {
        /// Frames per million.
        per_million: u32,
    },
    /// Reset the virtual MCU.
    McuReset,
    /// A valve stays in one position.
    StuckValve {
        /// Side of the valve.
        side: SideName,
        /// PMA index on that side, 0-based.
        index: u8,
        /// Stuck open (`true`) or closed.
        open: bool,
    },
    /// A PMA leaks through an extra orifice.
    LeakingPma {
        /// Side of the PMA.
        side: SideName,
        /// PMA index on that side, 0-based.
        index: u8,
        /// Leak orifice diameter, millimetres.
        leak_orifice_mm: f64,
    },
    /// Add an offset to the encoder once.
    EncoderGlitch {
        /// Offset, encoder counts.
        counts: i32,
    },
    /// The force transducer repeats its last value.
    FrozenForceSensor,
}

/// Life cycle of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum RunState {
    /// Waiting for the bench.
    Queued,
    /// On the bench.
    Running,
    /// The trajectory ran to its end.
    Completed,
    /// Ended by a fault, a limit, e-stop or link loss (see `reason`).
    Failed,
    /// Ended by the operator (`POST /runs/{id}/abort`).
    Aborted,
    /// It was running when the daemon stopped; found so at the next start.
    Interrupted,
}

impl RunState {
    /// Name as stored and serialised.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Queued => "queued",
            Self::Running => "running",
            Self::Completed => "completed",
            Self::Failed => "failed",
            Self::Aborted => "aborted",
            Self::Interrupted => "interrupted",
        }
    }

    /// Parse a stored name.
    pub fn parse(name: &str) -> Option<Self> {
        [
            Self::Queued,
            Self::Running,
            Self::Completed,
            Self::Failed,
            Self::Aborted,
            Self::Interrupted,
        ]
        .into_iter()
        .find(|s| s.as_str() == name)
    }

    /// Whether the run has ended.
    pub fn is_finished(self) -> bool {
        !matches!(self, Self::Queued | Self::Running)
    }
}

/// Outcome of the measurements.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Completed and every measurement within its limits.
    Pass,
    /// Not completed, or a measurement outside its limits.
    Fail,
}

impl Verdict {
    /// Name as stored.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Pass => "pass",
            Self::Fail => "fail",
        }
    }

    /// Parse a stored name.
    pub fn parse(name: &str) -> Option<Self> {
        [Self::Pass, Self::Fail]
            .into_iter()
            .find(|v| v.as_str() == name)
    }
}

/// One measurement of a finished run, with its limits and outcome.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Measurement {
    /// Name (see [`MEASUREMENT_NAMES`]); the unit is in the name.
    pub name: String,
    /// Measured value (`null` when the run gave none, e.g. no samples).
    pub value: Option<f64>,
    /// Lowest passing value.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
    /// Highest passing value.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
    /// `pass` or `fail`.
    pub outcome: Verdict,
}

/// Run metrics: the shared `ankle-analysis` metrics plus link accounting.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct RunMetricsView {
    /// The metrics of `ankle-analysis` (`samples`, `rmse_deg`, `err_min_deg`,
    /// `err_max_deg`, `stall_time_s`, `recruitment_histogram`, …), flattened.
    #[serde(flatten)]
    pub analysis: RunMetrics,
    /// Frames received during the run that failed their CRC, COBS,
    /// length or payload decoding (each bad frame counts one).
    pub corrupted_frames: u64,
    /// Frames the MCU sent during the run that never arrived, by the
    /// link's envelope sequence numbers (every message kind): the numbers
    /// skipped and not received later. A swapped pair or a duplicate is
    /// not a drop.
    pub dropped_frames: u64,
    /// Telemetry samples the MCU says it produced during the run (its
    /// end-of-run report; `None` when that report did not arrive).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mcu_reported_samples: Option<u64>,
    /// The accounting of the run's samples by sequence number: frames
    /// received, distinct samples, duplicates dropped, reordered, late,
    /// missing (against the MCU's own count too), surplus, rate violations.
    #[serde(default)]
    pub accounting: ankle_analysis::AccountingStats,
}

/// Progress of a running run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Progress {
    /// Bench time since start, seconds.
    pub elapsed_s: f64,
    /// Run length, seconds.
    pub duration_s: f64,
    /// Samples received so far.
    pub samples: u64,
}

/// An entry of a run's event log (state changes, faults, operator actions).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct RunEvent {
    /// Host time, RFC 3339.
    pub at: String,
    /// Bench (MCU) time, microseconds, when known.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bench_time_us: Option<u64>,
    /// What the event is about.
    pub kind: RunEventKind,
    /// Human-readable text.
    pub text: String,
}

/// What a run event is about.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize, ToSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum RunEventKind {
    /// The MCU changed state (`State` frame).
    State,
    /// The MCU reported a fault, or a fault was injected.
    Fault,
    /// A `Log` frame of the MCU.
    Log,
    /// The operator asked for something (abort, e-stop).
    Operator,
    /// The link went stale, answers again, or was lost.
    Link,
    /// The run itself: started, finished, ended by the daemon.
    Run,
    /// The MCU broke the protocol (e.g. telemetry faster than configured).
    Protocol,
    /// The bench was brought back to a known state after the run.
    Bench,
}

impl RunEventKind {
    /// Every kind.
    pub const ALL: [Self; 8] = [
        Self::State,
        Self::Fault,
        Self::Log,
        Self::Operator,
        Self::Link,
        Self::Run,
        Self::Protocol,
        Self::Bench,
    ];

    /// Name as stored and sent.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::State => "state",
            Self::Fault => "fault",
            Self::Log => "log",
            Self::Operator => "operator",
            Self::Link => "link",
            Self::Run => "run",
            Self::Protocol => "protocol",
            Self::Bench => "bench",
        }
    }

    /// The kind named `name`, if it is one.
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.as_str() == name)
    }

    /// Events a device can produce at will (bounded harder per run).
    pub fn is_chatty(self) -> bool {
        matches!(self, Self::Log | Self::Protocol)
    }
}

/// A run, as `GET /api/v1/runs/{id}` returns it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Run {
    /// Run id.
    pub id: i64,
    /// Life-cycle state.
    pub state: RunState,
    /// The request, with defaults filled in from the profile.
    pub request: RunRequest,
    /// When it was submitted, RFC 3339.
    pub created_at: String,
    /// When it started on the bench, RFC 3339.
    pub started_at: Option<String>,
    /// When it ended, RFC 3339.
    pub finished_at: Option<String>,
    /// Progress while running.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub progress: Option<Progress>,
    /// Metrics (once finished; partial for an interrupted run).
    pub metrics: Option<RunMetricsView>,
    /// Measurements against their limits (once finished).
    pub measurements: Vec<Measurement>,
    /// `pass` / `fail`, once finished.
    pub verdict: Option<Verdict>,
    /// Why it failed, was aborted or interrupted.
    pub reason: Option<String>,
    /// The bench that runs or ran it (`null` while queued for any bench of
    /// its profile).
    pub bench_id: Option<String>,
    /// Who submitted it.
    pub submitted_by: String,
    /// Its suite, if it is part of one.
    pub suite_id: Option<i64>,
    /// A summary of the run's event log (the log itself, paged:
    /// `GET /runs/{id}/events`).
    pub event_summary: RunEventSummary,
    /// The run held against its model (docs/model.md §5): in `GET
    /// /runs/{id}` once the run ended with samples.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub twin: Option<crate::twin_record::TwinView>,
    /// Its files retention removed (`--keep-days`, `--keep-gb`): which,
    /// when, by which rule. Empty while every file is kept.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub pruned: Vec<crate::store::pruning::PrunedFile>,
}

/// Most events one run's log keeps ([`MAX_CHATTY_EVENTS`] of them at most
/// of the kinds a device can flood: `log` and `protocol`); what comes
/// beyond is counted per kind (`folded`), not stored.
pub const MAX_RUN_EVENTS: u64 = 1_000;
/// Most `log` and `protocol` events one run's log keeps.
pub const MAX_CHATTY_EVENTS: u64 = 200;
/// Events in [`RunEventSummary::latest`].
pub const SUMMARY_LATEST_EVENTS: u64 = 10;
/// Most events per page of `GET /runs/{id}/events`.
pub const MAX_EVENTS_PER_PAGE: u64 = 500;

/// A small summary of a run's event log.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct RunEventSummary {
    /// Events stored (at most [`MAX_RUN_EVENTS`] plus the folding note).
    pub total: u64,
    /// Events of the run that were not stored, beyond the run's bound (a
    /// device flooding `Log` frames): their count.
    pub folded: u64,
    /// Stored events per kind.
    pub by_kind: BTreeMap<RunEventKind, u64>,
    /// The last few stored events (at most 10), oldest first.
    pub latest: Vec<RunEvent>,
}

/// A page of a run's event log, oldest first.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct RunEventPage {
    /// The events of this page.
    pub events: Vec<RunEvent>,
    /// Events stored.
    pub total: u64,
    /// Events of the run not stored, beyond its bound (counted, see
    /// [`RunEventSummary::folded`]).
    pub folded: u64,
    /// Page number, from 1.
    pub page: u64,
    /// Events per page.
    pub per_page: u64,
}

/// A page of runs, newest first.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct RunPage {
    /// The runs of this page.
    pub runs: Vec<Run>,
    /// Total number of runs.
    pub total: u64,
    /// Page number, from 1.
    pub page: u64,
    /// Runs per page.
    pub per_page: u64,
}
