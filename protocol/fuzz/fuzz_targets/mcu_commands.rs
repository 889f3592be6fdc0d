//! Arbitrary host byte streams through the frame decoder into the MCU's
//! command handling ([`Mcu::handle`]), with control periods in between.
//!
//! Invariants (a violation aborts the fuzzer):
//! * no panic, whatever the bytes;
//! * before a successful handshake nothing is sent but the answer to `Hello`
//!   (and to `EStop`);
//! * once the handshake is done, every command gets exactly one answer
//!   (`Ack`, `Nack`, `ChunkAck` or `HelloReply`) carrying its seq, and a
//!   refused command changes no state;
//! * emulator commands reach the platform, which answers `NotVirtual`;
//! * MCU → host envelopes are numbered 0, 1, 2, … without a gap.
#![no_main]

use ankle_firmware::scripted_board::ScriptedBoard;
use ankle_firmware::wire::{Dispatch, Handshake, Identity, Mcu};
use ankle_protocol::{Envelope, ErrorCode, FrameDecoder, HostToMcu, McuToHost};
use libfuzzer_sys::fuzz_target;

const IDENTITY: Identity = Identity {
    firmware_name: "fuzz",
    firmware_version: "0",
    is_virtual: false,
};

fn is_answer(m: &McuToHost) -> bool {
    matches!(
        m,
        McuToHost::Ack { .. }
            | McuToHost::Nack { .. }
            | McuToHost::ChunkAck { .. }
            | McuToHost::HelloReply(_)
    )
}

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
    for (i, chunk) in data.chunks(9).enumerate() {
        let mut envelopes = Vec::new();
        decoder.push(chunk, |env| envelopes.push(env));
        for env in envelopes {
            let before = mcu.state();
            let handshake = mcu.handshake();
            let is_hello = matches!(env.msg, HostToMcu::Hello { .. });
            let is_estop = matches!(env.msg, HostToMcu::EStop);
            match mcu.handle(env.seq, &env.msg, board.now_us, &mut |e| out.push(e)) {
                Dispatch::Done => {}
                Dispatch::Emulator { seq, .. } => {
                    assert_eq!(seq, env.seq);
                    mcu.answer(seq, Err(ErrorCode::NotVirtual), &mut |e| out.push(e));
                }
            }
            let answers: Vec<&McuToHost> = out.iter().map(|e| &e.msg).filter(|m| is_answer(m)).collect();
            if handshake == Handshake::Pending && !is_hello && !is_estop {
                assert!(out.is_empty(), "answered before the handshake: {out:?}");
            } else {
                assert_eq!(answers.len(), 1, "one answer to {:?}: {out:?}", env.msg);
                match answers[0] {
                    McuToHost::Ack { seq } | McuToHost::ChunkAck { seq, .. } => {
                        assert_eq!(*seq, env.seq)
                    }
                    McuToHost::Nack { seq, .. } => {
                        assert_eq!(*seq, env.seq);
                        assert_eq!(mcu.state(), before, "a refused command changed the state");
                    }
                    McuToHost::HelloReply(_) => assert!(is_hello),
                    _ => unreachable!(),
                }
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
        if mcu.handshake() != Handshake::Done {
            assert!(out.is_empty(), "sent before the handshake");
        }
        check_numbering(&mut out);
        let _ = i;
    }
});
