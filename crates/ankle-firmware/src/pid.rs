//! PID on the angle error with derivative on measurement and conditional
//! integration (anti-windup), and the encoder rate estimator it uses.

use crate::config::PidGains;

/// Largest command, % duty (|u| is clipped to this and then becomes the duty).
pub const COMMAND_LIMIT_PCT: f32 = 100.0;

/// Encoder samples spanned by the rate estimate (an endpoint difference over
/// the window). At 1 kHz a 10 ms window bounds the error of one encoder count
/// (0.036°) to ±3.6 °/s (±18 % duty at the simulation-section Kd = 5 %/(°/s),
/// ±3 % at the experiment Kd) and delays the estimate by 5 ms. The delay
/// matters more than the noise: in closed loop on the reference plant (docs/model.md §2.8)
/// (20 sin t, simulation gains) a 16 ms window made D-PMA limit-cycle near
/// θ = 0 (RMSE 2.10° against 1.38° at 10 ms; 32 ms: 4.2°), while 4–12 ms
/// windows all track.
pub const RATE_WINDOW_SAMPLES: usize = 10;

/// One PID output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidOutput {
    /// Command u, % duty, clipped to ±[`COMMAND_LIMIT_PCT`]; the sign picks the
    /// side (u > 0 → side A inflates).
    pub command_pct: f32,
    /// Whether the unclipped command exceeded the limit.
    pub saturated: bool,
}

/// PID controller, u = Kp e + Ki ∫e dt + Kd (θ̇d − θ̇) in % duty.
///
/// *Derivative on measurement*: the rate term uses the measured rate θ̇ (from
/// [`RateEstimator`]) against the reference generator's analytic θ̇d, never a
/// numerical derivative of e, so a step in θd gives no derivative kick; for a
/// smooth reference it equals Kd ė.
///
/// *Anti-windup*: conditional integration — the integral does not grow while
/// the command is saturated in the direction the error pushes it — and the
/// integral term is clamped to ±100 %.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Pid {
    integral_pct: f32,
}

impl Pid {
    /// A PID with an empty integrator.
    pub const fn new() -> Self {
        Self { integral_pct: 0.0 }
    }

    /// Empty the integrator.
    pub fn reset(&mut self) {
        self.integral_pct = 0.0;
    }

    /// Current integral term, % duty.
    pub fn integral_pct(&self) -> f32 {
        self.integral_pct
    }

    /// One update: `error_deg` = θd − θ, `error_rate_deg_s` = θ̇d − θ̇ (measured),
    /// `dt_s` = control period.
    pub fn update(
        &mut self,
        gains: &PidGains,
        error_deg: f32,
        error_rate_deg_s: f32,
        dt_s: f32,
    ) -> PidOutput {
        let p = gains.kp_pct_per_deg * error_deg;
        let d = gains.kd_pct_s_per_deg * error_rate_deg_s;
        let candidate = (self.integral_pct + gains.ki_pct_per_deg_s * error_deg * dt_s)
            .clamp(-COMMAND_LIMIT_PCT, COMMAND_LIMIT_PCT);
        let unclipped = p + candidate + d;
        let winding_up = unclipped.abs() > COMMAND_LIMIT_PCT && unclipped * error_deg > 0.0;
        if !winding_up {
            self.integral_pct = candidate;
        }
        let u = p + self.integral_pct + d;
        PidOutput {
            command_pct: u.clamp(-COMMAND_LIMIT_PCT, COMMAND_LIMIT_PCT),
            saturated: u.abs() > COMMAND_LIMIT_PCT,
        }
    }
}

/// Angular rate from encoder counts: (counts_k − counts_{k−W}) / (W dt) over a
/// ring of the last [`RATE_WINDOW_SAMPLES`] readings (shorter right after a reset).
#[derive(Debug, Clone, Copy)]
pub struct RateEstimator {
    history: [i32; RATE_WINDOW_SAMPLES],
    next: usize,
    filled: usize,
}

impl Default for RateEstimator {
    fn default() -> Self {
        Self::new()
    }
}

impl RateEstimator {
    /// An estimator with no history (rate 0 until two readings).
    pub const fn new() -> Self {
        Self {
            history: [0; RATE_WINDOW_SAMPLES],
            next: 0,
            filled: 0,
        }
    }

    /// Forget the history.
    pub fn reset(&mut self) {
        self.filled = 0;
        self.next = 0;
    }

    /// Add the reading of this period and return the rate, degrees per second.
    pub fn push(&mut self, counts: i32, dt_s: f32) -> f32 {
        let span = self.filled;
        let oldest = if span == RATE_WINDOW_SAMPLES {
            self.history[self.next]
        } else {
            self.history[0]
        };
        self.history[self.next] = counts;
        self.next = (self.next + 1) % RATE_WINDOW_SAMPLES;
        if self.filled < RATE_WINDOW_SAMPLES {
            self.filled += 1;
        }
        if span == 0 {
            return 0.0;
        }
        let delta = counts.wrapping_sub(oldest) as f32;
        delta * crate::board::DEG_PER_COUNT / (span as f32 * dt_s)
    }
}
