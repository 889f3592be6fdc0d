//! The paper's control law: PID on the angle error, signed duty, side
//! choice, and the force-matching recruitment of Fig. 5 ([`crate::recruitment`]).

use crate::board::Side;
use crate::config::ControlConfig;
use crate::law::interface::{ControlLaw, LawInput, LawOutput};
use crate::pid::{Pid, PidOutput};
use crate::pwm::duty_permille_from_pct;
use crate::recruitment::{PeriodMeans, Recruiter};

/// The paper's law (section 3.1, Fig. 5–6): PID on e → signed command u;
/// u > 0 inflates side A at duty |u|, side B vents; u < 0 the reverse;
/// force-matching recruitment every PWM period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperLaw {
    pid: Pid,
    recruiter: Recruiter,
    last_command_pct: f32,
}

impl PaperLaw {
    /// A fresh law for `config`.
    pub fn new(config: &ControlConfig) -> Self {
        Self {
            pid: Pid::new(),
            recruiter: Recruiter::new(config.mode),
            last_command_pct: 0.0,
        }
    }

    /// The last PID command u, % duty (signed).
    pub fn last_command_pct(&self) -> f32 {
        self.last_command_pct
    }
}

impl ControlLaw for PaperLaw {
    fn reset(&mut self, config: &ControlConfig) {
        *self = Self::new(config);
    }

    fn update(&mut self, input: &LawInput<'_>) -> LawOutput {
        let cfg = input.config;
        let error_deg = input.error_deg();
        let PidOutput {
            command_pct,
            saturated,
        } = self.pid.update(
            &cfg.gains,
            error_deg,
            input.reference.velocity_deg_s - input.velocity_deg_s,
            cfg.control_period_s(),
        );
        self.last_command_pct = command_pct;
        let readings = PeriodMeans {
            angle_deg: input.angle_deg,
            error_deg,
            force_n: input.force_n,
            pressure_a_mpa: input.pressure_a_mpa,
            pressure_b_mpa: input.pressure_b_mpa,
        };
        let recruitment =
            self.recruiter
                .step(cfg, &input.reference, &readings, input.pwm_period_start);
        let duty = duty_permille_from_pct(command_pct);
        let (duty_a_permille, duty_b_permille) = if command_pct > 0.0 {
            (duty, 0)
        } else {
            (0, duty)
        };
        LawOutput {
            duty_a_permille,
            duty_b_permille,
            recruited_a: recruitment.count(Side::A),
            recruited_b: recruitment.count(Side::B),
            saturated,
        }
    }
}
