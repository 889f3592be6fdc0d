//! Unit tests of the core's logic against the scripted test board
//! ([`ScriptedBoard`]), one file per part of the core (the closed loop
//! against the real plant is tested in `ankle-emulator`).

extern crate std;

use std::vec::Vec;

use crate::board::{Side, first_n_mask};
use crate::config::{ConfigError, ControlConfig, LoadForceSource, Mode, PidGains};
use crate::controller::{Controller, StateFlags, StepOutput};
use crate::pid::{Pid, RateEstimator};
use crate::pma::PmaForce;
use crate::pwm::{PwmGenerator, duty_permille_from_pct};
use crate::recruitment::{
    ForceMatch, PeriodMeans, Recruiter, Recruitment, antagonist_count, decide, force_matched_count,
    next_agonist_count,
};
use crate::safety::{
    BenchState, CommandError, INTERNAL_CLOCK_BACKWARDS, INTERNAL_TABLE_UNDERRUN, Reason,
    SENSOR_ENCODER_JUMP, SENSOR_FORCE_INVALID, SENSOR_PRESSURE_A_INVALID,
    SENSOR_PRESSURE_B_INVALID,
};
use crate::scripted_board::ScriptedBoard;
use crate::trajectory::{Parametric, Progress, Reference, TablePoint, Trajectory, TrajectoryError};
use ankle_protocol::CommandKind;

mod config;
mod pid_pwm;
mod recruitment;
mod resources;
mod run_flow;
mod safety;
mod trajectory;
mod wire_log;

// ----------------------------------------------------------------- test board

/// The crate's one test double of `Board`.
pub(super) type TestBoard = ScriptedBoard;

pub(super) fn sine(amplitude_deg: f32, duration_s: f32) -> Trajectory {
    Trajectory::Parametric(Parametric::Sine {
        amplitude_deg,
        omega_rad_s: 1.0,
        offset_deg: 0.0,
        duration_s,
    })
}

pub(super) fn hold(angle_deg: f32, duration_s: f32) -> Trajectory {
    Trajectory::Parametric(Parametric::Step {
        from_deg: angle_deg,
        to_deg: angle_deg,
        at_s: 0.0,
        duration_s,
    })
}

pub(super) fn config(mode: Mode, n: u8) -> ControlConfig {
    ControlConfig::paper(mode, n)
}

/// Configured, trajectory loaded, armed, started; heartbeat at t = 0.
pub(super) fn running(cfg: ControlConfig, trajectory: Trajectory) -> (Controller, TestBoard) {
    let mut ctl = Controller::with_config(cfg).expect("valid config");
    ctl.set_trajectory(trajectory).expect("valid trajectory");
    ctl.arm().expect("arm");
    ctl.start().expect("start");
    (ctl, TestBoard::new())
}

pub(super) fn assert_safe(out: &StepOutput, board: &TestBoard, reason: Reason) {
    let change = out.state_change.expect("a state change");
    assert_eq!(change.state, BenchState::SafeState);
    assert_eq!(change.reason, reason);
    assert_eq!(out.fault.map(|f| f.reason), Some(reason));
    assert_eq!(board.last_valves(), (0, 0), "all valves closed");
    assert_eq!(out.sample.valve_mask(), 0);
    assert_ne!(out.sample.flags & StateFlags::SAFE_STATE, 0);
    assert_ne!(out.sample.flags & StateFlags::FAULT, 0);
}
