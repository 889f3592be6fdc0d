//! Random host command sequences for property tests (feature `proptest`):
//! the one strategy the firmware's own contract test and the workspace's
//! agreement test (the firmware's [`crate::wire::Mcu`] against the e2e
//! tests' fake MCU) draw their commands from, with each command's message.
//!
//! Every command of the host's set is drawn, with payloads around the
//! edges the contract decides on: a good and a wrong fingerprint, a valid
//! and (when [`Mix::invalid_configure`]) a refused `Configure`, point tables
//! smaller and larger than the MCU's, chunks at any offset of any length
//! (an empty one is the window poll); and, when [`Mix::control_periods`],
//! control periods between them.

use ankle_protocol::{
    Configure, HostToMcu, PROTOCOL_VERSION, SCHEMA_FINGERPRINT, TrajPoint, Trajectory,
};
use proptest::prelude::*;
use proptest::std_facade::Vec;
use proptest::strategy::Union;

use crate::{ControlConfig, Mode, TABLE_CAPACITY};

/// One step of a random sequence: a command with its payload, or control
/// periods of the MCU.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Op {
    /// `Hello`, with the right or a wrong schema fingerprint.
    Hello {
        /// The right fingerprint.
        good: bool,
    },
    /// `Configure` ([`configure`]), or one the MCU must refuse.
    Configure {
        /// [`configure`] as it is; else its PWM period is made the control
        /// period (ratio 1, refused by the firmware's validation).
        valid: bool,
    },
    /// `SetTrajectory` of [`sine`].
    SetTrajectory,
    /// `BeginPoints` of a table of `total` points.
    BeginPoints {
        /// The table's length.
        total: u32,
    },
    /// `PointsChunk` of `len` points at `offset`.
    PointsChunk {
        /// Where the chunk goes.
        offset: u32,
        /// How many points (0: the window poll).
        len: usize,
    },
    /// `Arm`.
    Arm,
    /// `Start`.
    Start,
    /// `Stop`.
    Stop,
    /// `Abort`.
    Abort,
    /// `Heartbeat`.
    Heartbeat,
    /// `EStop`.
    EStop,
    /// `EStopReset`.
    EStopReset,
    /// Control periods of 1 ms, no command.
    Step {
        /// How many.
        periods: u8,
    },
}

/// What a sequence may contain beyond the commands a device executes by
/// the contract's table alone.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Mix {
    /// `Configure`s the firmware's validation refuses (a device that
    /// trusts a `Configure`'s contents answers them otherwise).
    pub invalid_configure: bool,
    /// [`Op::Step`]s (an execution that has control periods).
    pub control_periods: bool,
}

/// The random step (see the module documentation).
pub fn op(mix: Mix) -> impl Strategy<Value = Op> {
    let configure = if mix.invalid_configure {
        any::<bool>().boxed()
    } else {
        Just(true).boxed()
    };
    let mut arms: Vec<(u32, BoxedStrategy<Op>)> = Vec::new();
    arms.extend([
        (3, Just(Op::Hello { good: true }).boxed()),
        (1, Just(Op::Hello { good: false }).boxed()),
        (
            3,
            configure.prop_map(|valid| Op::Configure { valid }).boxed(),
        ),
        (3, Just(Op::SetTrajectory).boxed()),
        (
            2,
            prop_oneof![
                Just(2u32),
                Just(20),
                Just(40),
                Just(TABLE_CAPACITY as u32 + 20)
            ]
            .prop_map(|total| Op::BeginPoints { total })
            .boxed(),
        ),
        (
            3,
            (0u32..40, 0usize..=16)
                .prop_map(|(offset, len)| Op::PointsChunk { offset, len })
                .boxed(),
        ),
        (3, Just(Op::Arm).boxed()),
        (3, Just(Op::Start).boxed()),
        (2, Just(Op::Stop).boxed()),
        (1, Just(Op::Abort).boxed()),
        (2, Just(Op::Heartbeat).boxed()),
        (1, Just(Op::EStop).boxed()),
        (1, Just(Op::EStopReset).boxed()),
    ]);
    if mix.control_periods {
        arms.push((
            3,
            (1u8..80).prop_map(|periods| Op::Step { periods }).boxed(),
        ));
    }
    Union::new_weighted(arms)
}

/// The `Configure` of the sequences: the paper's Multi-PMA N = 4, no
/// heartbeat watchdog (the sequences send heartbeats at random).
pub fn configure() -> Configure {
    let mut c = ControlConfig::paper(Mode::MultiPma, 4).wire;
    c.heartbeat_timeout_ms = 0;
    c
}

/// The parametric trajectory of the sequences: a 50 ms sine.
pub fn sine() -> Trajectory {
    Trajectory::Sine {
        amplitude_deg: 10.0,
        omega_rad_s: 1.0,
        offset_deg: 0.0,
        duration_s: 0.05,
    }
}

/// The message of `op`; `None` for control periods.
pub fn message(op: &Op) -> Option<HostToMcu> {
    Some(match *op {
        Op::Hello { good } => HostToMcu::Hello {
            protocol_version: PROTOCOL_VERSION,
            schema_fingerprint: if good {
                SCHEMA_FINGERPRINT
            } else {
                !SCHEMA_FINGERPRINT
            },
        },
        Op::Configure { valid } => {
            let mut c = configure();
            if !valid {
                c.pwm_period_us = c.control_period_us; // ratio 1: refused
            }
            HostToMcu::Configure(c)
        }
        Op::SetTrajectory => HostToMcu::SetTrajectory(sine()),
        Op::BeginPoints { total } => HostToMcu::BeginPoints {
            total_points: total,
            duration_s: 0.5,
        },
        Op::PointsChunk { offset, len } => {
            let mut points = heapless::Vec::new();
            for i in 0..len as u32 {
                let _ = points.push(TrajPoint {
                    t_ms: (offset + i) * 2,
                    angle_mdeg: 0,
                });
            }
            HostToMcu::PointsChunk { offset, points }
        }
        Op::Arm => HostToMcu::Arm,
        Op::Start => HostToMcu::Start,
        Op::Stop => HostToMcu::Stop,
        Op::Abort => HostToMcu::Abort,
        Op::Heartbeat => HostToMcu::Heartbeat {
            host_time_us: 0,
            ack_mcu_time_us: 0,
        },
        Op::EStop => HostToMcu::EStop,
        Op::EStopReset => HostToMcu::EStopReset,
        Op::Step { .. } => return None,
    })
}
