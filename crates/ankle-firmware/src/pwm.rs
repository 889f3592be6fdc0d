//! The 20 Hz PWM generator: duty (updated every control period) → valve
//! open/closed, by natural sampling against a sawtooth carrier.

/// Duty in per mille (0..=1000) from a command in % duty (sign ignored,
/// |u| clipped to 100 %, rounded).
pub fn duty_permille_from_pct(command_pct: f32) -> u16 {
    let permille = libm::roundf(command_pct.abs() * 10.0);
    if permille >= 1000.0 {
        1000
    } else if permille > 0.0 {
        permille as u16
    } else {
        0
    }
}

/// Sawtooth carrier of period `pwm_period_us` advanced by one control period
/// per step.
///
/// *Natural sampling*: the valve is open while the carrier phase is below the
/// duty. The valves switch only at control-period boundaries, so a control
/// period is "open" when the carrier at its midpoint is below the duty:
/// over one PWM period of P control periods the valve is open for
/// round(duty · P) periods (P = 50 at 1 ms / 50 ms: 2 % duty resolution).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PwmGenerator {
    period_us: u32,
    tick_us: u32,
    phase_us: u32,
}

impl PwmGenerator {
    /// A carrier of `period_us`, stepped by `tick_us`, at phase 0.
    pub const fn new(period_us: u32, tick_us: u32) -> Self {
        Self {
            period_us,
            tick_us,
            phase_us: 0,
        }
    }

    /// Back to phase 0 (start of a carrier period).
    pub fn reset(&mut self) {
        self.phase_us = 0;
    }

    /// Carrier phase of the current control period, µs since the period began.
    pub fn phase_us(&self) -> u32 {
        self.phase_us
    }

    /// Whether the current control period is the first of a carrier period
    /// (the moment recruitment is decided).
    pub fn is_period_start(&self) -> bool {
        self.phase_us == 0
    }

    /// Valve state for `duty_permille` during the current control period.
    pub fn is_on(&self, duty_permille: u16) -> bool {
        let midpoint_us = u64::from(self.phase_us) + u64::from(self.tick_us / 2);
        midpoint_us * 1000 < u64::from(duty_permille) * u64::from(self.period_us)
    }

    /// Move to the next control period.
    pub fn advance(&mut self) {
        self.phase_us += self.tick_us;
        if self.phase_us >= self.period_us {
            self.phase_us = 0;
        }
    }
}
