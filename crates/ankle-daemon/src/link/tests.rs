//! The session over an in-memory pipe whose buffers are small: a bench that
//! writes without reading (as QEMU's UART does: its writes block while the
//! host does not read, and the firmware reads between control periods)
//! must not stop the link from reading.

use std::time::Duration;

use ankle_protocol::samples::{running_telemetry, truncated_string};
use ankle_protocol::{
    Capabilities, Envelope, HelloReply, HostToMcu, McuDecoder, McuToHost, PROTOCOL_VERSION,
    SCHEMA_FINGERPRINT, SeqCounter, Telemetry, encode_frame,
};
use tokio::io::{AsyncReadExt, AsyncWriteExt, DuplexStream};

use super::*;

/// Bytes each direction of the pipe holds: a few frames.
const PIPE_BYTES: usize = 256;
/// Telemetry the bench writes before it reads anything: far more than the
/// pipe holds, as a PIL firmware's 80 ms of lead at 1 kHz is.
const BURST: u32 = 2_000;

fn hello_reply() -> McuToHost {
    McuToHost::HelloReply(HelloReply {
        protocol_version: PROTOCOL_VERSION,
        schema_fingerprint: SCHEMA_FINGERPRINT,
        firmware_name: truncated_string("pipe-mcu"),
        firmware_version: truncated_string("0"),
        capabilities: Capabilities {
            pmas_per_side_max: 4,
            encoder_counts_per_rev: ankle_protocol::COUNTS_PER_REV,
            control_period_us: 1_000,
            max_telemetry_hz: 1_000,
            max_trajectory_points: 256,
            is_virtual: false,
        },
    })
}

async fn send(mcu: &mut DuplexStream, seq: &mut SeqCounter, msg: McuToHost) {
    let mut buf = [0u8; ankle_protocol::MAX_FRAME_LEN];
    let frame = encode_frame(&seq.envelope(msg), &mut buf).expect("frame");
    mcu.write_all(frame).await.expect("write to the host");
}

/// The bench's side: answer `Hello`, then write [`BURST`] samples with
/// blocking writes before reading again; then answer every heartbeat.
async fn bench(mut mcu: DuplexStream) {
    let mut seq = SeqCounter::new();
    let mut decoder = McuDecoder::new();
    let mut buf = [0u8; 512];
    let mut frames: Vec<Envelope<HostToMcu>> = Vec::new();
    while !frames
        .iter()
        .any(|e| matches!(e.msg, HostToMcu::Hello { .. }))
    {
        let n = mcu.read(&mut buf).await.expect("read Hello");
        decoder.push(&buf[..n], |e| frames.push(e));
    }
    send(&mut mcu, &mut seq, hello_reply()).await;
    // The session has begun once the first heartbeat comes (what follows a
    // `HelloReply` in the handshake's read is not the session's).
    while !frames
        .iter()
        .any(|e| matches!(e.msg, HostToMcu::Heartbeat { .. }))
    {
        let n = mcu.read(&mut buf).await.expect("read a heartbeat");
        decoder.push(&buf[..n], |e| frames.push(e));
    }
    for i in 0..BURST {
        let sample = Telemetry {
            mcu_time_us: u64::from(i) * 1_000,
            sample_seq: i,
            ..running_telemetry()
        };
        send(&mut mcu, &mut seq, McuToHost::Telemetry(sample)).await;
    }
    loop {
        let Ok(n) = mcu.read(&mut buf).await else {
            return;
        };
        if n == 0 {
            return;
        }
        let mut heartbeats = Vec::new();
        decoder.push(&buf[..n], |e| {
            if matches!(e.msg, HostToMcu::Heartbeat { .. }) {
                heartbeats.push(e.seq);
            }
        });
        for s in heartbeats {
            send(&mut mcu, &mut seq, McuToHost::Ack { seq: s }).await;
        }
    }
}

#[tokio::test]
async fn a_bench_writing_without_reading_does_not_stop_the_reading() {
    let (host, mcu) = tokio::io::duplex(PIPE_BYTES);
    let (events_tx, mut events) = mpsc::channel(16_384);
    let (_commands_tx, commands) = mpsc::channel(1);
    let (health, _reader) = HealthWriter::new("pipe".into());
    let mut task = LinkTask {
        target: LinkTarget::Tcp("pipe".into()),
        events: events_tx,
        commands,
        health,
        tracked: TrackedState::default(),
    };
    tokio::spawn(bench(mcu));
    tokio::spawn(async move { task.session(host).await });
    let mut samples = 0;
    let received = tokio::time::timeout(Duration::from_secs(10), async {
        while samples < BURST {
            match events.recv().await {
                Some(LinkEvent::Message(McuToHost::Telemetry(_), _)) => samples += 1,
                Some(LinkEvent::Disconnected(why)) => panic!("session ended: {why}"),
                Some(_) => {}
                None => panic!("the link task ended"),
            }
        }
    })
    .await;
    assert!(
        received.is_ok(),
        "{samples} of {BURST} samples: the link stopped reading while its heartbeat \
         waited for a bench that writes before it reads"
    );
}

/// The host follows the state the MCU tells it: after a run the MCU is
/// `Armed` (`State(Armed, TrajectoryDone)`), where the table refuses
/// `Configure` — the client refuses it before sending; after the `Stop`'s
/// `Ack` the table's transition makes it `Disarmed`, where it is sent.
#[test]
fn the_tracked_state_follows_the_mcu_and_forbids_what_the_table_refuses() {
    use ankle_protocol::{BenchState, CommandKind, ErrorCode, StateChange, StateFlags};
    let t = TrackedState::default();
    assert_eq!(t.get(), None);
    assert_eq!(
        t.forbids(CommandKind::Configure),
        None,
        "unknown: nothing refused"
    );
    t.follow(&McuToHost::Telemetry(Telemetry {
        flags: StateFlags::ARMED | StateFlags::RUNNING,
        ..Telemetry::default()
    }));
    assert_eq!(t.get(), Some(BenchState::Running));
    t.follow(&McuToHost::State(StateChange {
        state: BenchState::Armed,
        reason: ankle_protocol::Reason::TrajectoryDone,
    }));
    assert_eq!(
        t.forbids(CommandKind::Configure),
        Some((BenchState::Armed, ErrorCode::BadState))
    );
    assert_eq!(t.forbids(CommandKind::Stop), None);
    t.answered(CommandKind::Stop, Ok(()));
    assert_eq!(t.get(), Some(BenchState::Disarmed));
    assert_eq!(t.forbids(CommandKind::Configure), None);
    // Armed-but-not-running flags keep a known Armed/Stopping, else unknown.
    assert_eq!(
        tracked::from_flags(Some(BenchState::Stopping), StateFlags::ARMED),
        Some(BenchState::Stopping)
    );
    assert_eq!(
        tracked::from_flags(Some(BenchState::Disarmed), StateFlags::ARMED),
        None
    );
    // A refusal the table did not predict makes the state unknown.
    t.answered(CommandKind::Configure, Err(ErrorCode::BadState));
    assert_eq!(t.get(), None);
    t.answered(CommandKind::EStop, Ok(()));
    assert_eq!(t.get(), Some(BenchState::EStopLatched));
}
