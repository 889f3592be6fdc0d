//! The firmware's [`Mcu`] executes the protocol's state function: random
//! command sequences (and control periods between them) through it get, at
//! every step, exactly the answers, `State`s, run ends and next state that
//! `ankle_protocol::contract::decide` decides
//! (`ankle_protocol::conformance::check_command`).

use ankle_firmware::scripted_board::ScriptedBoard;
use ankle_firmware::wire::{Dispatch, Handshake, Identity, Mcu};
use ankle_firmware::{BenchState, ControlConfig, Mode, TABLE_CAPACITY};
use ankle_protocol::CommandKind;
use ankle_protocol::conformance::check_command;
use ankle_protocol::contract::{Rule, STATES, rule};
use ankle_protocol::{
    Configure, Envelope, HostToMcu, McuToHost, PROTOCOL_VERSION, SCHEMA_FINGERPRINT, TrajPoint,
    Trajectory,
};
use proptest::prelude::*;

const IDENTITY: Identity = Identity {
    firmware_name: "state-machine-test",
    firmware_version: "0",
    is_virtual: false,
};

fn configure() -> Configure {
    let mut c = ControlConfig::paper(Mode::MultiPma, 4).wire;
    c.heartbeat_timeout_ms = 0;
    c
}

fn sine() -> Trajectory {
    Trajectory::Sine {
        amplitude_deg: 10.0,
        omega_rad_s: 1.0,
        offset_deg: 0.0,
        duration_s: 0.05,
    }
}

/// A command the property test may send, with its payload.
#[derive(Debug, Clone)]
enum Op {
    Hello { good: bool },
    Configure { valid: bool },
    SetTrajectory,
    BeginPoints { total: u32 },
    PointsChunk { offset: u32, len: usize },
    Arm,
    Start,
    Stop,
    Abort,
    Heartbeat,
    EStop,
    EStopReset,
    Step { periods: u8 },
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        3 => Just(Op::Hello { good: true }),
        1 => Just(Op::Hello { good: false }),
        3 => any::<bool>().prop_map(|valid| Op::Configure { valid }),
        3 => Just(Op::SetTrajectory),
        2 => prop_oneof![Just(2u32), Just(40), Just(TABLE_CAPACITY as u32 + 20)]
            .prop_map(|total| Op::BeginPoints { total }),
        2 => (0u32..40, 1usize..=16).prop_map(|(offset, len)| Op::PointsChunk { offset, len }),
        3 => Just(Op::Arm),
        3 => Just(Op::Start),
        2 => Just(Op::Stop),
        1 => Just(Op::Abort),
        2 => Just(Op::Heartbeat),
        1 => Just(Op::EStop),
        1 => Just(Op::EStopReset),
        3 => (1u8..80).prop_map(|periods| Op::Step { periods }),
    ]
}

/// The message of `op`; `None` for a step.
fn message(op: &Op) -> Option<HostToMcu> {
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

fn check_sequence(ops: &[Op]) -> Result<(), TestCaseError> {
    let mut mcu = Mcu::new(IDENTITY);
    let mut board = ScriptedBoard::new();
    let mut out: Vec<Envelope<McuToHost>> = Vec::new();
    let mut host_seq = 0u32;
    let mut next_mcu_seq = 0u32;
    for op in ops {
        out.clear();
        if let Some(msg) = message(op) {
            let seq = host_seq;
            host_seq += 1;
            let before = mcu.view();
            let dispatch = mcu.handle(seq, &msg, board.now_us, &mut |e| out.push(e));
            prop_assert_eq!(dispatch, Dispatch::Done);
            let sent: Vec<McuToHost> = out.iter().map(|e| e.msg.clone()).collect();
            if let Err(m) = check_command(&before, seq, &msg, &sent, &mcu.view()) {
                prop_assert!(
                    false,
                    "{:?} in {:?}: {} — sent {:?}, after {:?}",
                    msg.kind(),
                    before,
                    m,
                    sent,
                    mcu.view()
                );
            }
        } else if let Op::Step { periods } = op {
            for _ in 0..*periods {
                board.now_us += 1_000;
                mcu.step(&mut board, &mut |e| out.push(e));
            }
            match mcu.handshake() {
                Handshake::Pending => {
                    prop_assert!(out.is_empty(), "sent before the handshake: {:?}", out);
                }
                // After a refused Hello: events of a run still in progress
                // (its end, faults), no telemetry.
                Handshake::Refused => prop_assert!(
                    !out.iter().any(|e| matches!(e.msg, McuToHost::Telemetry(_))),
                    "telemetry after a refused Hello"
                ),
                Handshake::Done => {}
            }
        }
        // Envelope numbers are consecutive from 0.
        for e in &out {
            prop_assert_eq!(e.seq, next_mcu_seq);
            next_mcu_seq += 1;
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(600))]
    #[test]
    fn random_command_sequences_follow_the_contract(ops in prop::collection::vec(op(), 1..60)) {
        check_sequence(&ops)?;
    }
}

#[test]
fn every_state_is_reachable_through_the_table() {
    let mut seen = vec![BenchState::Disarmed];
    let mut i = 0;
    while i < seen.len() {
        for c in CommandKind::ALL {
            if let Rule::Go(to, _) = rule(seen[i], *c)
                && !seen.contains(&to)
            {
                seen.push(to);
            }
        }
        i += 1;
    }
    for s in STATES {
        assert!(seen.contains(&s), "{s:?} unreachable");
    }
}

#[test]
fn a_full_run_through_the_mcu() {
    let mut mcu = Mcu::new(IDENTITY);
    let mut board = ScriptedBoard::new();
    let mut out: Vec<McuToHost> = Vec::new();
    let msgs = [
        HostToMcu::hello(),
        HostToMcu::Configure(configure()),
        HostToMcu::SetTrajectory(sine()),
        HostToMcu::Arm,
        HostToMcu::Start,
    ];
    for (seq, msg) in msgs.iter().enumerate() {
        mcu.handle(seq as u32, msg, 0, &mut |e: Envelope<McuToHost>| {
            out.push(e.msg)
        });
    }
    out.clear();
    for _ in 0..60 {
        board.now_us += 1_000;
        mcu.step(&mut board, &mut |e: Envelope<McuToHost>| out.push(e.msg));
    }
    let running = ankle_protocol::StateFlags::RUNNING;
    let samples = out
        .iter()
        .filter(|m| matches!(m, McuToHost::Telemetry(t) if t.flags & running != 0))
        .count() as u32;
    let finished = out.iter().find_map(|m| match m {
        McuToHost::RunFinished { samples, reason } => Some((*samples, *reason)),
        _ => None,
    });
    assert_eq!(
        finished,
        Some((samples, ankle_protocol::Reason::TrajectoryDone))
    );
    assert_eq!(mcu.state(), BenchState::Armed);
}

#[test]
fn spec_states_the_settle_periods_of_the_code() {
    let spec = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../protocol/SPEC.md"
    ))
    .expect("SPEC.md");
    let n = ankle_firmware::wire::SETTLE_PERIODS;
    assert!(
        spec.contains(&format!(
            "runs **{n} idle control periods** (`SETTLE_PERIODS`"
        )),
        "SPEC §4.6 must state the {n} settle periods"
    );
    assert!(spec.contains(&format!("the {n} settling periods of §4.6")));
}
