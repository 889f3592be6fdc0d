//! Control laws: what turns the reference and the readings of one control
//! period into side duties and recruitment.
//!
//! [`ControlLaw`] is the interface; [`Law`] is the enum the controller holds
//! (static dispatch, no heap), one variant per [`ControllerKind`]. To add a
//! law: a struct implementing [`ControlLaw`], a `ControllerKind` variant and a
//! `Law` variant, and the two `match`es below.

pub mod model_based;
pub mod paper;

pub use model_based::ModelLaw;
pub use paper::PaperLaw;

use crate::config::{ControlConfig, ControllerKind};
use crate::trajectory::{Reference, Trajectory};

/// What a law sees in one control period.
#[derive(Debug, Clone, Copy)]
pub struct LawInput<'a> {
    /// The configuration in force.
    pub config: &'a ControlConfig,
    /// The running trajectory (for look-ahead; `reference` already holds θd(t)).
    pub trajectory: &'a Trajectory,
    /// Time since the start of the run, seconds.
    pub t_s: f32,
    /// θd, θ̇d, θ̈d now (during a controlled stop: the stop ramp).
    pub reference: Reference,
    /// `true` during a controlled stop (the reference is the stop ramp, not the trajectory).
    pub stopping: bool,
    /// Measured angle θ, degrees.
    pub angle_deg: f32,
    /// Measured angular rate θ̇, degrees per second.
    pub velocity_deg_s: f32,
    /// Force transducer F_A − F_B, newtons.
    pub force_n: f32,
    /// Side A pressure, MPa gauge.
    pub pressure_a_mpa: f32,
    /// Side B pressure, MPa gauge.
    pub pressure_b_mpa: f32,
    /// Whether this control period starts a PWM period (recruitment may change only then).
    pub pwm_period_start: bool,
}

impl LawInput<'_> {
    /// Angle error e = θd − θ, degrees.
    pub fn error_deg(&self) -> f32 {
        self.reference.angle_deg - self.angle_deg
    }
}

/// What a law asks of the valves for one control period.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LawOutput {
    /// PWM duty of side A's recruited PMAs, per mille.
    pub duty_a_permille: u16,
    /// PWM duty of side B's recruited PMAs, per mille.
    pub duty_b_permille: u16,
    /// PMAs recruited on side A (0..=N).
    pub recruited_a: u8,
    /// PMAs recruited on side B (0..=N).
    pub recruited_b: u8,
    /// Whether the law's command saturated (reported in telemetry flags by the edge if wanted).
    pub saturated: bool,
}

/// A control law of the core: called once per control period while running.
pub trait ControlLaw {
    /// Forget all state (called at the start of every run).
    fn reset(&mut self, config: &ControlConfig);
    /// One control period.
    fn update(&mut self, input: &LawInput<'_>) -> LawOutput;
}

/// The law the controller runs, chosen by [`ControllerKind`].
///
/// The variants differ in size (the model-based law carries its holding-duty
/// table and estimator, ≈ 250 bytes): there is no heap to box it on, and the
/// controller holds exactly one law.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub enum Law {
    /// [`ControllerKind::Paper`].
    Paper(PaperLaw),
    /// [`ControllerKind::ModelBased`].
    ModelBased(ModelLaw),
}

impl Law {
    /// The law `config.controller` names, fresh.
    pub fn new(config: &ControlConfig) -> Self {
        match config.controller {
            ControllerKind::Paper => Law::Paper(PaperLaw::new(config)),
            ControllerKind::ModelBased => Law::ModelBased(ModelLaw::new(config)),
        }
    }

    /// Which kind this is.
    pub fn kind(&self) -> ControllerKind {
        match self {
            Law::Paper(_) => ControllerKind::Paper,
            Law::ModelBased(_) => ControllerKind::ModelBased,
        }
    }
}

impl ControlLaw for Law {
    fn reset(&mut self, config: &ControlConfig) {
        if self.kind() == config.controller {
            match self {
                Law::Paper(law) => law.reset(config),
                Law::ModelBased(law) => law.reset(config),
            }
        } else {
            *self = Law::new(config);
        }
    }

    fn update(&mut self, input: &LawInput<'_>) -> LawOutput {
        match self {
            Law::Paper(law) => law.update(input),
            Law::ModelBased(law) => law.update(input),
        }
    }
}
