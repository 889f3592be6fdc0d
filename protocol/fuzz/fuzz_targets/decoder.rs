//! Fuzz the streaming frame decoder of both directions.
//!
//! Invariants checked on every input (a violation aborts the fuzzer):
//! * no panic;
//! * every byte is counted, and every 0x00-terminated non-empty piece is
//!   either a good frame or exactly one counted error;
//! * every frame that decodes re-encodes to a frame that decodes to the same
//!   postcard payload (the decoder never invents a message it cannot send);
//! * the one-shot `decode_frame` agrees with the streaming decoder.
#![no_main]

use ankle_protocol::{
    Envelope, FrameDecoder, HostToMcu, McuToHost, decode_frame, encode_frame_vec,
};
use libfuzzer_sys::fuzz_target;
use serde::{Serialize, de::DeserializeOwned};

fn terminated_pieces(bytes: &[u8]) -> u64 {
    let Some(last_zero) = bytes.iter().rposition(|&b| b == 0) else {
        return 0;
    };
    bytes[..=last_zero]
        .split(|&b| b == 0)
        .filter(|p| !p.is_empty())
        .count() as u64
}

fn check<M: Serialize + DeserializeOwned>(data: &[u8]) {
    let mut decoder = FrameDecoder::<M>::new();
    let mut good: Vec<Envelope<M>> = Vec::new();
    decoder.push(data, |e| good.push(e));
    let c = *decoder.counters();
    assert_eq!(c.bytes, data.len() as u64);
    assert_eq!(
        u64::from(c.frames_ok) + c.frames_bad(),
        terminated_pieces(data)
    );
    assert_eq!(c.frames_ok as usize, good.len());

    for envelope in &good {
        let payload = postcard::to_stdvec(envelope).expect("a decoded message serialises");
        let mut frame = encode_frame_vec(envelope).expect("a decoded message fits a frame");
        let again: Envelope<M> = decode_frame(&mut frame).expect("its frame decodes");
        assert_eq!(postcard::to_stdvec(&again).expect("serialises"), payload);
    }

    // One-shot decoding of the first piece agrees with the streaming decoder.
    if let Some(end) = data.iter().position(|&b| b == 0) {
        let piece = &data[..end];
        if !piece.is_empty() && piece.len() < ankle_protocol::MAX_FRAME_LEN {
            let mut copy = piece.to_vec();
            let one_shot = decode_frame::<M>(&mut copy).ok();
            let streamed = good.first().map(|e| postcard::to_stdvec(e).ok());
            if let Some(e) = one_shot {
                assert_eq!(streamed, Some(postcard::to_stdvec(&e).ok()));
            }
        }
    }
}

fuzz_target!(|data: &[u8]| {
    check::<McuToHost>(data);
    check::<HostToMcu>(data);
});
