//! Every message that crosses the wire between the host and the bench MCU.
//!
//! This module is the bench's interface control document: each message, each
//! field and its unit live here, in the order in which postcard puts them on
//! the wire (field order = declaration order, enum variant index =
//! declaration order starting at 0). Changing anything here changes
//! [`crate::SCHEMA_FINGERPRINT`]. `protocol/SPEC.md` gives the byte-level
//! encoding for implementers that do not use this crate.

use heapless::{String, Vec};
use postcard::experimental::max_size::MaxSize;
use postcard_schema::Schema;
use serde::{Deserialize, Serialize};

/// Encoder counts per revolution of the ankle shaft (GTH08 encoder, 2500 lines
/// in quadrature).
pub const COUNTS_PER_REV: u32 = 10_000;

/// Most trajectory points carried by one [`HostToMcu::PointsChunk`].
pub const POINTS_PER_CHUNK: usize = 16;

/// Capacity (bytes of UTF-8) of [`HelloReply::firmware_name`].
pub const FIRMWARE_NAME_LEN: usize = 24;

/// Capacity (bytes of UTF-8) of [`HelloReply::firmware_version`].
pub const FIRMWARE_VERSION_LEN: usize = 16;

/// Capacity (bytes of UTF-8) of [`McuToHost::Log`] text.
pub const LOG_TEXT_LEN: usize = 64;

/// Most PMAs per side the protocol can describe (the valve mask has 4 bits per side).
pub const MAX_PMAS_PER_SIDE: u8 = 4;

// ---------------------------------------------------------------------------
// Envelope
// ---------------------------------------------------------------------------

/// One message as it travels in a frame, with the sender's sequence number.
///
/// Each direction has its own counter: the sender numbers its frames 0, 1, 2, …
/// (wrapping at `u32::MAX`); the receiver counts gaps (see [`crate::SeqTracker`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Schema, MaxSize)]
pub struct Envelope<M> {
    /// Per-direction sequence number of this frame (no unit; wraps).
    pub seq: u32,
    /// The message.
    pub msg: M,
}

// ---------------------------------------------------------------------------
// Shared small enums
// ---------------------------------------------------------------------------

/// One side of the antagonistic drive.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Schema, MaxSize)]
pub enum Side {
    /// Side A: the agonist for positive (counterclockwise) rotation; contracts as θ grows.
    A,
    /// Side B: the agonist for negative (clockwise) rotation.
    B,
}

impl Side {
    /// +1 for side A, −1 for side B: the sign of the rotation this side drives.
    pub const fn direction(self) -> f32 {
        match self {
            Side::A => 1.0,
            Side::B => -1.0,
        }
    }

    /// The opposite side.
    pub const fn other(self) -> Side {
        match self {
            Side::A => Side::B,
            Side::B => Side::A,
        }
    }
}

/// Why something happened: the reason of a state change, fault or end of run.
///
/// On the wire this is the variant index as a one-byte varint; the explicit
/// discriminants equal those indices.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Schema, MaxSize)]
#[repr(u8)]
pub enum Reason {
    /// No particular reason (e.g. initial state).
    None = 0,
    /// A host command (arm, start, configure) caused it.
    HostCommand = 1,
    /// The trajectory reached its end.
    TrajectoryDone = 2,
    /// The host sent [`HostToMcu::Stop`] (controlled stop).
    HostStop = 3,
    /// The host sent [`HostToMcu::Abort`] (immediate safe state).
    HostAbort = 4,
    /// Emergency stop (host message or hardware input).
    EStop = 5,
    /// The e-stop latch was released by [`HostToMcu::EStopReset`].
    EStopReset = 6,
    /// No heartbeat from the host within `heartbeat_timeout_ms`.
    HeartbeatLost = 7,
    /// The angle left `[angle_min_deg, angle_max_deg]`.
    AngleLimit = 8,
    /// A side pressure exceeded `pressure_max_mpa`.
    PressureLimit = 9,
    /// The force transducer exceeded `force_max_n`.
    ForceLimit = 10,
    /// A sensor reading is implausible (stuck, out of range).
    SensorFault = 11,
    /// Firmware internal error (overrun, invariant broken).
    InternalFault = 12,
    /// The MCU (re)started.
    McuReset = 13,
    /// The configuration was rejected or is missing.
    ConfigInvalid = 14,
}

/// Error code carried by [`McuToHost::Nack`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Schema, MaxSize)]
#[repr(u8)]
pub enum ErrorCode {
    /// The command is not allowed in the current [`BenchState`].
    BadState = 0,
    /// The [`Configure`] message failed validation.
    BadConfig = 1,
    /// The trajectory is invalid (parameters, or points out of order / out of limits).
    BadTrajectory = 2,
    /// An emulator-only command reached real hardware.
    NotVirtual = 3,
    /// The firmware does not implement this feature (e.g. controller kind, mode).
    Unsupported = 4,
    /// The MCU cannot take this now (e.g. point table window full).
    Busy = 5,
    /// [`HostToMcu::Hello`] carried a different `protocol_version`.
    VersionMismatch = 6,
    /// [`HostToMcu::Hello`] carried a different `schema_fingerprint`.
    FingerprintMismatch = 7,
    /// `Arm`/`Start` before a valid [`Configure`].
    NotConfigured = 8,
    /// `Arm`/`Start` before a trajectory was set.
    NoTrajectory = 9,
    /// A [`HostToMcu::PointsChunk`] did not start at the expected offset.
    ChunkOutOfOrder = 10,
    /// The point table exceeds the MCU's capacity.
    TableFull = 11,
    /// Refused because the e-stop is latched.
    EStopLatched = 12,
    /// Refused because the last `Hello` failed (version or fingerprint
    /// mismatch): nothing but a matching `Hello` is accepted until then.
    NoHandshake = 13,
}

/// State of the bench's safety supervisor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Schema, MaxSize)]
#[repr(u8)]
pub enum BenchState {
    /// Valves closed (PMAs vented), waiting for configure / trajectory / arm.
    Disarmed = 0,
    /// Configured and armed: holding, ready for `Start`.
    Armed = 1,
    /// Following the trajectory.
    Running = 2,
    /// Controlled stop in progress (ramping to the safe state).
    Stopping = 3,
    /// Safe state after a fault or abort: all valves closed (PMAs vented).
    SafeState = 4,
    /// Emergency stop latched: safe state until `EStopReset`.
    EStopLatched = 5,
}

impl BenchState {
    /// Whether the supervisor watches limits and heartbeat in this state
    /// (Armed, Running, Stopping).
    pub const fn is_active(self) -> bool {
        matches!(
            self,
            BenchState::Armed | BenchState::Running | BenchState::Stopping
        )
    }

    /// Whether the control law drives the valves in this state (Running, Stopping).
    pub const fn is_controlling(self) -> bool {
        matches!(self, BenchState::Running | BenchState::Stopping)
    }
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

/// Severity of a [`McuToHost::Log`] line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Schema, MaxSize)]
#[repr(u8)]
pub enum LogLevel {
    /// Something failed.
    Error = 0,
    /// Something is suspicious.
    Warn = 1,
    /// Normal operation.
    Info = 2,
    /// Developer detail.
    Debug = 3,
}

// ---------------------------------------------------------------------------
// Configure
// ---------------------------------------------------------------------------

/// Actuation mode (paper section 3, Fig. 6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Schema, MaxSize)]
pub enum Mode {
    /// One PMA per side, always recruited.
    SPma,
    /// Two PMAs per side, always both recruited.
    DPma,
    /// N PMAs per side, recruited by force matching (Fig. 5).
    MultiPma,
}

/// Which control law the firmware runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Schema, MaxSize)]
pub enum ControllerKind {
    /// The paper's PID + PWM + force-matching recruitment (section 3.1).
    Paper,
    /// Model-based feed-forward (eq 9–13, 20–23) with pressure feedback,
    /// look-ahead recruitment and an online load estimate.
    ModelBased,
}

/// PID gains on the angle error e = θd − θ, output in percent duty.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Schema, MaxSize)]
pub struct PidGains {
    /// Proportional gain, % duty per degree of error.
    pub kp_pct_per_deg: f32,
    /// Integral gain, % duty per (degree · second) of integrated error.
    pub ki_pct_per_deg_s: f32,
    /// Derivative gain, % duty per (degree / second) of error rate.
    pub kd_pct_s_per_deg: f32,
}

impl PidGains {
    /// The paper's simulation-section gains: Kp = 50 %/°, Ki = 0,
    /// Kd = 5 %/(°/s) (docs/model.md §3.2).
    pub const SIMULATION: Self = Self {
        kp_pct_per_deg: 50.0,
        ki_pct_per_deg_s: 0.0,
        kd_pct_s_per_deg: 5.0,
    };
    /// The paper's experiment-section gains: Kp = 1000 %/rad = 17.453 %/°,
    /// Ki = 0, Kd = 50 %/(rad/s) = 0.87266 %/(°/s) (docs/model.md §3.2).
    pub const EXPERIMENT: Self = Self {
        kp_pct_per_deg: 1000.0 * core::f32::consts::PI / 180.0,
        ki_pct_per_deg_s: 0.0,
        kd_pct_s_per_deg: 50.0 * core::f32::consts::PI / 180.0,
    };
}

/// Limits whose violation sends the bench to the safe state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Schema, MaxSize)]
pub struct SafetyLimits {
    /// Lowest allowed ankle angle, degrees.
    pub angle_min_deg: f32,
    /// Highest allowed ankle angle, degrees.
    pub angle_max_deg: f32,
    /// Highest allowed side pressure, MPa gauge.
    pub pressure_max_mpa: f32,
    /// Highest allowed |F_A − F_B| at the force transducer, newtons.
    pub force_max_n: f32,
}

/// The PMA static force model (eq 13, Table 1) and drive geometry used for
/// force matching.
///
/// F(ε, p) = a(ε) p + b(ε), with a(ε) = a2 + a1 ε + a0 ε² and
/// b(ε) = b4 + b3 ε + b2 ε² + b1 ε³ + b0 ε⁴ (ε in mm, p in MPa gauge, F in N).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Schema, MaxSize)]
pub struct ActuatorModel {
    /// `[a0, a1, a2]` of eq 13 (units: N/(MPa·mm²), N/(MPa·mm), N/MPa).
    pub a: [f32; 3],
    /// `[b0, b1, b2, b3, b4]` of eq 13 (units: N/mm⁴, N/mm³, N/mm², N/mm, N).
    pub b: [f32; 5],
    /// Supply pressure behind the valves, MPa gauge.
    pub supply_mpa: f32,
    /// Pulley (driving wheel) radius r, metres (eq 16–18).
    pub pulley_radius_m: f32,
    /// Pretension contraction ε0 at θ = 0, millimetres (eq 16).
    pub pretension_mm: f32,
}

impl ActuatorModel {
    /// The paper's Table 1 coefficients with the calibrated geometry of
    /// docs/model.md §2.8 (r = 0.045 m, ε0 = 2 mm, supply 0.4 MPa).
    pub const PAPER: Self = Self {
        a: [-0.057, -7.247, 355.3],
        b: [1.75e-5, -0.00231, 0.132, -2.428, -9.032],
        supply_mpa: 0.4,
        pulley_radius_m: 0.045,
        pretension_mm: 2.0,
    };
}

/// The load seen by the drive (eq 9–12), for the model estimate of the load force.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Schema, MaxSize)]
pub struct LoadModel {
    /// Foot link mass m1, kilograms.
    pub foot_mass_kg: f32,
    /// Load mass m2, kilograms.
    pub load_mass_kg: f32,
    /// Distance from the shaft to the sole d1, metres.
    pub sole_distance_m: f32,
    /// Total moment of inertia J about the shaft (eq 10), kg·m².
    pub inertia_kgm2: f32,
    /// Viscous damping c, N·m·s/rad.
    pub damping_nms_per_rad: f32,
}

impl LoadModel {
    /// The paper's bench (docs/model.md §2.1 and §2.8) with load mass `load_mass_kg`:
    /// m1 = 0.5 kg, d1 = 0.172 m, c = 1.5 N·m·s/rad, and
    /// J = J1 + (m1 d1² + 4 m2 d1²) / 4 + J_wheel (eq 10) with
    /// J1 = m1 d1² / 12 and the 0.2 kg, r = 0.045 m driving wheel as a disc
    /// (J_wheel = ½ · 0.2 kg · r²).
    pub fn paper(load_mass_kg: f32) -> Self {
        let m1 = 0.5_f32;
        let d1 = 0.172_f32;
        let r = 0.045_f32;
        let j1 = m1 * d1 * d1 / 12.0;
        let j_wheel = 0.5 * 0.2 * r * r;
        Self {
            foot_mass_kg: m1,
            load_mass_kg,
            sole_distance_m: d1,
            inertia_kgm2: j1 + (m1 * d1 * d1 + 4.0 * load_mass_kg * d1 * d1) / 4.0 + j_wheel,
            damping_nms_per_rad: 1.5,
        }
    }
}

/// Everything the control core needs to run: mode, gains, timing, limits, model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Schema, MaxSize)]
pub struct Configure {
    /// Actuation mode.
    pub mode: Mode,
    /// PMAs installed per side N (1 for S-PMA, 2 for D-PMA, 2..=4 for Multi-PMA).
    pub pmas_per_side: u8,
    /// Control law.
    pub controller: ControllerKind,
    /// PID gains.
    pub gains: PidGains,
    /// Control period, microseconds (the paper: 1000).
    pub control_period_us: u32,
    /// PWM carrier period, microseconds (the paper: 50 000 = 20 Hz); also the
    /// recruitment period. A whole multiple of `control_period_us`.
    pub pwm_period_us: u32,
    /// Telemetry every this many control periods (1 = every period).
    pub telemetry_divider: u16,
    /// Recruitment error band δ, degrees (Fig. 5).
    pub error_band_deg: f32,
    /// Force-matching margin: recruit until F_o ≥ (1 + margin) F_l (dimensionless, 0.2).
    pub recruitment_margin: f32,
    /// Safety limits.
    pub limits: SafetyLimits,
    /// Safe state if no [`HostToMcu::Heartbeat`] arrives for this long, milliseconds
    /// (0 disables the watchdog).
    pub heartbeat_timeout_ms: u32,
    /// PMA force model and drive geometry.
    pub actuator: ActuatorModel,
    /// Load model for the force estimate.
    pub load_model: LoadModel,
}

impl Configure {
    /// The one validator of a `Configure` (the MCU runs it before taking the
    /// configuration; the host may run it before sending): every value the
    /// control core relies on, with the offending field named.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.validate_pma_count()?;
        self.validate_timing()?;
        self.validate_control()?;
        self.validate_limits()?;
        self.validate_models()
    }

    /// Number of control periods in one PWM period.
    pub fn ticks_per_pwm_period(&self) -> u32 {
        self.pwm_period_us / self.control_period_us.max(1)
    }

    /// Control period, seconds.
    pub fn control_period_s(&self) -> f32 {
        self.control_period_us as f32 * 1e-6
    }

    fn validate_pma_count(&self) -> Result<(), ConfigError> {
        let n = self.pmas_per_side;
        let ok = match self.mode {
            Mode::SPma => n == 1,
            Mode::DPma => n == 2,
            Mode::MultiPma => (2..=MAX_PMAS_PER_SIDE).contains(&n),
        };
        if ok {
            Ok(())
        } else {
            Err(ConfigError::PmaCount {
                mode: self.mode,
                pmas_per_side: n,
            })
        }
    }

    fn validate_timing(&self) -> Result<(), ConfigError> {
        let ctrl = self.control_period_us;
        let pwm = self.pwm_period_us;
        if ctrl == 0 || pwm == 0 || !pwm.is_multiple_of(ctrl) || pwm / ctrl < 2 {
            return Err(ConfigError::Periods {
                control_period_us: ctrl,
                pwm_period_us: pwm,
            });
        }
        if self.telemetry_divider == 0 {
            return Err(ConfigError::TelemetryDivider);
        }
        Ok(())
    }

    fn validate_control(&self) -> Result<(), ConfigError> {
        let g = &self.gains;
        check_non_negative("gains.kp_pct_per_deg", g.kp_pct_per_deg)?;
        check_non_negative("gains.ki_pct_per_deg_s", g.ki_pct_per_deg_s)?;
        check_non_negative("gains.kd_pct_s_per_deg", g.kd_pct_s_per_deg)?;
        check_non_negative("error_band_deg", self.error_band_deg)?;
        check_non_negative("recruitment_margin", self.recruitment_margin)
    }

    fn validate_limits(&self) -> Result<(), ConfigError> {
        let l = &self.limits;
        check_finite("limits.angle_min_deg", l.angle_min_deg)?;
        check_finite("limits.angle_max_deg", l.angle_max_deg)?;
        if l.angle_min_deg >= l.angle_max_deg {
            return Err(ConfigError::AngleLimits);
        }
        check_positive("limits.pressure_max_mpa", l.pressure_max_mpa)?;
        check_positive("limits.force_max_n", l.force_max_n)
    }

    fn validate_models(&self) -> Result<(), ConfigError> {
        let act = &self.actuator;
        for c in act.a.iter() {
            check_finite("actuator.a", *c)?;
        }
        for c in act.b.iter() {
            check_finite("actuator.b", *c)?;
        }
        check_positive("actuator.supply_mpa", act.supply_mpa)?;
        check_positive("actuator.pulley_radius_m", act.pulley_radius_m)?;
        check_finite("actuator.pretension_mm", act.pretension_mm)?;
        let load = &self.load_model;
        check_non_negative("load_model.foot_mass_kg", load.foot_mass_kg)?;
        check_non_negative("load_model.load_mass_kg", load.load_mass_kg)?;
        check_non_negative("load_model.sole_distance_m", load.sole_distance_m)?;
        check_positive("load_model.inertia_kgm2", load.inertia_kgm2)?;
        check_non_negative("load_model.damping_nms_per_rad", load.damping_nms_per_rad)
    }
}

fn check_finite(field: &'static str, value: f32) -> Result<(), ConfigError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ConfigError::NotFinite { field })
    }
}

fn check_non_negative(field: &'static str, value: f32) -> Result<(), ConfigError> {
    check_finite(field, value)?;
    if value >= 0.0 {
        Ok(())
    } else {
        Err(ConfigError::OutOfRange { field })
    }
}

fn check_positive(field: &'static str, value: f32) -> Result<(), ConfigError> {
    check_finite(field, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::OutOfRange { field })
    }
}

/// Why [`Configure::validate`] refused a configuration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum ConfigError {
    /// `pmas_per_side` does not fit the mode (S-PMA 1, D-PMA 2, Multi-PMA 2..=4).
    #[error("{pmas_per_side} PMAs per side is not valid for mode {mode:?}")]
    PmaCount {
        /// The configured mode.
        mode: Mode,
        /// The configured count.
        pmas_per_side: u8,
    },
    /// A zero period, or the PWM period is not a multiple (≥ 2) of the control period.
    #[error(
        "pwm_period_us ({pwm_period_us}) must be a multiple ≥ 2 of a non-zero control_period_us ({control_period_us})"
    )]
    Periods {
        /// Configured control period, µs.
        control_period_us: u32,
        /// Configured PWM period, µs.
        pwm_period_us: u32,
    },
    /// `telemetry_divider` is 0.
    #[error("telemetry_divider must be at least 1")]
    TelemetryDivider,
    /// A value is NaN or infinite.
    #[error("{field} is not finite")]
    NotFinite {
        /// The offending field (dotted path in `Configure`).
        field: &'static str,
    },
    /// A value is negative (or zero where it must be positive).
    #[error("{field} is out of range")]
    OutOfRange {
        /// The offending field (dotted path in `Configure`).
        field: &'static str,
    },
    /// `limits.angle_min_deg` is not below `limits.angle_max_deg`.
    #[error("limits.angle_min_deg must be below limits.angle_max_deg")]
    AngleLimits,
}

// ---------------------------------------------------------------------------
// Trajectories
// ---------------------------------------------------------------------------

/// Parametric reference trajectory θd(t); t = 0 at `Start`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Schema, MaxSize)]
pub enum Trajectory {
    /// θd = offset + amplitude · sin(ω t).
    Sine {
        /// Amplitude, degrees.
        amplitude_deg: f32,
        /// Angular frequency ω, rad/s.
        omega_rad_s: f32,
        /// Offset, degrees.
        offset_deg: f32,
        /// Run length, seconds.
        duration_s: f32,
    },
    /// θd = from for t < at, to afterwards.
    Step {
        /// Angle before the step, degrees.
        from_deg: f32,
        /// Angle after the step, degrees.
        to_deg: f32,
        /// Time of the step, seconds.
        at_s: f32,
        /// Run length, seconds.
        duration_s: f32,
    },
    /// θd moves from `from` towards `to` at `rate`, then holds.
    Ramp {
        /// Start angle, degrees.
        from_deg: f32,
        /// End angle, degrees.
        to_deg: f32,
        /// Rate magnitude, degrees per second.
        rate_deg_s: f32,
        /// Run length, seconds.
        duration_s: f32,
    },
    /// Linear chirp θd = amplitude · sin(2π (f0 t + (f1 − f0) t² / (2 T))).
    Chirp {
        /// Amplitude, degrees.
        amplitude_deg: f32,
        /// Start frequency, hertz.
        f0_hz: f32,
        /// End frequency (reached at t = duration), hertz.
        f1_hz: f32,
        /// Run length T, seconds.
        duration_s: f32,
    },
}

/// One vertex of a piecewise-linear trajectory table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Schema, MaxSize)]
pub struct TrajPoint {
    /// Time since `Start`, milliseconds (strictly increasing along the table).
    pub t_ms: u32,
    /// Desired angle, millidegrees.
    pub angle_mdeg: i32,
}

// ---------------------------------------------------------------------------
// Emulator-only
// ---------------------------------------------------------------------------

/// A fault the virtual MCU injects into its plant or link.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Schema, MaxSize)]
pub enum FaultInjection {
    /// Flip a bit in this many of every million outgoing frames.
    CorruptFrames {
        /// Rate, frames per million.
        per_million: u32,
    },
    /// Drop this many of every million outgoing frames.
    DropFrames {
        /// Rate, frames per million.
        per_million: u32,
    },
    /// Reset the virtual MCU (it comes back Disarmed with `Reason::McuReset`).
    McuReset,
    /// A valve stays in one position whatever the PWM says.
    StuckValve {
        /// Side of the valve.
        side: Side,
        /// PMA index on that side, 0-based.
        index: u8,
        /// `true`: stuck open (to supply); `false`: stuck closed (vented).
        open: bool,
    },
    /// A PMA leaks to atmosphere through an extra orifice.
    LeakingPma {
        /// Side of the PMA.
        side: Side,
        /// PMA index on that side, 0-based.
        index: u8,
        /// Diameter of the leak orifice, millimetres.
        leak_orifice_mm: f32,
    },
    /// Add this offset to the encoder once, in counts.
    EncoderGlitch {
        /// Offset, encoder counts.
        counts: i32,
    },
    /// The force transducer repeats its last value.
    FrozenForceSensor,
    /// Remove every injected fault.
    ClearFaults,
}

/// Commands only a virtual MCU accepts; real firmware answers
/// `Nack { code: ErrorCode::NotVirtual }`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Schema, MaxSize)]
pub enum EmulatorCommand {
    /// Set plant parameters.
    SetPlant {
        /// Load mass m2, kilograms.
        load_kg: f32,
        /// Constant disturbance torque τ_d, newton-metres.
        disturbance_nm: f32,
    },
    /// Re-initialise the plant state and the noise RNG, so that a run depends
    /// only on profile, trajectory, load and seed.
    ResetPlant {
        /// RNG seed.
        seed: u64,
    },
    /// Inject a fault.
    InjectFault(FaultInjection),
}

// ---------------------------------------------------------------------------
// Host → MCU
// ---------------------------------------------------------------------------

/// Every message the host sends to the MCU.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Schema, MaxSize)]
pub enum HostToMcu {
    /// Handshake: the MCU answers `HelloReply`, or `Nack(VersionMismatch |
    /// FingerprintMismatch)`.
    Hello {
        /// The host's [`crate::PROTOCOL_VERSION`].
        protocol_version: u16,
        /// The host's [`crate::SCHEMA_FINGERPRINT`].
        schema_fingerprint: u64,
    },
    /// Load a bench configuration (only while Disarmed). `Ack` or `Nack(BadConfig)`.
    Configure(Configure),
    /// Set a parametric trajectory (only while Disarmed). `Ack` or `Nack`.
    SetTrajectory(Trajectory),
    /// Begin a piecewise-linear point table; the MCU answers `ChunkAck { next_offset: 0, .. }`.
    BeginPoints {
        /// Number of points that will follow.
        total_points: u32,
        /// Run length, seconds (may exceed the last point: θd holds).
        duration_s: f32,
    },
    /// A chunk of the point table; the MCU answers `ChunkAck`.
    PointsChunk {
        /// Index of the first point of this chunk in the table.
        offset: u32,
        /// Up to [`POINTS_PER_CHUNK`] points.
        points: Vec<TrajPoint, POINTS_PER_CHUNK>,
    },
    /// Disarmed → Armed (configuration and trajectory present).
    Arm,
    /// Armed → Running: t = 0 of the trajectory.
    Start,
    /// Controlled stop: ramp to the safe state, then `RunFinished(HostStop)`.
    Stop,
    /// Immediate safe state (all valves closed, PMAs vented).
    Abort,
    /// Keeps the MCU's watchdog alive; carries flow control for an accelerated MCU.
    Heartbeat {
        /// Host clock, microseconds (informative).
        host_time_us: u64,
        /// Newest `Telemetry::mcu_time_us` the host has received.
        ack_mcu_time_us: u64,
    },
    /// Emergency stop: safe state, latched until `EStopReset`.
    EStop,
    /// Release the e-stop latch (→ Disarmed).
    EStopReset,
    /// Emulator-only commands.
    Emulator(EmulatorCommand),
}

// ---------------------------------------------------------------------------
// MCU → Host
// ---------------------------------------------------------------------------

/// What the MCU can do, sent in `HelloReply`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Schema, MaxSize)]
pub struct Capabilities {
    /// Most PMAs per side the hardware has.
    pub pmas_per_side_max: u8,
    /// Encoder counts per revolution.
    pub encoder_counts_per_rev: u32,
    /// Control period, microseconds.
    pub control_period_us: u32,
    /// Highest telemetry rate the MCU can send, hertz.
    pub max_telemetry_hz: u32,
    /// Most points a point table may hold.
    pub max_trajectory_points: u32,
    /// `true` for the emulator (accepts `HostToMcu::Emulator`).
    pub is_virtual: bool,
}

/// Handshake reply.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, Schema, MaxSize)]
pub struct HelloReply {
    /// The MCU's [`crate::PROTOCOL_VERSION`].
    pub protocol_version: u16,
    /// The MCU's [`crate::SCHEMA_FINGERPRINT`].
    pub schema_fingerprint: u64,
    /// Firmware name (UTF-8).
    pub firmware_name: String<FIRMWARE_NAME_LEN>,
    /// Firmware version (UTF-8).
    pub firmware_version: String<FIRMWARE_VERSION_LEN>,
    /// Capabilities.
    pub capabilities: Capabilities,
}

/// Bits of [`Telemetry::flags`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct StateFlags(pub u8);

impl StateFlags {
    /// Armed (or running).
    pub const ARMED: u8 = 1 << 0;
    /// Following the trajectory.
    pub const RUNNING: u8 = 1 << 1;
    /// In the safe state (PMAs vented).
    pub const SAFE_STATE: u8 = 1 << 2;
    /// E-stop latched.
    pub const ESTOP_LATCHED: u8 = 1 << 3;
    /// A fault is active.
    pub const FAULT: u8 = 1 << 4;
    /// The trajectory has ended.
    pub const TRAJECTORY_DONE: u8 = 1 << 5;
    /// A sensor reading is implausible.
    pub const SENSOR_FAULT: u8 = 1 << 6;

    /// Whether every bit of `bits` is set.
    pub const fn contains(self, bits: u8) -> bool {
        self.0 & bits == bits
    }
}

/// One sample per telemetry period.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, Schema, MaxSize)]
pub struct Telemetry {
    /// MCU clock at the sample, microseconds since MCU start.
    pub mcu_time_us: u64,
    /// Sample sequence number (increments every telemetry sample; gaps = lost samples).
    pub sample_seq: u32,
    /// Encoder, counts ([`COUNTS_PER_REV`] per revolution, 0 = θ 0, positive = counterclockwise).
    pub encoder_counts: i32,
    /// Desired angle θd, millidegrees.
    pub desired_angle_mdeg: i32,
    /// Force transducer F_A − F_B, centinewtons.
    pub force_cn: i32,
    /// Pressure of side A's recruited PMAs, kPa gauge.
    pub pressure_a_kpa: u16,
    /// Pressure of side B's recruited PMAs, kPa gauge.
    pub pressure_b_kpa: u16,
    /// Valve states: bit i = PMA i of side A open, bit 4 + i = PMA i of side B open.
    pub valve_mask: u8,
    /// Recruited PMAs on side A, n_A.
    pub recruited_a: u8,
    /// Recruited PMAs on side B, n_B.
    pub recruited_b: u8,
    /// PWM duty of side A, per mille (0..=1000).
    pub duty_a_permille: u16,
    /// PWM duty of side B, per mille (0..=1000).
    pub duty_b_permille: u16,
    /// [`StateFlags`] bits.
    pub flags: u8,
}

impl Telemetry {
    /// Measured angle θ, degrees.
    pub fn angle_deg(&self) -> f64 {
        counts_to_deg(self.encoder_counts)
    }
    /// Desired angle θd, degrees.
    pub fn desired_deg(&self) -> f64 {
        f64::from(self.desired_angle_mdeg) / 1000.0
    }
    /// Angle error e = θd − θ, degrees.
    pub fn error_deg(&self) -> f64 {
        self.desired_deg() - self.angle_deg()
    }
    /// Force transducer F_A − F_B, newtons.
    pub fn force_n(&self) -> f64 {
        f64::from(self.force_cn) / 100.0
    }
    /// Side A pressure, MPa gauge.
    pub fn pressure_a_mpa(&self) -> f64 {
        f64::from(self.pressure_a_kpa) / 1000.0
    }
    /// Side B pressure, MPa gauge.
    pub fn pressure_b_mpa(&self) -> f64 {
        f64::from(self.pressure_b_kpa) / 1000.0
    }
    /// Side A duty, fraction 0..=1.
    pub fn duty_a(&self) -> f64 {
        f64::from(self.duty_a_permille) / 1000.0
    }
    /// Side B duty, fraction 0..=1.
    pub fn duty_b(&self) -> f64 {
        f64::from(self.duty_b_permille) / 1000.0
    }
    /// MCU time, seconds.
    pub fn mcu_time_s(&self) -> f64 {
        self.mcu_time_us as f64 / 1e6
    }
    /// The state flags.
    pub fn state_flags(&self) -> StateFlags {
        StateFlags(self.flags)
    }
    /// Whether the valve of PMA `index` (0-based) on `side` is open.
    pub fn valve_open(&self, side: Side, index: u8) -> bool {
        index < MAX_PMAS_PER_SIDE && self.valve_mask & valve_bit(side, index) != 0
    }
}

/// The bit of `valve_mask` for PMA `index` (0..4) of `side`; 0 for an index ≥ 4.
pub const fn valve_bit(side: Side, index: u8) -> u8 {
    if index >= MAX_PMAS_PER_SIDE {
        return 0;
    }
    match side {
        Side::A => 1 << index,
        Side::B => 1 << (4 + index),
    }
}

/// Encoder counts → degrees.
pub fn counts_to_deg(counts: i32) -> f64 {
    f64::from(counts) * 360.0 / f64::from(COUNTS_PER_REV)
}

/// Degrees → encoder counts, rounded to the nearest count (saturating).
pub fn deg_to_counts(angle_deg: f64) -> i32 {
    round_saturating(angle_deg * f64::from(COUNTS_PER_REV) / 360.0)
}

/// Degrees → millidegrees, rounded (saturating).
pub fn deg_to_mdeg(angle_deg: f64) -> i32 {
    round_saturating(angle_deg * 1000.0)
}

/// Newtons → centinewtons, rounded (saturating).
pub fn n_to_cn(force_n: f64) -> i32 {
    round_saturating(force_n * 100.0)
}

/// MPa → kPa, rounded and clamped to `0..=u16::MAX` (NaN → 0).
pub fn mpa_to_kpa(pressure_mpa: f64) -> u16 {
    let kpa = (pressure_mpa * 1000.0 + 0.5).clamp(0.0, f64::from(u16::MAX));
    if kpa.is_nan() { 0 } else { kpa as u16 }
}

fn round_saturating(x: f64) -> i32 {
    // `as` saturates and maps NaN to 0; add 0.5 away from zero to round.
    let r = if x >= 0.0 { x + 0.5 } else { x - 0.5 };
    r as i32
}

/// A state transition of the safety supervisor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Schema, MaxSize)]
pub struct StateChange {
    /// The new state.
    pub state: BenchState,
    /// Why.
    pub reason: Reason,
}

/// A fault report.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Schema, MaxSize)]
pub struct Fault {
    /// Which fault.
    pub reason: Reason,
    /// Reason-specific detail: the offending angle in millidegrees for
    /// `AngleLimit`, pressure in kPa for `PressureLimit`, force in centinewtons
    /// for `ForceLimit`, milliseconds since the last heartbeat for
    /// `HeartbeatLost`, otherwise 0 or a firmware-specific code.
    pub detail: i32,
}

/// Emulator-only end-of-run report (sent just before `RunFinished` by a virtual MCU).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Schema, MaxSize)]
pub struct PlantReport {
    /// Air drawn from the supply during the run, milligrams.
    pub air_used_mg: u32,
    /// Valve state changes during the run (all valves).
    pub valve_switchings: u32,
}

/// Every message the MCU sends to the host.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Schema, MaxSize)]
pub enum McuToHost {
    /// Handshake reply.
    HelloReply(HelloReply),
    /// A telemetry sample.
    Telemetry(Telemetry),
    /// The supervisor changed state.
    State(StateChange),
    /// A fault occurred (the bench goes to the safe state).
    Fault(Fault),
    /// The command with this envelope `seq` was accepted.
    Ack {
        /// `seq` of the acknowledged host envelope.
        seq: u32,
    },
    /// The command with this envelope `seq` was refused.
    Nack {
        /// `seq` of the refused host envelope.
        seq: u32,
        /// Why.
        code: ErrorCode,
    },
    /// Point table flow control: the answer to the `BeginPoints` or
    /// `PointsChunk` with this envelope `seq` when it was accepted.
    ChunkAck {
        /// `seq` of the accepted `BeginPoints` / `PointsChunk` envelope.
        seq: u32,
        /// Index of the next point the MCU expects (= points received so far).
        next_offset: u32,
        /// Points the host may send beyond `next_offset` before the next `ChunkAck`.
        window: u16,
    },
    /// The run ended.
    RunFinished {
        /// Telemetry samples sent during the run.
        samples: u32,
        /// Why it ended (`TrajectoryDone`, `HostStop`, a fault reason …).
        reason: Reason,
    },
    /// A log line.
    Log {
        /// Severity.
        level: LogLevel,
        /// Text (UTF-8).
        text: String<LOG_TEXT_LEN>,
    },
    /// Emulator-only air and valve statistics of the run.
    PlantReport(PlantReport),
}

impl McuToHost {
    /// Name of the variant (for logs and coverage checks).
    pub fn kind(&self) -> &'static str {
        match self {
            McuToHost::HelloReply(_) => "HelloReply",
            McuToHost::Telemetry(_) => "Telemetry",
            McuToHost::State(_) => "State",
            McuToHost::Fault(_) => "Fault",
            McuToHost::Ack { .. } => "Ack",
            McuToHost::Nack { .. } => "Nack",
            McuToHost::ChunkAck { .. } => "ChunkAck",
            McuToHost::RunFinished { .. } => "RunFinished",
            McuToHost::Log { .. } => "Log",
            McuToHost::PlantReport(_) => "PlantReport",
        }
    }
}
