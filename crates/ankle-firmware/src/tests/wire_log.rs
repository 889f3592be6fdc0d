//! `wire::Mcu`'s `Log` lines: [`Mcu::log`] only after the handshake, and a
//! platform's end-of-run line ([`Outbox::end_of_run_log`]) filed right
//! before `RunFinished`.

use super::*;

use ankle_protocol::{self as proto, Envelope, HostToMcu, LogLevel, McuToHost, Trajectory};

use crate::scripted_board::ScriptedBoard;
use crate::wire::{Identity, Mcu, Outbox};

const IDENTITY: Identity = Identity {
    firmware_name: "test",
    firmware_version: "0",
    is_virtual: true,
};

/// What the MCU sent; `end_line` is offered at the end of a run.
#[derive(Default)]
struct Sent {
    msgs: Vec<McuToHost>,
    end_line: Option<&'static str>,
}

impl Outbox for Sent {
    fn send(&mut self, envelope: Envelope<McuToHost>) {
        self.msgs.push(envelope.msg);
    }

    fn end_of_run_log(&mut self) -> Option<heapless::String<{ proto::LOG_TEXT_LEN }>> {
        self.end_line.map(proto::samples::truncated_string)
    }
}

#[test]
fn log_lines_go_out_after_the_handshake_only() {
    let mut mcu = Mcu::new(IDENTITY);
    let mut out = Sent::default();
    mcu.log(LogLevel::Info, "too early", &mut out);
    assert!(out.msgs.is_empty(), "{:?}", out.msgs);
    mcu.handle(0, &HostToMcu::hello(), 0, &mut out);
    mcu.log(LogLevel::Warn, "hello", &mut out);
    assert!(
        matches!(out.msgs.last(), Some(McuToHost::Log { level: LogLevel::Warn, text }) if text == "hello"),
        "{:?}",
        out.msgs
    );
}

#[test]
fn the_end_of_run_line_comes_right_before_run_finished() {
    let mut mcu = Mcu::new(IDENTITY);
    let mut out = Sent {
        end_line: Some("run cost"),
        ..Sent::default()
    };
    let mut board = ScriptedBoard::new();
    let commands = [
        HostToMcu::hello(),
        HostToMcu::Configure(proto::samples::paper_experiment_configure(4)),
        HostToMcu::SetTrajectory(Trajectory::Sine {
            amplitude_deg: 5.0,
            omega_rad_s: 1.0,
            offset_deg: 0.0,
            duration_s: 0.05,
        }),
        HostToMcu::Arm,
        HostToMcu::Start,
    ];
    for (seq, command) in (0u32..).zip(&commands) {
        mcu.handle(seq, command, board.now_us, &mut out);
    }
    assert!(mcu.run_in_progress(), "{:?}", out.msgs);
    for _ in 0..200 {
        board.now_us += 1_000;
        mcu.step(&mut board, &mut out);
        if !mcu.run_in_progress() {
            break;
        }
    }
    let line = out.msgs.iter().position(
        |m| matches!(m, McuToHost::Log { level: LogLevel::Info, text } if text == "run cost"),
    );
    let end = out
        .msgs
        .iter()
        .position(|m| matches!(m, McuToHost::RunFinished { .. }));
    assert!(
        matches!((line, end), (Some(l), Some(e)) if l + 1 == e),
        "{:?}",
        &out.msgs[out.msgs.len().saturating_sub(4)..]
    );
}
