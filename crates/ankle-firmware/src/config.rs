//! The control core's configuration: the protocol's [`Configure`] (taken as
//! it is — the ICD type, one definition for both ends) plus the two choices
//! that never cross the wire: where the recruitment's load force comes from,
//! and the tuning of the model-based law.
//!
//! [`ControlConfig::validate`] is [`Configure::validate`] (the one validator
//! of the message) plus the checks of those two core-only parts.

use core::ops::{Deref, DerefMut};

pub use ankle_protocol::{
    ActuatorModel, ConfigError, Configure, ControllerKind, LoadModel, Mode, PidGains, SafetyLimits,
};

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

/// The model-based law's own parameters (module docs; units in the names).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelTuning {
    /// Proportional gain of the torque feedback, N·m per degree of error.
    pub kp_nm_per_deg: f32,
    /// Integral gain, N·m per (degree · second).
    pub ki_nm_per_deg_s: f32,
    /// Derivative gain, N·m per (degree / second).
    pub kd_nm_s_per_deg: f32,
    /// Limit of the integral term, N·m.
    pub integral_limit_nm: f32,
    /// Pressure feedback: duty (0..1) per MPa of pressure error.
    pub pressure_gain_per_mpa: f32,
    /// How far ahead the feed-forward takes the trajectory, s (the pressure
    /// build-up time).
    pub pressure_lead_s: f32,
    /// Look-ahead window of the recruitment, s.
    pub recruit_horizon_s: f32,
    /// Intervals the recruitment window is sampled at (points = this + 1).
    pub recruit_samples: u8,
    /// Recruit until n F ≥ (1 + margin) · demand.
    pub recruit_margin: f32,
    /// Fraction of the supply pressure recruitment plans with (the rest is
    /// headroom for the feedback).
    pub usable_supply_fraction: f32,
    /// Memory of the load estimator, s.
    pub estimator_memory_s: f32,
    /// Weight of the configured load in the estimate, samples of sin²θ = 1.
    pub estimator_prior_weight: f32,
}

impl ModelTuning {
    /// The tuning measured on the model plant of docs/model.md (see the emulator's
    /// controller comparison tests for the figures it gives).
    pub const DEFAULT: Self = Self {
        kp_nm_per_deg: 0.5,
        ki_nm_per_deg_s: 2.0,
        kd_nm_s_per_deg: 0.02,
        integral_limit_nm: 1.0,
        pressure_gain_per_mpa: 8.0,
        pressure_lead_s: 0.03,
        recruit_horizon_s: 0.1,
        recruit_samples: 2,
        recruit_margin: 0.15,
        usable_supply_fraction: 0.95,
        estimator_memory_s: 2.0,
        estimator_prior_weight: 5.0,
    };
}

impl Default for ModelTuning {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Everything the control core needs: the wire's [`Configure`] (reachable
/// through `Deref`, so `config.gains` is `config.wire.gains`) and the
/// core-only choices.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlConfig {
    /// The configuration as the host sent it.
    pub wire: Configure,
    /// Where F_l comes from (not on the wire; the transducer by default).
    pub load_force_source: LoadForceSource,
    /// Tuning of [`ControllerKind::ModelBased`] (not on the wire;
    /// [`ModelTuning::DEFAULT`] unless the platform chooses another).
    pub model_tuning: ModelTuning,
}

impl Deref for ControlConfig {
    type Target = Configure;
    fn deref(&self) -> &Configure {
        &self.wire
    }
}

impl DerefMut for ControlConfig {
    fn deref_mut(&mut self) -> &mut Configure {
        &mut self.wire
    }
}

impl From<Configure> for ControlConfig {
    /// The configuration of a `Configure` from the wire: transducer load
    /// force (the paper's bench) and the default model-law tuning.
    fn from(wire: Configure) -> Self {
        Self {
            wire,
            load_force_source: LoadForceSource::Transducer,
            model_tuning: ModelTuning::DEFAULT,
        }
    }
}

impl ControlConfig {
    /// The paper's bench (docs/model.md) in `mode` with `pmas_per_side` PMAs,
    /// the experiment gains and δ = 1°, a 3 kg load, 1 ms control period,
    /// 20 Hz PWM, telemetry every period, limits ±40°, 0.5 MPa, 1000 N, and a
    /// 500 ms heartbeat timeout.
    pub fn paper(mode: Mode, pmas_per_side: u8) -> Self {
        Self::from(Configure {
            mode,
            pmas_per_side,
            controller: ControllerKind::Paper,
            gains: PidGains::EXPERIMENT,
            control_period_us: 1_000,
            pwm_period_us: 50_000,
            telemetry_divider: 1,
            error_band_deg: 1.0,
            recruitment_margin: 0.2,
            limits: SafetyLimits {
                angle_min_deg: -40.0,
                angle_max_deg: 40.0,
                pressure_max_mpa: 0.5,
                force_max_n: 1_000.0,
            },
            heartbeat_timeout_ms: 500,
            actuator: ActuatorModel::PAPER,
            load_model: LoadModel::paper(3.0),
        })
    }

    /// Check every value the core relies on: the wire's validator, then the
    /// model-law tuning.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.wire.validate()?;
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
}

fn check_non_negative(field: &'static str, value: f32) -> Result<(), ConfigError> {
    if !value.is_finite() {
        return Err(ConfigError::NotFinite { field });
    }
    if value >= 0.0 {
        Ok(())
    } else {
        Err(ConfigError::OutOfRange { field })
    }
}

fn check_positive(field: &'static str, value: f32) -> Result<(), ConfigError> {
    check_non_negative(field, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::OutOfRange { field })
    }
}
