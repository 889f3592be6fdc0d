//! `ankle-firmware`: the control core of the bionic robotic ankle (Fang et
//! al. 2024), `no_std`, no heap, no allocator — the same code runs on the
//! bench's STM32F103 (Cortex-M3, 72 MHz, no FPU, 20 KiB RAM) and inside the
//! emulator.
//!
//! # Pieces
//! * [`Board`]: the only hardware access — valves, encoder, force
//!   transducer, side pressures, MCU clock.
//! * [`ControlConfig`]: mirror of the protocol's `Configure` (mode, N, gains
//!   in % duty per degree, periods, error band, margin, limits, heartbeat,
//!   PMA model eq 13, load model eq 9–12); [`ControlConfig::validate`].
//! * [`Trajectory`]: the reference generator (sine, step, ramp, chirp, and a
//!   streamed piecewise-linear [`PointTable`]) giving θd, θ̇d, θ̈d.
//! * [`law`]: the [`ControlLaw`] trait and the [`Law`] enum; [`PaperLaw`] is
//!   the paper's PID → signed duty → side choice, with the force-matching
//!   recruitment of Fig. 5 ([`recruitment`]).
//! * [`PwmGenerator`]: 20 Hz carrier, natural sampling, duty updated every period.
//! * [`safety`]: the supervisor's states, reasons, faults and checks;
//!   [`Controller`] runs it: Disarmed → Armed → Running (→ Stopping) →
//!   Armed/Disarmed, SafeState on abort or any fault, EStopLatched until
//!   `estop_reset`. The safe state is all valves closed (supply shut, PMAs vented).
//!
//! # Sign conventions
//! θ > 0 is counterclockwise and contracts side A (ε_A = ε0 + r θ, eq 17).
//! e = θd − θ. PID output u > 0 inflates side A at duty |u| and vents side
//! B; u < 0 the reverse. Recruitment's error band uses e · dir(agonist) with
//! dir(A) = +1, dir(B) = −1, so "lagging behind θd in the direction the
//! agonist pulls" is positive for either side (see [`recruitment`]).
//!
//! # Load force for recruitment
//! By default F_l comes from the force transducer, as on the paper's bench
//! (section 4): |F_A − F_B| averaged over the PWM period plus the
//! antagonists' resistance from eq 13 at their contraction and measured
//! pressure. [`LoadForceSource::Model`] uses (T_m(θ) + J θ̈d + c θ̇d) / r
//! instead (needs the load mass). Margin: recruit until n F ≥ (1 + 0.2) F_l.
//!
//! # Cycle budget (Cortex-M3 at 72 MHz, no FPU)
//! 1 kHz control → 72 000 cycles per period. Soft-float f32 (compiler-rt
//! `__aeabi_f*`) costs roughly add/sub 30–60, mul 30–50, div 70–150, compare
//! ~20 cycles; libm `sinf`/`cosf` ~1 000–2 000 cycles each.
//! One [`Controller::step`] in Running with a sine reference:
//! * reference: one `sinf` + one `cosf` + ~8 flops ≈ 3 000–4 500 cycles;
//! * rate estimate, PID with anti-windup, duty, PWM compare: ~25 flops +
//!   integer work ≈ 1 500 cycles;
//! * supervisor (watchdog, plausibility, limits): ~12 compares/flops ≈ 500;
//! * recruitment accumulation every period: 5 adds ≈ 250; the decision every
//!   50th period: two eq 13 polynomials (~20 flops), up to 4 compares, one
//!   `sinf` with the model source ≈ 1 500–3 500, i.e. < 100 per period averaged;
//! * glue, sample assembly, board calls ≈ 1 000.
//!
//! Estimate: about 7 000–8 000 cycles per period (~10 % of the budget),
//! worst case (recruitment period, model source, chirp) under 12 000 cycles
//! (< 17 %). RAM: the [`Controller`] is about 2.3 KiB, 2 KiB of it the point
//! table ([`TABLE_CAPACITY`] vertices). The host-side criterion bench
//! (`benches/step.rs`) measures the same step on x86.

#![no_std]

pub mod board;
pub mod config;
pub mod controller;
pub mod law;
pub mod pid;
pub mod pma;
pub mod pwm;
pub mod recruitment;
pub mod safety;
pub mod trajectory;

pub use board::{Board, COUNTS_PER_REV, DEG_PER_COUNT, MAX_PMAS_PER_SIDE, Side, counts_to_deg};
pub use config::{
    ActuatorModel, ConfigError, ControlConfig, ControllerKind, LoadForceSource, LoadModel, Mode,
    PidGains, SafetyLimits,
};
pub use controller::{
    ControlSample, Controller, STOP_RAMP_RATE_DEG_S, StateFlags, StepOutput, TableStatus,
};
pub use law::{ControlLaw, Law, LawInput, LawOutput, PaperLaw};
pub use pid::{Pid, RateEstimator};
pub use pwm::PwmGenerator;
pub use recruitment::{Recruiter, Recruitment};
pub use safety::{BenchState, Command, CommandError, Fault, Readings, Reason, StateChange};
pub use trajectory::{
    PointTable, Progress, Reference, TABLE_CAPACITY, TablePoint, Trajectory, TrajectoryError,
};

#[cfg(test)]
mod tests;
