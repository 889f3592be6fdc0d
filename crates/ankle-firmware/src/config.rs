//! The control core's configuration: a mirror of the protocol's `Configure`
//! (same names, same units), plus the choice of the load-force source.
//!
//! The platform edge (emulator, board crate) maps the protocol message onto
//! [`ControlConfig`] field by field; [`ControlConfig::validate`] is the gate.

use crate::board::MAX_PMAS_PER_SIDE;
use crate::model_law::ModelTuning;

/// Actuation mode (paper section 3).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// One PMA per side, always recruited ("S-PMA").
    SPma,
    /// Two PMAs per side, always both recruited ("D-PMA", all-or-nothing).
    DPma,
    /// N = 2..=4 PMAs per side, recruited by force matching (Fig. 5).
    MultiPma,
}

/// Which control law [`crate::Controller`] runs (see [`crate::law`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ControllerKind {
    /// The paper's PID + PWM + force-matching recruitment (section 3.1, Fig. 5–6).
    #[default]
    Paper,
    /// Model-based feed-forward (eq 9–13, 20–23) with pressure feedback,
    /// look-ahead recruitment and an online load estimate ([`crate::model_law`]).
    ModelBased,
}

/// Where the force-matching recruitment takes the load force F_l from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LoadForceSource {
    /// The force transducer (what the paper's bench does, section 4): F_l is
    /// the force the agonist delivers now, |F_A − F_B| averaged over the last
    /// PWM period, plus the antagonists' resistance (eq 13 at the antagonist's
    /// contraction and measured pressure).
    #[default]
    Transducer,
    /// The model estimate (T_m(θ) + J θ̈d + c θ̇d) / r of eq 9–12 from the
    /// [`LoadModel`], plus the antagonists' resistance. Needs the load mass.
    Model,
}

/// PID gains on the angle error e = θd − θ, output in percent duty.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidGains {
    /// Proportional gain, % duty per degree of error.
    pub kp_pct_per_deg: f32,
    /// Integral gain, % duty per (degree · second) of integrated error.
    pub ki_pct_per_deg_s: f32,
    /// Derivative gain, % duty per (degree / second) of error rate.
    pub kd_pct_s_per_deg: f32,
}

impl PidGains {
    /// The paper's simulation-section gains: Kp = 50 %/°, Ki = 0, Kd = 5 %/(°/s)
    /// (BENCH-MODEL.md §3).
    pub const SIMULATION: Self = Self {
        kp_pct_per_deg: 50.0,
        ki_pct_per_deg_s: 0.0,
        kd_pct_s_per_deg: 5.0,
    };
    /// The paper's experiment-section gains: Kp = 1000 %/rad = 17.453 %/°,
    /// Ki = 0, Kd = 50 %/(rad/s) = 0.87266 %/(°/s) (BENCH-MODEL.md §3).
    pub const EXPERIMENT: Self = Self {
        kp_pct_per_deg: 1000.0 * core::f32::consts::PI / 180.0,
        ki_pct_per_deg_s: 0.0,
        kd_pct_s_per_deg: 50.0 * core::f32::consts::PI / 180.0,
    };
}

/// Limits whose violation sends the bench to the safe state.
#[derive(Debug, Clone, Copy, PartialEq)]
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

/// The PMA static force model (eq 13, Table 1) and drive geometry (eq 16–18).
///
/// F(ε, p) = a(ε) p + b(ε), a(ε) = a2 + a1 ε + a0 ε²,
/// b(ε) = b4 + b3 ε + b2 ε² + b1 ε³ + b0 ε⁴ (ε mm, p MPa gauge, F N).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorModel {
    /// `[a0, a1, a2]` of eq 13 (N/(MPa·mm²), N/(MPa·mm), N/MPa).
    pub a: [f32; 3],
    /// `[b0, b1, b2, b3, b4]` of eq 13 (N/mm⁴, N/mm³, N/mm², N/mm, N).
    pub b: [f32; 5],
    /// Supply pressure behind the valves, MPa gauge.
    pub supply_mpa: f32,
    /// Pulley (driving wheel) radius r, metres.
    pub pulley_radius_m: f32,
    /// Pretension contraction ε0 at θ = 0, millimetres (eq 17).
    pub pretension_mm: f32,
}

impl ActuatorModel {
    /// Table 1 with the calibrated geometry of BENCH-MODEL.md §2
    /// (r = 0.045 m, ε0 = 2 mm, supply 0.4 MPa gauge).
    pub const PAPER: Self = Self {
        a: [-0.057, -7.247, 355.3],
        b: [1.75e-5, -0.00231, 0.132, -2.428, -9.032],
        supply_mpa: 0.4,
        pulley_radius_m: 0.045,
        pretension_mm: 2.0,
    };
}

/// The load seen by the drive (eq 9–12), used by [`LoadForceSource::Model`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoadModel {
    /// Foot link mass m1, kilograms.
    pub foot_mass_kg: f32,
    /// Load mass m2, kilograms.
    pub load_mass_kg: f32,
    /// Distance from the shaft to the sole d1, metres.
    pub sole_distance_m: f32,
    /// Total moment of inertia J about the shaft (eq 10, wheel included), kg·m².
    pub inertia_kgm2: f32,
    /// Viscous damping c, N·m·s/rad.
    pub damping_nms_per_rad: f32,
}

impl LoadModel {
    /// BENCH-MODEL.md §2 with load mass `load_mass_kg`: m1 = 0.5 kg,
    /// d1 = 0.172 m, c = 1.5 N·m·s/rad, J from eq 10 with J1 = m1 d1² / 12 and
    /// the 0.2 kg, r = 0.045 m driving wheel as a disc.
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

/// Everything the control core needs: a mirror of the protocol's `Configure`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlConfig {
    /// Actuation mode.
    pub mode: Mode,
    /// PMAs installed per side N: 1 for S-PMA, 2 for D-PMA, 2..=4 for Multi-PMA.
    pub pmas_per_side: u8,
    /// Control law.
    pub controller: ControllerKind,
    /// PID gains.
    pub gains: PidGains,
    /// Control period, microseconds (the paper: 1000).
    pub control_period_us: u32,
    /// PWM carrier period, microseconds (the paper: 50 000 = 20 Hz), also the
    /// recruitment period; a whole multiple of `control_period_us`.
    pub pwm_period_us: u32,
    /// A telemetry sample every this many control periods (1 = every period).
    pub telemetry_divider: u16,
    /// Recruitment error band δ, degrees (Fig. 5; 2° with the simulation
    /// gains, 1° with the experiment gains).
    pub error_band_deg: f32,
    /// Force-matching margin: recruit until F_o ≥ (1 + margin) F_l (0.2).
    pub recruitment_margin: f32,
    /// Where F_l comes from (not in the protocol's `Configure`; default transducer).
    pub load_force_source: LoadForceSource,
    /// Safety limits.
    pub limits: SafetyLimits,
    /// Safe state if no heartbeat arrives for this long, milliseconds (0 disables).
    pub heartbeat_timeout_ms: u32,
    /// PMA force model and drive geometry.
    pub actuator: ActuatorModel,
    /// Load model (for [`LoadForceSource::Model`] and model-based laws).
    pub load_model: LoadModel,
    /// Tuning of [`ControllerKind::ModelBased`] (not in the protocol's
    /// `Configure`; [`ModelTuning::DEFAULT`] unless the edge chooses another).
    pub model_tuning: ModelTuning,
}

impl ControlConfig {
    /// The paper's bench (BENCH-MODEL.md) in `mode` with `pmas_per_side` PMAs,
    /// the experiment gains and δ = 1°, a 3 kg load, 1 ms control period,
    /// 20 Hz PWM, telemetry every period, limits ±40°, 0.5 MPa, 1000 N, and a
    /// 500 ms heartbeat timeout.
    pub fn paper(mode: Mode, pmas_per_side: u8) -> Self {
        Self {
            mode,
            pmas_per_side,
            controller: ControllerKind::Paper,
            gains: PidGains::EXPERIMENT,
            control_period_us: 1_000,
            pwm_period_us: 50_000,
            telemetry_divider: 1,
            error_band_deg: 1.0,
            recruitment_margin: 0.2,
            load_force_source: LoadForceSource::Transducer,
            limits: SafetyLimits {
                angle_min_deg: -40.0,
                angle_max_deg: 40.0,
                pressure_max_mpa: 0.5,
                force_max_n: 1_000.0,
            },
            heartbeat_timeout_ms: 500,
            actuator: ActuatorModel::PAPER,
            load_model: LoadModel::paper(3.0),
            model_tuning: ModelTuning::DEFAULT,
        }
    }

    /// Number of control periods in one PWM period.
    pub fn ticks_per_pwm_period(&self) -> u32 {
        self.pwm_period_us / self.control_period_us.max(1)
    }

    /// Control period, seconds.
    pub fn control_period_s(&self) -> f32 {
        self.control_period_us as f32 * 1e-6
    }

    /// Check every value the core relies on.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.validate_pma_count()?;
        self.validate_timing()?;
        self.validate_control()?;
        self.validate_limits()?;
        self.validate_models()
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
        check_non_negative("recruitment_margin", self.recruitment_margin)?;
        self.validate_model_tuning()
    }

    fn validate_model_tuning(&self) -> Result<(), ConfigError> {
        let t = &self.model_tuning;
        check_non_negative("model_tuning.kp_nm_per_deg", t.kp_nm_per_deg)?;
        check_non_negative("model_tuning.ki_nm_per_deg_s", t.ki_nm_per_deg_s)?;
        check_non_negative("model_tuning.kd_nm_s_per_deg", t.kd_nm_s_per_deg)?;
        check_non_negative("model_tuning.integral_limit_nm", t.integral_limit_nm)?;
        check_non_negative(
            "model_tuning.pressure_gain_per_mpa",
            t.pressure_gain_per_mpa,
        )?;
        check_non_negative("model_tuning.pressure_lead_s", t.pressure_lead_s)?;
        check_non_negative("model_tuning.recruit_horizon_s", t.recruit_horizon_s)?;
        check_non_negative("model_tuning.recruit_margin", t.recruit_margin)?;
        check_positive(
            "model_tuning.usable_supply_fraction",
            t.usable_supply_fraction,
        )?;
        check_non_negative("model_tuning.estimator_memory_s", t.estimator_memory_s)?;
        check_positive(
            "model_tuning.estimator_prior_weight",
            t.estimator_prior_weight,
        )
    }

    fn validate_limits(&self) -> Result<(), ConfigError> {
        let l = &self.limits;
        check_finite("limits.angle_min_deg", l.angle_min_deg)?;
        check_finite("limits.angle_max_deg", l.angle_max_deg)?;
        if l.angle_min_deg >= l.angle_max_deg {
            return Err(ConfigError::AngleLimits {
                angle_min_deg: l.angle_min_deg,
                angle_max_deg: l.angle_max_deg,
            });
        }
        check_positive("limits.pressure_max_mpa", l.pressure_max_mpa)?;
        check_positive("limits.force_max_n", l.force_max_n)
    }

    fn validate_models(&self) -> Result<(), ConfigError> {
        let act = &self.actuator;
        for c in act.a.iter().chain(act.b.iter()) {
            check_finite("actuator.a/b", *c)?;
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
        Err(ConfigError::OutOfRange { field, value })
    }
}

fn check_positive(field: &'static str, value: f32) -> Result<(), ConfigError> {
    check_finite(field, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::OutOfRange { field, value })
    }
}

/// Why [`ControlConfig::validate`] refused a configuration.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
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
        /// The offending field.
        field: &'static str,
    },
    /// A value is negative (or zero where it must be positive).
    #[error("{field} = {value} is out of range")]
    OutOfRange {
        /// The offending field.
        field: &'static str,
        /// Its value.
        value: f32,
    },
    /// `angle_min_deg` is not below `angle_max_deg`.
    #[error("angle_min_deg ({angle_min_deg}) must be below angle_max_deg ({angle_max_deg})")]
    AngleLimits {
        /// Configured minimum, degrees.
        angle_min_deg: f32,
        /// Configured maximum, degrees.
        angle_max_deg: f32,
    },
}
