//! Arbitrary host byte streams through the frame decoder into the firmware's
//! command handling ([`Mcu::handle`]), with control periods in between, held
//! to the protocol's one state function.
//!
//! Invariants (a violation aborts the fuzzer):
//! * no panic, whatever the bytes;
//! * every command's step is what `ankle_protocol::contract::decide`
//!   decides, message for message (`conformance::check_command`): nothing
//!   answered before the handshake but `Hello` and `EStop`, the one answer
//!   with its seq, the contract's `State` and run end, the contract's next
//!   state; a refused command changes nothing;
//! * emulator commands reach the platform, which answers `NotVirtual`;
//! * before the handshake nothing is sent in a control period; after a
//!   refused one, no telemetry;
//! * MCU → host envelopes are numbered 0, 1, 2, … without a gap.
#![no_main]

use ankle_firmware::scripted_board::ScriptedBoard;
use ankle_firmware::wire::{Dispatch, Handshake, Identity, Mcu};
use ankle_protocol::conformance::check_command;
use ankle_protocol::{Envelope, ErrorCode, FrameDecoder, HostToMcu, McuToHost};
use libfuzzer_sys::fuzz_target;

const IDENTITY: Identity = Identity {
    firmware_name: "fuzz",
    firmware_version: "0",
    is_virtual: false,
};

fuzz_target!(|data: &[u8]| {
    let mut decoder = FrameDecoder::<HostToMcu>::new();
    let mut mcu = Mcu::new(IDENTITY);
    let mut board = ScriptedBoard::new();
    let mut next_seq = 0u32;
    let mut out: Vec<Envelope<McuToHost>> = Vec::new();
    let mut check_numbering = |out: &mut Vec<Envelope<McuToHost>>| {
        for e in out.drain(..) {
            assert_eq!(e.seq, next_seq, "envelope numbering");
            next_seq = next_seq.wrapping_add(1);
        }
    };
    for chunk in data.chunks(9) {
        let mut envelopes = Vec::new();
        decoder.push(chunk, |env| envelopes.push(env));
        for env in envelopes {
            let before = mcu.view();
            match mcu.handle(env.seq, &env.msg, board.now_us, &mut |e| out.push(e)) {
                Dispatch::Done => {}
                Dispatch::Emulator { seq, .. } => {
                    assert_eq!(seq, env.seq);
                    mcu.answer(seq, Err(ErrorCode::NotVirtual), &mut |e| out.push(e));
                }
            }
            let sent: Vec<McuToHost> = out.iter().map(|e| e.msg.clone()).collect();
            if let Err(m) = check_command(&before, env.seq, &env.msg, &sent, &mcu.view()) {
                panic!("{:?} in {before:?}: {m}; sent {sent:?}", env.msg.kind());
            }
            check_numbering(&mut out);
        }
        // A control period with sensor readings taken from the input.
        board.now_us += 1_000;
        board.counts = i32::from(chunk[0]) - 128;
        board.force_n = f32::from(chunk.get(1).copied().unwrap_or(0)) - 128.0;
        board.pressure_a_mpa = f32::from(chunk.get(2).copied().unwrap_or(0)) / 500.0;
        board.pressure_b_mpa = f32::from(chunk.get(3).copied().unwrap_or(0)) / 500.0;
        mcu.step(&mut board, &mut |e| out.push(e));
        match mcu.handshake() {
            Handshake::Pending => assert!(out.is_empty(), "sent before the handshake"),
            // After a refused Hello: the events of a run still in progress
            // (faults, its end), never telemetry.
            Handshake::Refused => assert!(
                !out.iter().any(|e| matches!(e.msg, McuToHost::Telemetry(_))),
                "telemetry after a refused Hello"
            ),
            Handshake::Done => {}
        }
        check_numbering(&mut out);
    }
});
