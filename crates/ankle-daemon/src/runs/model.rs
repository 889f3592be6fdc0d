//! The run as the HTTP API and the records see it: request, state, metrics,
//! measurements, verdict.

use std::collections::BTreeMap;

use ankle_analysis::RunMetrics;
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
    #[schema(minimum = 0.0, maximum = 50.0)]
    pub load_kg: Option<f64>,
    /// Seed of the plant's sensor noise (emulator only; default 1; at most
    /// 2⁶³ − 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 0, maximum = 9_223_372_036_854_775_807_i64)]
    pub seed: Option<u64>,
    /// Gain set of the profile: `simulation` or `experiment` (default: the
    /// profile's default gain set).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gains: Option<String>,
    /// Control law: `paper` (the paper's PID + force matching) or `model`
    /// (model-based feed-forward, docs/model.md §3.5) (default: the profile's
    /// `[control] controller`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(example = "model")]
    pub controller: Option<String>,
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
    #[schema(example = "rig-2", min_length = 1, max_length = 128)]
    pub bench: Option<String>,
    /// Who submits the run (a bench leased by someone else refuses it);
    /// default `anonymous`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(example = "alice", min_length = 1, max_length = 128)]
    pub submitted_by: Option<String>,
}

/// A reference trajectory, tagged by `kind`. Angles in degrees, times in seconds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum TrajectoryRequest {
    /// θd = offset + amplitude · sin(ω t).
    Sine {
        /// Amplitude, degrees.
        #[schema(minimum = -180.0, maximum = 180.0)]
        amplitude_deg: f64,
        /// Angular frequency ω, rad/s.
        #[schema(minimum = 0.0, maximum = 1000.0)]
        omega_rad_s: f64,
        /// Offset, degrees.
        #[serde(default)]
        #[schema(minimum = -180.0, maximum = 180.0)]
        offset_deg: f64,
        /// Run length, seconds.
        #[schema(minimum = 0.001, maximum = 86400.0)]
        duration_s: f64,
    },
    /// θd = from before `at_s`, `to` afterwards.
    Step {
        /// Angle before the step, degrees.
        #[schema(minimum = -180.0, maximum = 180.0)]
        from_deg: f64,
        /// Angle after the step, degrees.
        #[schema(minimum = -180.0, maximum = 180.0)]
        to_deg: f64,
        /// Time of the step, seconds.
        #[schema(minimum = 0.0, maximum = 86400.0)]
        at_s: f64,
        /// Run length, seconds.
        #[schema(minimum = 0.001, maximum = 86400.0)]
        duration_s: f64,
    },
    /// θd moves from `from_deg` towards `to_deg` at `rate_deg_s`, then holds.
    Ramp {
        /// Start angle, degrees.
        #[schema(minimum = -180.0, maximum = 180.0)]
        from_deg: f64,
        /// End angle, degrees.
        #[schema(minimum = -180.0, maximum = 180.0)]
        to_deg: f64,
        /// Rate magnitude, degrees per second.
        #[schema(exclusive_minimum = 0.0, maximum = 100000.0)]
        rate_deg_s: f64,
        /// Run length, seconds.
        #[schema(minimum = 0.001, maximum = 86400.0)]
        duration_s: f64,
    },
    /// Linear chirp θd = amplitude · sin(2π (f0 t + (f1 − f0) t² / (2 T))).
    Chirp {
        /// Amplitude, degrees.
        #[schema(minimum = -180.0, maximum = 180.0)]
        amplitude_deg: f64,
        /// Start frequency, hertz.
        #[schema(minimum = 0.0, maximum = 500.0)]
        f0_hz: f64,
        /// End frequency (reached at t = duration), hertz.
        #[schema(minimum = 0.0, maximum = 500.0)]
        f1_hz: f64,
        /// Run length T, seconds.
        #[schema(minimum = 0.001, maximum = 86400.0)]
        duration_s: f64,
    },
    /// Piecewise-linear table of points (sent to the MCU in chunks).
    Points {
        /// Vertices, strictly increasing in time.
        points: Vec<PointRequest>,
        /// Run length, seconds (θd holds after the last point).
        #[schema(minimum = 0.001, maximum = 86400.0)]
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
    #[schema(minimum = 0.0, maximum = 86400.0)]
    pub t_s: f64,
    /// Desired angle, degrees.
    #[schema(minimum = -180.0, maximum = 180.0)]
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
    #[schema(minimum = 0.0, maximum = 86400.0)]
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
        #[schema(maximum = 1000000)]
        per_million: u32,
    },
    /// Drop this many of every million MCU → host frames.
    DropFrames {
        /// Frames per million.
        #[schema(maximum = 1000000)]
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
        #[schema(exclusive_minimum = 0.0, maximum = 10.0)]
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
    #[schema(value_type = Object)]
    pub analysis: RunMetrics,
    /// Frames that failed their CRC or COBS decoding during the run.
    pub corrupted_frames: u64,
    /// Samples the MCU produced that never arrived (sequence gaps).
    pub dropped_frames: u64,
    /// Telemetry samples the MCU says it produced during the run (its
    /// end-of-run report; `None` when that report did not arrive).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mcu_reported_samples: Option<u64>,
    /// The accounting of the run's samples by sequence number: frames
    /// received, distinct samples, duplicates dropped, reordered, late,
    /// missing (against the MCU's own count too), surplus, rate violations.
    #[serde(default)]
    #[schema(value_type = Object)]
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
    /// Machine-readable kind: `state`, `fault`, `log`, `operator`, `link`, `run`.
    pub kind: String,
    /// Human-readable text.
    pub text: String,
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
    /// Event log of the run.
    pub events: Vec<RunEvent>,
    /// Its files retention removed (`--keep-days`, `--keep-gb`): which,
    /// when, by which rule. Empty while every file is kept.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub pruned: Vec<crate::store::pruning::PrunedFile>,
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
