//! The firmware's [`Mcu`] executes the protocol's state function: random
//! command sequences (and control periods between them) through it get, at
//! every step, exactly the answers, `State`s, run ends and next state that
//! `ankle_protocol::contract::decide` decides
//! (`ankle_protocol::conformance::check_command`). The sequences are the
//! shared strategy of `ankle_firmware::host_ops`, with refused `Configure`s
//! and control periods.

use ankle_firmware::BenchState;
use ankle_firmware::host_ops::{Mix, Op, configure, message, op, sine};
use ankle_firmware::scripted_board::ScriptedBoard;
use ankle_firmware::wire::{Dispatch, Handshake, Identity, Mcu};
use ankle_protocol::CommandKind;
use ankle_protocol::conformance::check_command;
use ankle_protocol::contract::{Rule, STATES, rule};
use ankle_protocol::{Envelope, HostToMcu, McuToHost};
use proptest::prelude::*;

const IDENTITY: Identity = Identity {
    firmware_name: "state-machine-test",
    firmware_version: "0",
    is_virtual: false,
};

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

/// Everything: the firmware validates a `Configure` and has control periods.
const FIRMWARE_MIX: Mix = Mix {
    invalid_configure: true,
    control_periods: true,
};

proptest! {
    #![proptest_config(ProptestConfig::with_cases(600))]
    #[test]
    fn random_command_sequences_follow_the_contract(ops in prop::collection::vec(op(FIRMWARE_MIX), 1..60)) {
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
