//! The contract's decisions on the cases the SPEC names: the handshake
//! gate, the latch, precedence, the run's start and end, and the events.

use ankle_protocol::contract::{
    Change, CommandKind, Handshake, Loaded, McuEvent, McuView, Reply, Verdict, decide, on_event,
};
use ankle_protocol::{BenchState, EmulatorCommand, ErrorCode, HostToMcu, Reason, StateChange};

fn view(state: BenchState) -> McuView {
    McuView {
        handshake: Handshake::Done,
        state,
        configured: true,
        trajectory: Loaded::Parametric,
        run_in_progress: state.is_controlling(),
    }
}

#[test]
fn every_host_message_has_its_line_in_the_command_table() {
    assert_eq!(CommandKind::ALL.len(), 13);
    assert_eq!(HostToMcu::Arm.kind(), CommandKind::Arm);
    assert_eq!(CommandKind::PointsChunk.reply(), Reply::ChunkAck);
    assert_eq!(CommandKind::Hello.reply(), Reply::HelloReply);
    assert_eq!(CommandKind::Configure.name(), "Configure");
}

#[test]
fn estop_is_obeyed_before_the_handshake_and_changes_nothing_when_latched() {
    let pending = McuView::POWER_UP;
    match decide(&pending, &HostToMcu::EStop) {
        Verdict::Accept { change, .. } => assert_eq!(
            change.state,
            Some(StateChange {
                state: BenchState::EStopLatched,
                reason: Reason::EStop
            })
        ),
        v => panic!("{v:?}"),
    }
    assert_eq!(decide(&pending, &HostToMcu::Arm), Verdict::Ignore);
    let refused = McuView {
        handshake: Handshake::Refused,
        ..pending
    };
    assert_eq!(
        decide(&refused, &HostToMcu::Arm),
        Verdict::Refuse(ErrorCode::NoHandshake)
    );
    match decide(&view(BenchState::EStopLatched), &HostToMcu::EStop) {
        Verdict::Accept { change, .. } => assert_eq!(change.state, None, "no State re-sent"),
        v => panic!("{v:?}"),
    }
}

#[test]
fn refusals_follow_the_stated_precedence() {
    let unconfigured = McuView {
        configured: false,
        trajectory: Loaded::None,
        ..view(BenchState::EStopLatched)
    };
    assert_eq!(
        decide(&unconfigured, &HostToMcu::Arm),
        Verdict::Refuse(ErrorCode::EStopLatched)
    );
    let armed = McuView {
        configured: false,
        ..view(BenchState::Armed)
    };
    assert_eq!(
        decide(&armed, &HostToMcu::Arm),
        Verdict::Refuse(ErrorCode::BadState)
    );
    let disarmed = McuView {
        configured: false,
        trajectory: Loaded::None,
        ..view(BenchState::Disarmed)
    };
    assert_eq!(
        decide(&disarmed, &HostToMcu::Arm),
        Verdict::Refuse(ErrorCode::NotConfigured)
    );
    let configured = McuView {
        configured: true,
        trajectory: Loaded::Table { armable: false },
        ..disarmed
    };
    assert_eq!(
        decide(&configured, &HostToMcu::Arm),
        Verdict::Refuse(ErrorCode::NoTrajectory)
    );
    assert_eq!(
        decide(
            &view(BenchState::Running),
            &HostToMcu::Emulator(EmulatorCommand::ResetPlant { seed: 1 })
        ),
        Verdict::Refuse(ErrorCode::BadState)
    );
}

#[test]
fn a_run_starts_at_start_and_ends_with_the_state_that_ends_it() {
    let armed = McuView {
        run_in_progress: false,
        ..view(BenchState::Armed)
    };
    let Verdict::Accept { change, .. } = decide(&armed, &HostToMcu::Start) else {
        panic!()
    };
    assert!(change.run_starts && !change.run_ends);
    let running = change.apply(&armed);
    assert!(running.run_in_progress);
    let Verdict::Accept { change, .. } = decide(&running, &HostToMcu::Stop) else {
        panic!()
    };
    assert!(!change.run_ends, "a controlled stop goes on");
    let stopping = change.apply(&running);
    let end = on_event(&stopping, McuEvent::StopRampDone).expect("applies");
    assert_eq!(
        end,
        Change {
            state: Some(StateChange {
                state: BenchState::Armed,
                reason: Reason::HostStop
            }),
            run_starts: false,
            run_ends: true,
            consumes_trajectory: true,
        }
    );
    assert_eq!(on_event(&stopping, McuEvent::TrajectoryDone), None);
    let fault = on_event(&running, McuEvent::Fault(Reason::AngleLimit)).expect("applies");
    assert_eq!(
        fault.state.map(|s| (s.state, s.reason)),
        Some((BenchState::SafeState, Reason::AngleLimit))
    );
    assert_eq!(
        on_event(
            &view(BenchState::Disarmed),
            McuEvent::Fault(Reason::AngleLimit)
        ),
        None,
        "faults are looked for in Armed, Running and Stopping only"
    );
}
