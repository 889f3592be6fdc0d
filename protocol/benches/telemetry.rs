//! Telemetry frame: bytes on the wire, encode + decode time, and the same
//! sample as serde_json, in one run.
//!
//! `cargo bench -p ankle-protocol --bench telemetry`
//!
//! First prints a summary table (medians over 51 batches measured with
//! `Instant`, so the ratio can be printed), then runs the criterion benches
//! (criterion prints its own median estimates).

use std::hint::black_box;
use std::time::Instant;

use ankle_protocol::samples::{WORST_CASE_SEQ, running_telemetry, worst_case_telemetry};
use ankle_protocol::{Envelope, HostDecoder, MAX_FRAME_LEN, McuToHost, decode_frame, encode_frame};
use criterion::{Criterion, criterion_group};

fn envelope(worst: bool) -> Envelope<McuToHost> {
    let (seq, t) = if worst {
        (WORST_CASE_SEQ, worst_case_telemetry())
    } else {
        (4_099, running_telemetry())
    };
    Envelope {
        seq,
        msg: McuToHost::Telemetry(t),
    }
}

/// Encode a frame and read it back through the streaming decoder.
fn postcard_round_trip(env: &Envelope<McuToHost>, decoder: &mut HostDecoder) -> u32 {
    let mut buf = [0u8; MAX_FRAME_LEN];
    let Ok(frame) = encode_frame(env, &mut buf) else {
        return 0;
    };
    let mut sample_seq = 0;
    decoder.push(frame, |e| {
        if let McuToHost::Telemetry(t) = e.msg {
            sample_seq = t.sample_seq;
        }
    });
    sample_seq
}

/// The same envelope as JSON text and back (no framing, no CRC).
fn json_round_trip(env: &Envelope<McuToHost>) -> u32 {
    let Ok(text) = serde_json::to_vec(env) else {
        return 0;
    };
    match serde_json::from_slice::<Envelope<McuToHost>>(&text) {
        Ok(Envelope {
            msg: McuToHost::Telemetry(t),
            ..
        }) => t.sample_seq,
        _ => 0,
    }
}

/// Median nanoseconds per call of `f` over 51 batches of `iters` calls.
fn median_ns(iters: u32, mut f: impl FnMut() -> u32) -> f64 {
    let mut per_call: Vec<f64> = (0..51)
        .map(|_| {
            let start = Instant::now();
            for _ in 0..iters {
                black_box(f());
            }
            start.elapsed().as_nanos() as f64 / f64::from(iters)
        })
        .collect();
    per_call.sort_by(f64::total_cmp);
    per_call[per_call.len() / 2]
}

fn summary() {
    println!("telemetry frame summary (median of 51 batches):");
    println!(
        "{:<12} {:>11} {:>10} {:>14} {:>12} {:>11} {:>10}",
        "sample", "wire bytes", "json bytes", "size ratio", "postcard ns", "json ns", "time ratio"
    );
    for (name, worst) in [("running", false), ("worst-case", true)] {
        let env = envelope(worst);
        let mut buf = [0u8; MAX_FRAME_LEN];
        let wire = encode_frame(&env, &mut buf).map(|f| f.len()).unwrap_or(0);
        let json = serde_json::to_vec(&env).map(|v| v.len()).unwrap_or(0);
        let mut decoder = HostDecoder::new();
        let pc = median_ns(20_000, || {
            postcard_round_trip(black_box(&env), &mut decoder)
        });
        let js = median_ns(2_000, || json_round_trip(black_box(&env)));
        println!(
            "{name:<12} {wire:>11} {json:>10} {:>13.2}x {pc:>12.0} {js:>11.0} {:>9.1}x",
            json as f64 / wire as f64,
            js / pc
        );
        let c = decoder.counters();
        assert_eq!(c.frames_bad(), 0, "bench frames must all decode");
    }
    println!();
}

fn benches(c: &mut Criterion) {
    let env = envelope(false);
    let mut decoder = HostDecoder::new();
    c.bench_function("telemetry/postcard_encode_decode", |b| {
        b.iter(|| postcard_round_trip(black_box(&env), &mut decoder))
    });
    c.bench_function("telemetry/postcard_encode", |b| {
        let mut buf = [0u8; MAX_FRAME_LEN];
        b.iter(|| encode_frame(black_box(&env), &mut buf).map(|f| f.len()))
    });
    let mut buf = [0u8; MAX_FRAME_LEN];
    let frame = encode_frame(&env, &mut buf)
        .map(|f| f.to_vec())
        .unwrap_or_default();
    c.bench_function("telemetry/postcard_decode", |b| {
        b.iter(|| {
            let mut copy = [0u8; MAX_FRAME_LEN];
            copy[..frame.len()].copy_from_slice(&frame);
            decode_frame::<McuToHost>(black_box(&mut copy[..frame.len()])).map(|e| e.seq)
        })
    });
    c.bench_function("telemetry/json_encode_decode", |b| {
        b.iter(|| json_round_trip(black_box(&env)))
    });
}

criterion_group!(telemetry, benches);

fn main() {
    summary();
    telemetry();
    Criterion::default().configure_from_args().final_summary();
}
