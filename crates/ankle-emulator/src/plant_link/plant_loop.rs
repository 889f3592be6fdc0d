//! The plant's loop: the firmware's requests answered, one reply each, with
//! the host's bytes that fit; the `link_stats` and `run_finished` events.

use std::fs::File;
use std::io::{ErrorKind, Read, Write};
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use ankle_protocol::plant_link::{
    HOST_BYTES_PER_REPLY, McuToPlant, Pacing, PlantToMcu, RunReport, TraceEvent,
};
use ankle_protocol::{FrameDecoder, MAX_FRAME_LEN, SeqCounter, encode_frame};
use anyhow::Context;
use serde_json::{Value, json};

use super::bench_link::BridgeCounters;
use super::doorbell::Doorbell;
use super::inbox::HostInbox;
use super::qemu::{QemuSlot, qemu_exited};
use super::{MAX_HOLD, Station, event};
use crate::serve::pacing::{Pace, Pacer, Speed};

/// The plant's end of the plant link.
pub(super) struct PlantFiles {
    pub(super) requests: File,
    pub(super) replies: File,
    pub(super) doorbell: Arc<Doorbell>,
    pub(super) inbox: Arc<HostInbox>,
}

/// What the plant loop knows about the firmware's clock and its host.
#[derive(Debug, Default)]
struct McuView {
    /// Bench time of the MCU's last boot (MCU clock = bench time − this).
    epoch_bench_us: u64,
    /// Whether the plant paces by the host's acknowledgements at the moment.
    host_pacing: Option<bool>,
    /// The report of the run that is ending (between `RunEnded` and the
    /// `RunFinished` trace).
    last_report: Option<(RunReport, u32)>,
    /// Counters since the last `link_stats` event.
    stats: LoopStats,
}

/// What the plant loop did since the last `link_stats` event (one a second
/// of wall time): the evidence of where a slow or stalled PIL run waits.
#[derive(Debug, Default, Clone, Copy)]
struct LoopStats {
    /// Requests from the firmware.
    requests: u64,
    /// `Sense` answered with the readings.
    sensors: u64,
    /// `Sense` answered `Wait` (the pacing held the period).
    waits: u64,
    /// Wall time the pacing held periods (the doorbell's delays after `Wait`), µs.
    hold_us: u64,
    /// Wall time between a reply and the firmware's next request, µs
    /// (the firmware's turnaround: QEMU, its step, the host frames
    /// and, after a `Wait`, the doorbell).
    turnaround_us: u64,
    /// Longest such turnaround, µs.
    turnaround_max_us: u64,
    /// Largest lead of the MCU clock over the host's acknowledgement seen in a `Sense`, µs.
    ack_lead_max_us: u64,
}

/// Answer the firmware's requests until QEMU exits.
pub(super) fn serve_plant(
    link: PlantFiles,
    mut station: Station,
    speed: Speed,
    qemu: &QemuSlot,
    bridges: &[Arc<BridgeCounters>; 2],
) -> anyhow::Result<()> {
    let PlantFiles {
        mut requests,
        mut replies,
        doorbell,
        inbox,
    } = link;
    let mut reader = RequestReader::default();
    let mut seq = SeqCounter::new();
    let mut pacer = Pacer::new(speed, 0, Instant::now());
    let mut view = McuView::default();
    let mut buf = [0u8; 512];
    // The replies to the requests of one read, written at once (the
    // firmware sends a posted `Actuate` and the next `Sense` together).
    let mut out = Vec::with_capacity(2 * (MAX_FRAME_LEN + 2) + HOST_BYTES_PER_REPLY);
    let mut frame = [0u8; MAX_FRAME_LEN];
    let mut replied: Option<Instant> = None;
    let mut stats_at = Instant::now();
    loop {
        if stats_at.elapsed() >= STATS_EVERY {
            stats_event(&mut view, station.bench_time_us(), bridges);
            stats_at = Instant::now();
        }
        let n = match requests.read(&mut buf) {
            // No writer: QEMU has exited (or the firmware, reset, has not
            // opened the FIFO again yet).
            Ok(0) => {
                if qemu_exited(qemu) {
                    return Ok(());
                }
                std::thread::sleep(Duration::from_millis(1));
                continue;
            }
            Ok(n) => n,
            Err(e) if e.kind() == ErrorKind::Interrupted => continue,
            Err(e) => return Err(e).context("reading the plant link"),
        };
        inbox.firmware_awake();
        out.clear();
        let mut ring = None;
        for &byte in &buf[..n] {
            let Some((room, msg)) = reader.feed(byte) else {
                continue;
            };
            if let Some(at) = replied.take() {
                let us = at.elapsed().as_micros() as u64;
                view.stats.turnaround_us += us;
                view.stats.turnaround_max_us = view.stats.turnaround_max_us.max(us);
            }
            view.stats.requests += 1;
            let (reply, wait_until) = handle(&mut station, &mut pacer, &mut view, &msg);
            out.extend_from_slice(
                encode_frame(&seq.envelope(reply), &mut frame)
                    .context("encoding a plant-link reply")?,
            );
            let count_at = out.len();
            out.extend_from_slice(&[0, 0]);
            let room = usize::from(room).min(HOST_BYTES_PER_REPLY);
            let left = inbox.take(room, wait_until.is_some(), &mut out);
            let host_bytes = (out.len() - count_at - 2) as u16;
            out[count_at..count_at + 2].copy_from_slice(&host_bytes.to_le_bytes());
            // More of the host's bytes than the firmware had room for: at once.
            ring = wait_until.map(|at| if left { Instant::now() } else { at });
        }
        if out.is_empty() {
            continue;
        }
        if let Err(e) = replies.write_all(&out) {
            if qemu_exited(qemu) {
                return Ok(());
            }
            return Err(e).context("writing the plant link");
        }
        if let Some(at) = ring {
            doorbell.ring_at(at);
        }
        replied = Some(Instant::now());
    }
}

/// The requests FIFO's records: `room: u16 LE` (what the firmware can take
/// of the host's bytes), then the COBS frame.
#[derive(Default)]
struct RequestReader {
    room: [u8; 2],
    /// Bytes of `room` read for the record in progress.
    got: usize,
    decoder: FrameDecoder<McuToPlant>,
}

impl RequestReader {
    /// The next byte; a complete record's room and request.
    fn feed(&mut self, byte: u8) -> Option<(u16, McuToPlant)> {
        if self.got < 2 {
            self.room[self.got] = byte;
            self.got += 1;
            return None;
        }
        match self.decoder.feed(byte)? {
            Ok(envelope) => {
                self.got = 0;
                Some((u16::from_le_bytes(self.room), envelope.msg))
            }
            // A damaged frame (never on a FIFO): the next record starts after it.
            Err(_) => {
                self.got = 0;
                None
            }
        }
    }
}

/// How often the `link_stats` event is written (wall time).
const STATS_EVERY: Duration = Duration::from_secs(1);

/// The `link_stats` event: the plant loop's and the bench-link bridge's counters
/// since the last one.
fn stats_event(view: &mut McuView, bench_time_us: u64, bridges: &[Arc<BridgeCounters>; 2]) {
    let s = std::mem::take(&mut view.stats);
    let take = |c: &BridgeCounters| {
        json!({
            "bytes": c.bytes.swap(0, Ordering::Relaxed),
            "blocked_us": c.blocked_us.swap(0, Ordering::Relaxed),
        })
    };
    event(json!({
        "event": "link_stats", "bench_time_us": bench_time_us,
        "requests": s.requests, "sensors": s.sensors, "waits": s.waits,
        "hold_us": s.hold_us, "turnaround_us": s.turnaround_us,
        "turnaround_max_us": s.turnaround_max_us, "ack_lead_max_us": s.ack_lead_max_us,
        "to_host": take(&bridges[0]), "to_mcu": take(&bridges[1]),
    }));
}

/// One request → its one reply, and when a `Wait` is to end (the doorbell).
fn handle(
    station: &mut Station,
    pacer: &mut Pacer,
    view: &mut McuView,
    msg: &McuToPlant,
) -> (PlantToMcu, Option<Instant>) {
    let reply = match msg {
        McuToPlant::Boot { fingerprint } => match station.boot(*fingerprint) {
            Ok((bench_time_us, previous_boots)) => {
                view.epoch_bench_us = bench_time_us;
                event(json!({
                    "event": "booted", "bench_time_us": bench_time_us,
                    "previous_boots": previous_boots,
                }));
                PlantToMcu::Booted {
                    bench_time_us,
                    previous_boots,
                }
            }
            Err(code) => {
                event(json!({"event": "boot_refused", "code": format!("{code:?}")}));
                PlantToMcu::Refused { code }
            }
        },
        McuToPlant::Sense(pacing) => return sense(station, pacer, view, pacing),
        McuToPlant::Actuate(a) => PlantToMcu::Advanced {
            bench_time_us: station.actuate(a),
        },
        McuToPlant::RunStarted => {
            station.run_started();
            PlantToMcu::Done
        }
        McuToPlant::RunEnded { stack_peak_bytes } => {
            let report = station.run_ended();
            view.last_report = Some((report, *stack_peak_bytes));
            PlantToMcu::Report(report)
        }
        McuToPlant::Trace {
            event: trace,
            mcu_time_us,
            last_heartbeat_mcu_time_us,
        } => {
            let bench = |mcu: u64| view.epoch_bench_us + mcu;
            let mut e = match trace {
                TraceEvent::State(s) => json!({
                    "event": "state", "state": format!("{:?}", s.state),
                    "reason": format!("{:?}", s.reason),
                }),
                TraceEvent::Fault(f) => json!({
                    "event": "fault", "reason": format!("{:?}", f.reason), "detail": f.detail,
                }),
                TraceEvent::RunFinished { samples, reason } => {
                    run_finished_event(*samples, *reason, view.last_report.take())
                }
            };
            e["bench_time_us"] = json!(bench(*mcu_time_us));
            e["mcu_time_us"] = json!(mcu_time_us);
            e["last_heartbeat_bench_us"] = json!(bench(*last_heartbeat_mcu_time_us));
            event(e);
            PlantToMcu::Done
        }
        McuToPlant::Emulator(cmd) => match station.emulator(cmd) {
            Ok(()) => PlantToMcu::Done,
            Err(code) => PlantToMcu::Refused { code },
        },
    };
    (reply, None)
}

/// `Sense`: the readings if the pacing lets the period start now, else
/// `Wait` and when to ring the doorbell (when it may start, [`MAX_HOLD`] at
/// the latest). Never held: the firmware waits for its reply inside a
/// semihosting call, which holds QEMU's big lock (see `firmware/pil/src/plant.rs`).
fn sense(
    station: &mut Station,
    pacer: &mut Pacer,
    view: &mut McuView,
    pacing: &Pacing,
) -> (PlantToMcu, Option<Instant>) {
    let now = Instant::now();
    pacer.on_ack(pacing.host_ack_mcu_time_us, now);
    view.stats.ack_lead_max_us = view.stats.ack_lead_max_us.max(
        pacing
            .mcu_time_us
            .saturating_sub(pacing.host_ack_mcu_time_us),
    );
    let pace = pacer.next(
        now,
        station.bench_time_us(),
        pacing.mcu_time_us,
        u64::from(pacing.period_us),
        pacing.run_in_progress,
    );
    let host_pacing = pacer.host_pacing();
    if view.host_pacing != Some(host_pacing) {
        view.host_pacing = Some(host_pacing);
        event(json!({
            "event": "pacing", "mode": if host_pacing { "host" } else { "wall" },
            "bench_time_us": station.bench_time_us(),
        }));
    }
    match pace {
        Pace::Step { .. } => {
            view.stats.sensors += 1;
            (PlantToMcu::Sensors(station.sense()), None)
        }
        Pace::Wait(d) => {
            let hold = d.min(MAX_HOLD);
            view.stats.waits += 1;
            view.stats.hold_us += hold.as_micros() as u64;
            (PlantToMcu::Wait, Some(now + hold))
        }
    }
}

/// The `run_finished` event: the firmware's end of run with the plant's
/// figures and the firmware's instructions per control step.
fn run_finished_event(
    samples: u32,
    reason: ankle_protocol::Reason,
    report: Option<(RunReport, u32)>,
) -> Value {
    let cost = |c: &ankle_protocol::plant_link::StepCost| json!({"periods": c.periods, "median": c.median, "p99": c.p99, "max": c.max});
    let mut e = json!({
        "event": "run_finished",
        "samples": samples,
        "reason": format!("{reason:?}"),
    });
    if let Some((r, stack_peak_bytes)) = report {
        e["firmware_stack_peak_bytes"] = json!(stack_peak_bytes);
        e["air_used_mg"] = json!(r.plant.air_used_mg);
        e["valve_switchings"] = json!(r.plant.valve_switchings);
        e["instructions_per_step"] = json!({
            "control": cost(&r.control),
            "recruitment": cost(&r.recruitment),
        });
    }
    e
}
