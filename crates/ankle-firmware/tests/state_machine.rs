//! The MCU's state machine against its table: SPEC.md holds the table
//! verbatim, and random command sequences through [`Mcu`] get exactly the
//! answers and transitions the table and its rules say.

use ankle_firmware::scripted_board::ScriptedBoard;
use ankle_firmware::wire::state_machine::{Cmd, Rule, STATES, render_markdown, rule};
use ankle_firmware::wire::{Dispatch, Handshake, Identity, Mcu};
use ankle_firmware::{BenchState, ControlConfig, Mode, TABLE_CAPACITY};
use ankle_protocol::{
    Configure, Envelope, ErrorCode, HostToMcu, McuToHost, PROTOCOL_VERSION, SCHEMA_FINGERPRINT,
    TrajPoint, Trajectory,
};
use proptest::prelude::*;

const IDENTITY: Identity = Identity {
    firmware_name: "state-machine-test",
    firmware_version: "0",
    is_virtual: false,
};

#[test]
fn spec_holds_the_generated_state_machine() {
    let mut table = String::new();
    render_markdown(&mut table).expect("render");
    let spec = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../protocol/SPEC.md"
    ))
    .expect("SPEC.md");
    let begin = "<!-- state-machine:begin -->\n";
    let end = "<!-- state-machine:end -->";
    let start = spec.find(begin).expect("begin marker") + begin.len();
    let stop = spec.find(end).expect("end marker");
    assert_eq!(
        &spec[start..stop],
        table,
        "protocol/SPEC.md §6.1 is stale; replace the block between the markers with:\n{table}"
    );
}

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

/// The command (its table column) and message of `op`; `None` for a step.
fn message(op: &Op) -> Option<(Option<Cmd>, HostToMcu)> {
    let (cmd, msg) = match *op {
        Op::Hello { good } => (
            None,
            HostToMcu::Hello {
                protocol_version: PROTOCOL_VERSION,
                schema_fingerprint: if good {
                    SCHEMA_FINGERPRINT
                } else {
                    !SCHEMA_FINGERPRINT
                },
            },
        ),
        Op::Configure { valid } => {
            let mut c = configure();
            if !valid {
                c.pwm_period_us = c.control_period_us; // ratio 1: refused
            }
            (Some(Cmd::Configure), HostToMcu::Configure(c))
        }
        Op::SetTrajectory => (Some(Cmd::SetTrajectory), HostToMcu::SetTrajectory(sine())),
        Op::BeginPoints { total } => (
            Some(Cmd::BeginPoints),
            HostToMcu::BeginPoints {
                total_points: total,
                duration_s: 0.5,
            },
        ),
        Op::PointsChunk { offset, len } => {
            let mut points = heapless::Vec::new();
            for i in 0..len as u32 {
                let _ = points.push(TrajPoint {
                    t_ms: (offset + i) * 2,
                    angle_mdeg: 0,
                });
            }
            (
                Some(Cmd::PointsChunk),
                HostToMcu::PointsChunk { offset, points },
            )
        }
        Op::Arm => (Some(Cmd::Arm), HostToMcu::Arm),
        Op::Start => (Some(Cmd::Start), HostToMcu::Start),
        Op::Stop => (Some(Cmd::Stop), HostToMcu::Stop),
        Op::Abort => (Some(Cmd::Abort), HostToMcu::Abort),
        Op::Heartbeat => (
            Some(Cmd::Heartbeat),
            HostToMcu::Heartbeat {
                host_time_us: 0,
                ack_mcu_time_us: 0,
            },
        ),
        Op::EStop => (Some(Cmd::EStop), HostToMcu::EStop),
        Op::EStopReset => (Some(Cmd::EStopReset), HostToMcu::EStopReset),
        Op::Step { .. } => return None,
    };
    Some((cmd, msg))
}

/// Codes a precondition or the message's content may give instead of the
/// table's acceptance.
fn precondition_codes(cmd: Cmd) -> &'static [ErrorCode] {
    use ErrorCode::*;
    match cmd {
        Cmd::Configure => &[BadConfig],
        Cmd::SetTrajectory | Cmd::BeginPoints => &[NotConfigured, BadTrajectory],
        Cmd::PointsChunk => &[
            NotConfigured,
            NoTrajectory,
            ChunkOutOfOrder,
            TableFull,
            BadTrajectory,
        ],
        Cmd::Arm => &[NotConfigured, NoTrajectory, BadTrajectory],
        Cmd::Start => &[NoTrajectory],
        _ => &[],
    }
}

fn is_answer(m: &McuToHost) -> bool {
    matches!(
        m,
        McuToHost::Ack { .. }
            | McuToHost::Nack { .. }
            | McuToHost::ChunkAck { .. }
            | McuToHost::HelloReply(_)
    )
}

fn check_answer(
    cmd: Cmd,
    seq: u32,
    before: BenchState,
    after: BenchState,
    answer: &McuToHost,
) -> Result<(), TestCaseError> {
    match (rule(before, cmd), answer) {
        (Rule::Stay | Rule::Go(_), McuToHost::Nack { seq: s, code }) => {
            prop_assert_eq!(*s, seq);
            prop_assert!(
                precondition_codes(cmd).contains(code),
                "{:?} in {:?}: unexpected {:?}",
                cmd,
                before,
                code
            );
            prop_assert_eq!(after, before, "a refused command changes nothing");
        }
        (Rule::Stay, McuToHost::Ack { seq: s } | McuToHost::ChunkAck { seq: s, .. }) => {
            prop_assert_eq!(*s, seq);
            prop_assert_eq!(after, before);
        }
        (Rule::Go(to), McuToHost::Ack { seq: s }) => {
            prop_assert_eq!(*s, seq);
            prop_assert_eq!(after, to, "{:?} in {:?}", cmd, before);
        }
        (Rule::BadState, McuToHost::Nack { seq: s, code }) => {
            prop_assert_eq!(*s, seq);
            prop_assert_eq!(*code, ErrorCode::BadState, "{:?} in {:?}", cmd, before);
            prop_assert_eq!(after, before);
        }
        (Rule::Latched, McuToHost::Nack { seq: s, code }) => {
            prop_assert_eq!(*s, seq);
            prop_assert_eq!(*code, ErrorCode::EStopLatched);
            prop_assert_eq!(after, before);
        }
        (r, a) => prop_assert!(
            false,
            "{:?} in {:?}: rule {:?}, answer {:?}",
            cmd,
            before,
            r,
            a
        ),
    }
    Ok(())
}

fn check_sequence(ops: &[Op]) -> Result<(), TestCaseError> {
    let mut mcu = Mcu::new(IDENTITY);
    let mut board = ScriptedBoard::new();
    let mut out: Vec<Envelope<McuToHost>> = Vec::new();
    let mut host_seq = 0u32;
    let mut next_mcu_seq = 0u32;
    for op in ops {
        out.clear();
        if let Some((cmd, msg)) = message(op) {
            let seq = host_seq;
            host_seq += 1;
            let before = mcu.state();
            let handshake = mcu.handshake();
            let dispatch = mcu.handle(seq, &msg, board.now_us, &mut |e| out.push(e));
            prop_assert_eq!(dispatch, Dispatch::Done);
            let answers: Vec<&McuToHost> = out
                .iter()
                .map(|e| &e.msg)
                .filter(|m| is_answer(m))
                .collect();
            match cmd {
                None => prop_assert_eq!(answers.len(), 1, "Hello: {:?}", out),
                Some(cmd) => {
                    let estop = cmd == Cmd::EStop;
                    if handshake == Handshake::Pending && !estop {
                        prop_assert!(out.is_empty(), "{:?} answered before the handshake", op);
                    } else {
                        prop_assert_eq!(answers.len(), 1, "one answer to {:?}: {:?}", op, out);
                        if handshake == Handshake::Refused && !estop {
                            prop_assert_eq!(
                                answers[0],
                                &McuToHost::Nack {
                                    seq,
                                    code: ErrorCode::NoHandshake
                                }
                            );
                        } else {
                            check_answer(cmd, seq, before, mcu.state(), answers[0])?;
                        }
                    }
                }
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
    fn random_command_sequences_follow_the_table(ops in prop::collection::vec(op(), 1..60)) {
        check_sequence(&ops)?;
    }
}

#[test]
fn every_state_is_reachable_through_the_table() {
    let mut seen = vec![BenchState::Disarmed];
    let mut i = 0;
    while i < seen.len() {
        for c in Cmd::ALL {
            if let Rule::Go(to) = rule(seen[i], c)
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
