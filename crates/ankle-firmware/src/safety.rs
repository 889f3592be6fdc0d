//! The safety supervisor's vocabulary: states, reason codes, faults, command
//! errors, and the per-period checks (limits, sensor plausibility).
//!
//! `BenchState` and `Reason` mirror the protocol's enums variant for variant
//! with the same discriminants, so the edge maps them with a `match` (or
//! `as u8`).
//!
//! ```text
//!             arm                start             trajectory done
//!  Disarmed ───────▶ Armed ───────────▶ Running ──────────────────▶ Armed
//!     ▲    ◀─────────  │ ◀──── Stopping ◀──┘ stop        (stop: Armed → Disarmed)
//!     │       stop     │ abort/fault │ abort/fault
//!     │ stop           ▼             ▼
//!     └──────────── SafeState ◀──────┘          any ──estop──▶ EStopLatched
//!                                                Disarmed ◀──estop_reset──┘
//! ```
//! In every state but Running and Stopping all valves are closed (supply
//! shut, PMAs vented). Faults are looked for in Armed, Running and Stopping.

use crate::board::{DEG_PER_COUNT, Side};
use crate::config::SafetyLimits;
use crate::trajectory::TrajectoryError;

/// State of the safety supervisor (mirror of the protocol's `BenchState`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum BenchState {
    /// Valves closed (PMAs vented); configure, set the trajectory, arm.
    Disarmed = 0,
    /// Configured, trajectory loaded, watchdog running; valves closed; ready for `start`.
    Armed = 1,
    /// Following the trajectory.
    Running = 2,
    /// Controlled stop: the reference ramps to 0° under control, then → Armed.
    Stopping = 3,
    /// Safe state after a fault or abort: valves closed; `stop` acknowledges → Disarmed.
    SafeState = 4,
    /// Emergency stop latched: valves closed until `estop_reset`.
    EStopLatched = 5,
}

impl BenchState {
    /// Whether the supervisor watches limits and heartbeat in this state.
    pub const fn is_active(self) -> bool {
        matches!(
            self,
            BenchState::Armed | BenchState::Running | BenchState::Stopping
        )
    }

    /// Whether the control law drives the valves in this state.
    pub const fn is_controlling(self) -> bool {
        matches!(self, BenchState::Running | BenchState::Stopping)
    }
}

/// Why something happened (mirror of the protocol's `Reason`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Reason {
    /// No particular reason (initial state).
    None = 0,
    /// A host command (arm, start).
    HostCommand = 1,
    /// The trajectory reached its end.
    TrajectoryDone = 2,
    /// `stop` (controlled stop, or acknowledging a safe state).
    HostStop = 3,
    /// `abort` (immediate safe state).
    HostAbort = 4,
    /// Emergency stop.
    EStop = 5,
    /// The e-stop latch was released.
    EStopReset = 6,
    /// No heartbeat within `heartbeat_timeout_ms` (MCU time).
    HeartbeatLost = 7,
    /// The angle left `[angle_min_deg, angle_max_deg]`.
    AngleLimit = 8,
    /// A side pressure exceeded `pressure_max_mpa`.
    PressureLimit = 9,
    /// |F_A − F_B| exceeded `force_max_n`.
    ForceLimit = 10,
    /// A sensor reading is invalid or implausible (see `SENSOR_*` detail codes).
    SensorFault = 11,
    /// Firmware internal error (see `INTERNAL_*` detail codes).
    InternalFault = 12,
    /// The MCU (re)started.
    McuReset = 13,
    /// The configuration was rejected or is missing.
    ConfigInvalid = 14,
}

impl Reason {
    /// Whether a safe state with this reason counts as a fault (flag `FAULT`).
    pub const fn is_fault(self) -> bool {
        matches!(
            self,
            Reason::HeartbeatLost
                | Reason::AngleLimit
                | Reason::PressureLimit
                | Reason::ForceLimit
                | Reason::SensorFault
                | Reason::InternalFault
        )
    }
}

/// `Fault::detail` of a [`Reason::SensorFault`]: the force reading is NaN or infinite.
pub const SENSOR_FORCE_INVALID: i32 = 1;
/// `Fault::detail` of a [`Reason::SensorFault`]: side A pressure NaN, infinite or below −0.1 MPa.
pub const SENSOR_PRESSURE_A_INVALID: i32 = 2;
/// `Fault::detail` of a [`Reason::SensorFault`]: side B pressure NaN, infinite or below −0.1 MPa.
pub const SENSOR_PRESSURE_B_INVALID: i32 = 3;
/// `Fault::detail` of a [`Reason::SensorFault`]: the encoder moved faster than
/// [`MAX_PLAUSIBLE_SPEED_DEG_S`] between two periods.
pub const SENSOR_ENCODER_JUMP: i32 = 4;
/// `Fault::detail` of a [`Reason::InternalFault`]: `now_us` went backwards.
pub const INTERNAL_CLOCK_BACKWARDS: i32 = 1;
/// `Fault::detail` of a [`Reason::InternalFault`]: the point table ran dry
/// (the host did not stream vertices in time).
pub const INTERNAL_TABLE_UNDERRUN: i32 = 2;

/// Fastest the ankle can plausibly turn; a faster encoder change is a sensor fault, °/s.
pub const MAX_PLAUSIBLE_SPEED_DEG_S: f32 = 2_000.0;
/// Lowest plausible gauge pressure (a gauge cannot read far below 0), MPa.
pub const MIN_PLAUSIBLE_PRESSURE_MPA: f32 = -0.1;

/// A transition of the supervisor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StateChange {
    /// State before.
    pub from: BenchState,
    /// State after.
    pub state: BenchState,
    /// Why.
    pub reason: Reason,
}

/// A fault that sent the bench to the safe state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Fault {
    /// Which fault.
    pub reason: Reason,
    /// Detail, as the protocol's `Fault::detail`: the angle in millidegrees
    /// (`AngleLimit`), pressure in kPa (`PressureLimit`), force in centinewtons
    /// (`ForceLimit`), ms since the last heartbeat (`HeartbeatLost`), a
    /// `SENSOR_*` / `INTERNAL_*` code otherwise.
    pub detail: i32,
}

/// Sensor readings of one control period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Readings {
    /// Encoder, counts.
    pub encoder_counts: i32,
    /// Force transducer F_A − F_B, N.
    pub force_n: f32,
    /// Side A pressure, MPa gauge.
    pub pressure_a_mpa: f32,
    /// Side B pressure, MPa gauge.
    pub pressure_b_mpa: f32,
}

impl Readings {
    /// Angle θ, degrees.
    pub fn angle_deg(&self) -> f32 {
        crate::board::counts_to_deg(self.encoder_counts)
    }

    /// Pressure of `side`, MPa gauge.
    pub fn pressure_mpa(&self, side: Side) -> f32 {
        match side {
            Side::A => self.pressure_a_mpa,
            Side::B => self.pressure_b_mpa,
        }
    }
}

/// Sensor plausibility: finite force, plausible pressures, no encoder jump
/// since `previous_counts` over `dt_s`.
pub fn check_sensors(r: &Readings, previous_counts: Option<i32>, dt_s: f32) -> Option<Fault> {
    let sensor = |detail| {
        Some(Fault {
            reason: Reason::SensorFault,
            detail,
        })
    };
    if !r.force_n.is_finite() {
        return sensor(SENSOR_FORCE_INVALID);
    }
    if !plausible_pressure(r.pressure_a_mpa) {
        return sensor(SENSOR_PRESSURE_A_INVALID);
    }
    if !plausible_pressure(r.pressure_b_mpa) {
        return sensor(SENSOR_PRESSURE_B_INVALID);
    }
    if let Some(prev) = previous_counts {
        let step_deg = r.encoder_counts.wrapping_sub(prev).unsigned_abs() as f32 * DEG_PER_COUNT;
        if step_deg > MAX_PLAUSIBLE_SPEED_DEG_S * dt_s {
            return sensor(SENSOR_ENCODER_JUMP);
        }
    }
    None
}

fn plausible_pressure(p_mpa: f32) -> bool {
    p_mpa.is_finite() && p_mpa >= MIN_PLAUSIBLE_PRESSURE_MPA
}

/// Angle, pressure and force limits (readings assumed plausible).
pub fn check_limits(r: &Readings, limits: &SafetyLimits) -> Option<Fault> {
    let angle_deg = r.angle_deg();
    if angle_deg < limits.angle_min_deg || angle_deg > limits.angle_max_deg {
        return Some(Fault {
            reason: Reason::AngleLimit,
            detail: round_i32(angle_deg * 1000.0),
        });
    }
    let p_max = r.pressure_a_mpa.max(r.pressure_b_mpa);
    if p_max > limits.pressure_max_mpa {
        return Some(Fault {
            reason: Reason::PressureLimit,
            detail: round_i32(p_max * 1000.0),
        });
    }
    if r.force_n.abs() > limits.force_max_n {
        return Some(Fault {
            reason: Reason::ForceLimit,
            detail: round_i32(r.force_n * 100.0),
        });
    }
    None
}

fn round_i32(x: f32) -> i32 {
    // `as` saturates; NaN cannot reach here (checked by `check_sensors`).
    libm::roundf(x) as i32
}

/// A command of the supervisor (for [`CommandError`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Command {
    /// `configure`.
    Configure,
    /// `set_trajectory`.
    SetTrajectory,
    /// `begin_points`.
    BeginPoints,
    /// `push_points`.
    PushPoints,
    /// `arm`.
    Arm,
    /// `start`.
    Start,
    /// `stop`.
    Stop,
    /// `abort`.
    Abort,
    /// `estop_reset`.
    EStopReset,
}

/// Why a command was refused (nothing changed).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum CommandError {
    /// The command is not allowed in the current state (protocol `BadState`).
    #[error("{command:?} is not allowed in state {state:?}")]
    BadState {
        /// The command.
        command: Command,
        /// The state it met.
        state: BenchState,
    },
    /// The e-stop is latched: only `estop_reset` (protocol `EStopLatched`).
    #[error("{command:?} refused: e-stop latched")]
    EStopLatched {
        /// The command.
        command: Command,
    },
    /// No valid configuration yet (protocol `NotConfigured`).
    #[error("no configuration")]
    NotConfigured,
    /// No trajectory, or an empty point table (protocol `NoTrajectory`).
    #[error("no trajectory")]
    NoTrajectory,
    /// The configuration failed validation (protocol `BadConfig`).
    #[error("bad configuration: {0}")]
    BadConfig(#[from] crate::config::ConfigError),
    /// The trajectory or chunk was refused (protocol `BadTrajectory`,
    /// `ChunkOutOfOrder`, `TableFull`).
    #[error("bad trajectory: {0}")]
    BadTrajectory(#[from] TrajectoryError),
}
