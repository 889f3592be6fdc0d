//! `ankle-firmware`: the control core of the bionic robotic ankle (Fang et
//! al. 2024), `no_std`, no heap, no allocator — the same code runs on the
//! bench's STM32F103 (Cortex-M3, 72 MHz, no FPU, 20 KiB RAM) and inside the
//! emulator.
//!
//! # Pieces
//! * [`Board`]: the only hardware access — valves, encoder, force
//!   transducer, side pressures, MCU clock.
//! * [`ControlConfig`]: the protocol's `Configure` as it is (mode, N, gains
//!   in % duty per degree, periods, error band, margin, limits, heartbeat,
//!   PMA model eq 13, load model eq 9–12) plus the core-only load-force
//!   source and model-law tuning; [`ControlConfig::validate`].
//! * [`wire`]: the MCU side of the protocol — [`wire::Mcu`] answers host
//!   messages and turns control periods into telemetry, for every platform
//!   (the emulator, the processor-in-the-loop binary, the STM32F103 board);
//!   it and the [`Controller`] execute the protocol's state machine
//!   (`ankle_protocol::contract`), which is the one table of what each state
//!   accepts.
//! * [`Trajectory`]: the reference generator (sine, step, ramp, chirp, and a
//!   streamed piecewise-linear [`PointTable`]) giving θd, θ̇d, θ̈d.
//! * [`law`]: the [`ControlLaw`] trait and the [`Law`] enum; [`PaperLaw`] is
//!   the paper's PID → signed duty → side choice, with the force-matching
//!   recruitment of Fig. 5 ([`recruitment`]). [`ModelLaw`]
//!   ([`ControllerKind::ModelBased`], [`law::model_based`]) is the second law:
//!   model-based feed-forward (eq 9–13) with pressure feedback and the valve
//!   model of eq 20–23 ([`pneumatics`]), recruitment by the coming force
//!   demand, and an online load estimate ([`load_estimator`]).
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
//! # Cost on the Cortex-M3 (measured)
//! 1 kHz control at 72 MHz leaves 72 000 cycles per period (STM32F103C8:
//! 64 KiB flash, 20 KiB RAM). The instructions per control step of both
//! laws, measured on the target ISA under QEMU, what they mean in cycles,
//! and the flash, RAM and stack figures are in docs/firmware.md ("Measured
//! on the target ISA"; `cargo run -p ankle-e2e --bin pil-bench`,
//! `scripts/firmware-size.sh`) — the one place they are kept. The
//! [`Controller`] and the point table ([`TABLE_CAPACITY`] vertices) are
//! most of the static RAM.
//! Instructions are not cycles: the STM32F103 binary measures its own
//! steps with the DWT cycle counter and reports them at the end of every
//! run ([`step_cost`]); the sine and cosine are fixed point ([`trig`]).
//!
//! Host figure (criterion, `cargo bench -p ankle-firmware --bench step`,
//! shared 2-core x86 machine, medians): one step ≈ 140 ns (Multi-PMA N = 4,
//! sine, transducer), ≈ 140–155 ns for a recruitment period (either source).

#![no_std]

pub mod board;
pub mod config;
pub mod controller;
pub mod law;
pub mod load_estimator;
pub mod pid;
pub mod pma;
pub mod pneumatics;
pub mod pwm;
pub mod recruitment;
pub mod safety;
pub mod step_cost;
pub mod trajectory;
pub mod trig;
pub mod wire;

#[cfg(any(test, feature = "test-double"))]
pub mod scripted_board;

#[cfg(feature = "proptest")]
pub mod host_ops;

pub use ankle_protocol::CommandKind;
pub use board::{Board, DEG_PER_COUNT, MAX_PMAS_PER_SIDE, Side, counts_to_deg};
pub use config::{
    ActuatorModel, ConfigError, ControlConfig, ControllerKind, LoadForceSource, LoadModel, Mode,
    ModelTuning, PidGains, SafetyLimits,
};
pub use controller::{
    ControlSample, Controller, STOP_RAMP_RATE_DEG_S, StateFlags, StepOutput, TableStatus,
};
pub use law::{ControlLaw, Law, LawInput, LawOutput, ModelLaw, PaperLaw};
pub use load_estimator::LoadEstimator;
pub use pid::{Pid, RateEstimator};
pub use pma::{LoadTorque, PmaForce};
pub use pneumatics::HoldingDutyTable;
pub use pwm::PwmGenerator;
pub use recruitment::{Recruiter, Recruitment};
pub use safety::{BenchState, CommandError, Fault, Readings, Reason, StateChange};
pub use trajectory::{
    Parametric, PointTable, Progress, Reference, TABLE_CAPACITY, TablePoint, Trajectory,
    TrajectoryError,
};

#[cfg(test)]
mod tests;
