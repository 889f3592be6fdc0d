//! The safety supervisor's vocabulary: states, reason codes, faults, command
//! errors, and the per-period checks (limits, sensor plausibility).
//!
//! States, reasons, state changes and faults are the protocol's own types
//! ([`BenchState`], [`Reason`], [`StateChange`], [`Fault`], the detail codes
//! of `ankle_protocol::fault_detail`): the supervisor reports in the wire's
//! vocabulary, nothing to map.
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

pub use ankle_protocol::fault_detail::{
    INTERNAL_CLOCK_BACKWARDS, INTERNAL_TABLE_UNDERRUN, SENSOR_ENCODER_JUMP, SENSOR_FORCE_INVALID,
    SENSOR_PRESSURE_A_INVALID, SENSOR_PRESSURE_B_INVALID,
};
pub use ankle_protocol::{BenchState, Fault, Reason, StateChange};
use ankle_protocol::{CommandKind, ConfigError, ErrorCode, SafetyLimits};

use crate::board::{DEG_PER_COUNT, Side};
use crate::trajectory::TrajectoryError;

/// Fastest the ankle can plausibly turn; a faster encoder change is a sensor fault, °/s.
pub const MAX_PLAUSIBLE_SPEED_DEG_S: f32 = 2_000.0;
/// Lowest plausible gauge pressure (a gauge cannot read far below 0), MPa.
pub const MIN_PLAUSIBLE_PRESSURE_MPA: f32 = -0.1;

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

/// Why a command was refused (nothing changed).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum CommandError {
    /// The command is not allowed in the current state (protocol `BadState`).
    #[error("{command} is not allowed in state {state:?}")]
    BadState {
        /// The command.
        command: CommandKind,
        /// The state it met.
        state: BenchState,
    },
    /// The e-stop is latched: only `estop_reset` (protocol `EStopLatched`).
    #[error("{command} refused: e-stop latched")]
    EStopLatched {
        /// The command.
        command: CommandKind,
    },
    /// Refused by the protocol's state machine with another code (a
    /// platform command reaching the core: `NotVirtual`).
    #[error("{command} refused: {code:?}")]
    Refused {
        /// The command.
        command: CommandKind,
        /// The code.
        code: ErrorCode,
    },
    /// No valid configuration yet (protocol `NotConfigured`).
    #[error("no configuration")]
    NotConfigured,
    /// No trajectory, or an empty point table (protocol `NoTrajectory`).
    #[error("no trajectory")]
    NoTrajectory,
    /// The configuration failed validation (protocol `BadConfig`).
    #[error("bad configuration: {0}")]
    BadConfig(#[from] ConfigError),
    /// The trajectory or chunk was refused (protocol `BadTrajectory`,
    /// `ChunkOutOfOrder`, `Busy`, `TableFull`).
    #[error("bad trajectory: {0}")]
    BadTrajectory(#[from] TrajectoryError),
}

impl CommandError {
    /// The refusal of `command` in `state` with the state machine's `code`
    /// (`ankle_protocol::contract::admit`).
    pub const fn from_code(command: CommandKind, state: BenchState, code: ErrorCode) -> Self {
        match code {
            ErrorCode::BadState => CommandError::BadState { command, state },
            ErrorCode::EStopLatched => CommandError::EStopLatched { command },
            ErrorCode::NotConfigured => CommandError::NotConfigured,
            ErrorCode::NoTrajectory => CommandError::NoTrajectory,
            code => CommandError::Refused { command, code },
        }
    }

    /// The protocol's error code for this refusal (what the `Nack` carries).
    pub const fn code(&self) -> ErrorCode {
        match self {
            CommandError::BadState { .. } => ErrorCode::BadState,
            CommandError::EStopLatched { .. } => ErrorCode::EStopLatched,
            CommandError::Refused { code, .. } => *code,
            CommandError::NotConfigured => ErrorCode::NotConfigured,
            CommandError::NoTrajectory => ErrorCode::NoTrajectory,
            CommandError::BadConfig(_) => ErrorCode::BadConfig,
            CommandError::BadTrajectory(t) => match t {
                TrajectoryError::ChunkOutOfOrder { .. } => ErrorCode::ChunkOutOfOrder,
                TrajectoryError::WindowFull { .. } => ErrorCode::Busy,
                TrajectoryError::TooManyPoints { .. } => ErrorCode::TableFull,
                _ => ErrorCode::BadTrajectory,
            },
        }
    }
}
