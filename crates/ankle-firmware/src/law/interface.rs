//! What every control law takes and gives: [`LawInput`], [`LawOutput`] and
//! the [`ControlLaw`] trait (a leaf of the `law` module: the laws import it,
//! it imports no law).

use crate::config::ControlConfig;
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
