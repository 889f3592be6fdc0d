//! `ankle-emulator plant`: the processor-in-the-loop bench — the PIL
//! firmware (`firmware/pil`, compiled for the Cortex-M3) under QEMU's
//! `lm3s6965evb`, and the `ankle-model` plant here, in lockstep.
//!
//! This process creates a pseudo-terminal for the plant link and starts
//! `qemu-system-arm` with UART0 on a pseudo-terminal of QEMU's (the bench
//! link: the host protocol, to the daemon) and UART1 on ours (the plant
//! link, `ankle_protocol::plant_link`). `--link PATH` symlinks UART0's
//! terminal, so `ankle-daemon --serial PATH` (or `--emulate-pil`, which
//! starts this command) talks to the compiled firmware as it would to the
//! STM32F103 board. The plant answers the firmware's requests
//! ([`Station`]) and paces bench time like `serve --speed max` (during a run
//! within 80 ms of the host's acknowledgement, otherwise the wall clock).
//!
//! Events go to stderr as JSON lines like `serve`'s: `serving`, `booted`,
//! `pacing`, `state`, `fault` (each with `bench_time_us`, `mcu_time_us` and
//! `last_heartbeat_bench_us`), `run_finished` (with the firmware's
//! instructions per control step: median / p99 / max), `firmware` (a line of
//! QEMU's output) and `qemu_exited`.

pub mod cost;
pub mod station;

use std::io::{BufRead, BufReader, ErrorKind, Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use ankle_profile::BenchProfile;
use ankle_protocol::plant_link::{McuToPlant, Pacing, PlantToMcu, RunReport, TraceEvent};
use ankle_protocol::{FrameDecoder, MAX_FRAME_LEN, SeqCounter, encode_frame};
use anyhow::{Context, bail};
use clap::Args;
use serde_json::{Value, json};
use serialport::{SerialPort, TTYPort};

use crate::offline::plant_params;
use crate::serve::SpeedArg;
use crate::serve::pacing::{Pace, Pacer, Speed};
pub use station::Station;

/// Longest a `Sense` is held before the plant answers `Wait` (the firmware
/// then handles the host's frames and asks again).
pub const MAX_HOLD: Duration = Duration::from_millis(1);

/// Options of `ankle-emulator plant`.
#[derive(Debug, Clone, Args)]
pub struct PlantArgs {
    /// Symlink to create to the bench link (the firmware's UART0 terminal).
    #[arg(long, value_name = "PATH")]
    pub link: Option<PathBuf>,
    /// The PIL firmware ELF (default: firmware/target/thumbv7m-none-eabi/release/ankle-pil
    /// of this checkout, built by scripts/cross-build.sh).
    #[arg(long, value_name = "ELF")]
    pub firmware: Option<PathBuf>,
    /// The QEMU binary.
    #[arg(long, value_name = "PATH", default_value = "qemu-system-arm")]
    pub qemu: PathBuf,
    /// Pace of bench time (`max`: as fast as the host acknowledges).
    #[arg(long, value_enum, default_value_t = SpeedArg::Realtime)]
    pub speed: SpeedArg,
    /// Bench profile whose plant is emulated.
    #[arg(long, value_name = "PATH")]
    pub profile: Option<PathBuf>,
    /// Seed of the plant noise at start.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Exit (and stop QEMU) when the parent process dies.
    #[arg(long)]
    pub exit_with_parent: bool,
}

/// The checkout's file `rel`, found from the working directory or from this crate.
fn checkout_file(rel: &str) -> PathBuf {
    let local = Path::new(rel);
    if local.exists() {
        return local.to_owned();
    }
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

/// The QEMU child, killed when this process ends (normally, or because its
/// parent died).
type QemuSlot = Arc<Mutex<Option<Child>>>;

fn kill_qemu(slot: &QemuSlot) {
    if let Ok(mut guard) = slot.lock()
        && let Some(child) = guard.as_mut()
    {
        let _ = child.kill();
        let _ = child.wait();
    }
}

fn event(value: Value) {
    let mut err = std::io::stderr().lock();
    let _ = writeln!(err, "{value}");
}

/// Run `plant` until QEMU exits or the process is stopped.
pub fn run(args: &PlantArgs) -> anyhow::Result<()> {
    let profile_path = args
        .profile
        .clone()
        .unwrap_or_else(|| checkout_file("bench-configs/multi-pma-4.toml"));
    let profile = BenchProfile::load(&profile_path)
        .with_context(|| format!("loading {}", profile_path.display()))?;
    let firmware = args
        .firmware
        .clone()
        .unwrap_or_else(|| checkout_file("firmware/target/thumbv7m-none-eabi/release/ankle-pil"));
    if !firmware.is_file() {
        bail!(
            "no PIL firmware at {} (build it with scripts/cross-build.sh)",
            firmware.display()
        );
    }
    let station = Station::new(plant_params(&profile), args.seed)?;

    let (master, slave) = TTYPort::pair().context("creating the plant link's pseudo-terminal")?;
    let plant_tty = slave
        .name()
        .ok_or_else(|| anyhow::anyhow!("the new pseudo-terminal has no name"))?;
    // UART0: QEMU opens the slave of one pseudo-terminal, the host the
    // slave of another; this process copies bytes between their masters
    // (both slaves stay open here, so the host may close and reopen its side
    // as it would a serial device, which QEMU's own `pty` backend does not take).
    let (uart0_master, uart0_slave) =
        TTYPort::pair().context("creating UART0's pseudo-terminal")?;
    let uart0_tty = uart0_slave
        .name()
        .ok_or_else(|| anyhow::anyhow!("the new pseudo-terminal has no name"))?;
    let (host_master, host_slave) = TTYPort::pair().context("creating the bench link")?;
    let bench_tty = host_slave
        .name()
        .ok_or_else(|| anyhow::anyhow!("the new pseudo-terminal has no name"))?;
    let to_host = Arc::new(BridgeCounters::default());
    let to_mcu = Arc::new(BridgeCounters::default());
    bridge(
        uart0_master.try_clone_native()?,
        host_master.try_clone_native()?,
        to_host.clone(),
    )?;
    bridge(host_master, uart0_master, to_mcu.clone())?;
    let qemu = Arc::new(Mutex::new(None));
    start_qemu(args, &firmware, &uart0_tty, &plant_tty, &qemu)?;
    if let Some(link) = &args.link {
        make_symlink(Path::new(&bench_tty), link)?;
    }
    println!("{bench_tty}");
    std::io::stdout().flush()?;
    event(json!({
        "event": "serving", "link": bench_tty, "plant_link": plant_tty,
        "firmware": firmware.display().to_string(), "profile": profile.name(),
    }));
    if args.exit_with_parent {
        let parent = std::os::unix::process::parent_id();
        let qemu = qemu.clone();
        std::thread::spawn(move || {
            loop {
                std::thread::sleep(Duration::from_millis(100));
                if std::os::unix::process::parent_id() != parent {
                    kill_qemu(&qemu);
                    std::process::exit(0);
                }
            }
        });
    }
    let speed = match args.speed {
        SpeedArg::Realtime => Speed::Realtime,
        SpeedArg::Max => Speed::Max,
    };
    let bridges = [to_host, to_mcu];
    let result = serve_plant(master, station, speed, &qemu, &bridges);
    kill_qemu(&qemu);
    drop((slave, uart0_slave, host_slave));
    result
}

/// What one direction of the UART0 bridge did (for the `link_stats` event).
#[derive(Debug, Default)]
struct BridgeCounters {
    /// Bytes copied.
    bytes: AtomicU64,
    /// Time spent waiting for the receiving terminal to take bytes, µs.
    blocked_us: AtomicU64,
}

/// Copy every byte from `from` to `to` on a thread of its own.
fn bridge(mut from: TTYPort, mut to: TTYPort, counters: Arc<BridgeCounters>) -> anyhow::Result<()> {
    from.set_timeout(Duration::from_millis(100))?;
    to.set_timeout(Duration::from_millis(100))?;
    std::thread::spawn(move || {
        let mut buf = [0u8; 512];
        loop {
            match from.read(&mut buf) {
                Ok(0) => {}
                Ok(n) => {
                    // A full terminal buffer (a slow reader) times the write
                    // out: wait and go on, never drop or give up.
                    let mut rest = &buf[..n];
                    let started = Instant::now();
                    while !rest.is_empty() {
                        match to.write(rest) {
                            Ok(k) => {
                                counters.bytes.fetch_add(k as u64, Ordering::Relaxed);
                                rest = &rest[k..];
                            }
                            Err(e)
                                if matches!(
                                    e.kind(),
                                    ErrorKind::TimedOut
                                        | ErrorKind::WouldBlock
                                        | ErrorKind::Interrupted
                                ) => {}
                            Err(_) => return,
                        }
                    }
                    let waited = started.elapsed().as_micros() as u64;
                    if waited > 1_000 {
                        counters.blocked_us.fetch_add(waited, Ordering::Relaxed);
                    }
                }
                Err(e)
                    if matches!(
                        e.kind(),
                        ErrorKind::TimedOut | ErrorKind::WouldBlock | ErrorKind::Interrupted
                    ) => {}
                Err(_) => std::thread::sleep(Duration::from_millis(10)),
            }
        }
    });
    Ok(())
}

/// Start QEMU with UART0 on `uart0_tty` and UART1 on `plant_tty`; QEMU's
/// output becomes `firmware` events.
fn start_qemu(
    args: &PlantArgs,
    firmware: &Path,
    uart0_tty: &str,
    plant_tty: &str,
    slot: &QemuSlot,
) -> anyhow::Result<()> {
    let mut child = Command::new(&args.qemu)
        .args(["-machine", "lm3s6965evb", "-cpu", "cortex-m3"])
        .args(["-nodefaults", "-display", "none", "-monitor", "none"])
        .args(["-semihosting-config", "enable=on,target=native"])
        // One instruction per nanosecond of virtual time: SysTick counts
        // instructions (the on-target cost figures).
        .args(["-icount", "shift=0"])
        .args(["-serial", uart0_tty, "-serial", plant_tty])
        .arg("-kernel")
        .arg(firmware)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .with_context(|| format!("cannot start {}", args.qemu.display()))?;
    for stream in [
        child
            .stdout
            .take()
            .map(|s| Box::new(s) as Box<dyn Read + Send>),
        child
            .stderr
            .take()
            .map(|s| Box::new(s) as Box<dyn Read + Send>),
    ]
    .into_iter()
    .flatten()
    {
        std::thread::spawn(move || {
            for line in BufReader::new(stream).lines().map_while(Result::ok) {
                event(json!({"event": "firmware", "line": line}));
            }
        });
    }
    if let Ok(mut guard) = slot.lock() {
        *guard = Some(child);
    }
    Ok(())
}

fn make_symlink(target: &Path, link: &Path) -> anyhow::Result<()> {
    match std::fs::remove_file(link) {
        Ok(()) => {}
        Err(e) if e.kind() == ErrorKind::NotFound => {}
        Err(e) => return Err(e).with_context(|| format!("removing {}", link.display())),
    }
    std::os::unix::fs::symlink(target, link)
        .with_context(|| format!("linking {} to {}", link.display(), target.display()))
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
    /// Wall time `Sense` requests were held by the pacing, µs.
    hold_us: u64,
    /// Wall time between a reply and the firmware's next request, µs
    /// (the firmware's turnaround: QEMU, its UARTs and the host frames).
    turnaround_us: u64,
    /// Longest such turnaround, µs.
    turnaround_max_us: u64,
    /// Largest lead of the MCU clock over the host's acknowledgement seen in a `Sense`, µs.
    ack_lead_max_us: u64,
}

/// Answer the firmware's requests until QEMU exits.
fn serve_plant(
    master: TTYPort,
    mut station: Station,
    speed: Speed,
    qemu: &QemuSlot,
    bridges: &[Arc<BridgeCounters>; 2],
) -> anyhow::Result<()> {
    let mut reader = master.try_clone_native()?;
    reader.set_timeout(Duration::from_millis(100))?;
    let mut writer = master;
    let mut decoder = FrameDecoder::<McuToPlant>::new();
    let mut seq = SeqCounter::new();
    let mut pacer = Pacer::new(speed, 0, Instant::now());
    let mut view = McuView::default();
    let mut buf = [0u8; 512];
    let mut frame = [0u8; MAX_FRAME_LEN];
    let mut replied: Option<Instant> = None;
    let mut stats_at = Instant::now();
    loop {
        if stats_at.elapsed() >= STATS_EVERY {
            stats_event(&mut view, station.bench_time_us(), bridges);
            stats_at = Instant::now();
        }
        let n = match reader.read(&mut buf) {
            Ok(n) => n,
            Err(e) if matches!(e.kind(), ErrorKind::TimedOut | ErrorKind::WouldBlock) => 0,
            Err(e) if e.kind() == ErrorKind::Interrupted => 0,
            Err(e) => return Err(e).context("reading the plant link"),
        };
        if n == 0 && qemu_exited(qemu) {
            return Ok(());
        }
        for &byte in &buf[..n] {
            let Some(Ok(envelope)) = decoder.feed(byte) else {
                continue;
            };
            if let Some(at) = replied.take() {
                let us = at.elapsed().as_micros() as u64;
                view.stats.turnaround_us += us;
                view.stats.turnaround_max_us = view.stats.turnaround_max_us.max(us);
            }
            view.stats.requests += 1;
            let reply = handle(&mut station, &mut pacer, &mut view, &envelope.msg);
            let bytes = encode_frame(&seq.envelope(reply), &mut frame)
                .context("encoding a plant-link reply")?;
            writer.write_all(bytes).context("writing the plant link")?;
            replied = Some(Instant::now());
        }
    }
}

/// How often the `link_stats` event is written (wall time).
const STATS_EVERY: Duration = Duration::from_secs(1);

/// The `link_stats` event: the plant loop's and the UART0 bridge's counters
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
        "uart0_to_host": take(&bridges[0]), "uart0_to_mcu": take(&bridges[1]),
    }));
}

fn qemu_exited(slot: &QemuSlot) -> bool {
    let Ok(mut guard) = slot.lock() else {
        return true;
    };
    match guard.as_mut().map(Child::try_wait) {
        Some(Ok(Some(status))) => {
            event(json!({"event": "qemu_exited", "status": status.to_string()}));
            true
        }
        Some(Ok(None)) => false,
        Some(Err(_)) | None => true,
    }
}

/// One request → its one reply.
fn handle(
    station: &mut Station,
    pacer: &mut Pacer,
    view: &mut McuView,
    msg: &McuToPlant,
) -> PlantToMcu {
    match msg {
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
        McuToPlant::Sense(pacing) => sense(station, pacer, view, pacing),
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
    }
}

/// `Sense`: the readings if the pacing lets the next period start within
/// [`MAX_HOLD`], else `Wait`.
fn sense(
    station: &mut Station,
    pacer: &mut Pacer,
    view: &mut McuView,
    pacing: &Pacing,
) -> PlantToMcu {
    let held_since = Instant::now();
    let deadline = held_since + MAX_HOLD;
    pacer.on_ack(pacing.host_ack_mcu_time_us, held_since);
    view.stats.ack_lead_max_us = view.stats.ack_lead_max_us.max(
        pacing
            .mcu_time_us
            .saturating_sub(pacing.host_ack_mcu_time_us),
    );
    let reply = loop {
        let now = Instant::now();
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
                break PlantToMcu::Sensors(station.sense());
            }
            Pace::Wait(d) => {
                let left = deadline.saturating_duration_since(now);
                if left.is_zero() {
                    view.stats.waits += 1;
                    break PlantToMcu::Wait;
                }
                std::thread::sleep(d.min(left));
            }
        }
    };
    view.stats.hold_us += held_since.elapsed().as_micros() as u64;
    reply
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
