//! `ankle-emulator serve`: a [`VirtualBench`] on a real link.
//!
//! The link is a pseudo-terminal it creates (its slave path is printed on
//! stdout; `--link PATH` symlinks it), an existing serial device
//! (`--device`), or a TCP listener (`--tcp`). The bench loop answers host
//! frames and steps the bench one control period at a time, paced by
//! [`pacing::Pacer`]: `--speed realtime` follows the wall clock and drops
//! (and counts) telemetry that the link cannot carry; `--speed max` runs as
//! fast as the host acknowledges, losing nothing, and falls back to the
//! wall clock when the host goes silent, so the watchdog fires in bench
//! time. `--baud N` paces the outgoing bytes like an 8N1 UART. Link faults
//! requested by the host (corrupt / drop frames) are applied here, to the
//! outgoing frames, with decisions drawn from a generator seeded by
//! `--seed` (deterministic).
//!
//! Events go to stderr as JSON lines (one object per line, `event` names
//! it): `serving`, `pacing`, `state`, `fault`, `run_finished`,
//! `host_connected`, `host_disconnected`. Each carries `bench_time_us`,
//! `mcu_time_us` and `last_heartbeat_bench_us` (bench time at which the last
//! host heartbeat was handled), so a test can measure how soon the bench
//! reached the safe state after the host died.

pub mod link;
pub mod pacing;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::mpsc::RecvTimeoutError;
use std::time::{Duration, Instant};

use ankle_profile::BenchProfile;
use ankle_protocol::{Envelope, HostToMcu, McuToHost, encode_frame};
use anyhow::Context;
use clap::{Args, ValueEnum};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use serde_json::json;

use crate::offline::plant_params;
use crate::{LinkFaults, Outgoing, VirtualBench};
use link::{Endpoint, Inbound, Link, open_link};
use pacing::{Pace, Pacer, Speed};

/// Frames that may wait for the wire before telemetry is dropped (realtime
/// or wall-paced): a small transmit buffer, as on the MCU (on a `--baud`
/// paced link, in virtual line time: see `link`).
pub const TX_QUEUE_FRAMES: usize = 32;
/// Frames in flight beyond which a host-paced bench waits for the link (and
/// a wall-paced one drops telemetry: the host is not reading).
pub const TX_QUEUE_FRAMES_LOSSLESS: usize = 512;

/// Host-paced runs on a streamed point table keep at least this much bench
/// time of table ahead of the present, µs: the chunk refill and the pacing
/// window agree, so an accelerated run never underruns a table the host is
/// still streaming.
pub const TABLE_LEAD_MIN_US: u64 = 20_000;

/// `--speed`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SpeedArg {
    /// Bench time follows the wall clock.
    Realtime,
    /// As fast as the host acknowledges the telemetry (lossless, deterministic).
    Max,
}

/// Options of `ankle-emulator serve`.
#[derive(Debug, Clone, Args)]
pub struct ServeArgs {
    /// Symlink to create to the pseudo-terminal's slave side.
    #[arg(long, value_name = "PATH", conflicts_with_all = ["device", "tcp"])]
    pub link: Option<PathBuf>,
    /// Use this existing serial device instead of a new pseudo-terminal.
    #[arg(long, value_name = "PATH", conflicts_with = "tcp")]
    pub device: Option<String>,
    /// Listen on this TCP address instead (one host at a time).
    #[arg(long, value_name = "ADDR")]
    pub tcp: Option<String>,
    /// Pace of the virtual clock.
    #[arg(long, value_enum, default_value_t = SpeedArg::Realtime)]
    pub speed: SpeedArg,
    /// Pace outgoing bytes like an 8N1 UART at this rate (on a PTY or TCP;
    /// with --device, the rate of the device).
    #[arg(long)]
    pub baud: Option<u32>,
    /// Bench profile whose plant is emulated (the plant: PMAs, valves, ankle).
    #[arg(long, value_name = "PATH")]
    pub profile: Option<PathBuf>,
    /// The bench's true plant: a TOML of profile keys (`[pma]`, `[pma.force]`,
    /// `[valve]`, `[air]`, `[ankle]`, `[sensors]`, `[physics]`) over the
    /// profile's, inside the emulator only (the host never sees it). A load
    /// or disturbance it sets is kept against the host's `SetPlant`.
    #[arg(long, value_name = "FILE.toml")]
    pub plant: Option<PathBuf>,
    /// Seed of the plant noise at start and of the link-fault decisions.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Exit when the parent process dies (for a child of `ankle-daemon
    /// --emulate`, which may be killed without a chance to stop it).
    #[arg(long)]
    pub exit_with_parent: bool,
}

/// Exit the process as soon as the parent process is gone (we are re-parented).
fn exit_with_parent() {
    let parent = std::os::unix::process::parent_id();
    std::thread::spawn(move || {
        loop {
            std::thread::sleep(Duration::from_millis(100));
            if std::os::unix::process::parent_id() != parent {
                std::process::exit(0);
            }
        }
    });
}

fn default_profile() -> PathBuf {
    let local = Path::new("bench-configs/multi-pma-4.toml");
    if local.is_file() {
        return local.to_owned();
    }
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../bench-configs/multi-pma-4.toml")
}

/// Run `serve` until the process is stopped.
pub fn run(args: &ServeArgs) -> anyhow::Result<()> {
    if args.exit_with_parent {
        exit_with_parent();
    }
    let profile_path = args.profile.clone().unwrap_or_else(default_profile);
    let profile = BenchProfile::load(&profile_path)
        .with_context(|| format!("loading {}", profile_path.display()))?;
    let mut pinned = crate::PinnedPlant::default();
    let profile = match &args.plant {
        Some(path) => {
            let file = crate::PlantFile::load(path)?;
            let merged = file.apply(&profile)?;
            if file.sets("ankle.load_mass_kg") {
                pinned.load_kg = Some(merged.ankle.load_mass_kg);
            }
            if file.sets("ankle.disturbance_nm") {
                pinned.disturbance_nm = Some(merged.ankle.disturbance_nm);
            }
            merged
        }
        None => profile,
    };
    let mut bench = VirtualBench::new(plant_params(&profile), args.seed)?;
    bench.pin_plant(pinned);
    let (endpoint, pace_baud) = match (&args.device, &args.tcp) {
        (Some(path), _) => (
            Endpoint::Device {
                path: path.clone(),
                baud: args.baud.unwrap_or(921_600),
            },
            None,
        ),
        (None, Some(addr)) => (Endpoint::Tcp(addr.clone()), args.baud),
        (None, None) => (
            Endpoint::Pty {
                link: args.link.clone(),
            },
            args.baud,
        ),
    };
    let link = open_link(&endpoint, pace_baud)?;
    println!("{}", link.description);
    std::io::stdout().flush()?;
    let speed = match args.speed {
        SpeedArg::Realtime => Speed::Realtime,
        SpeedArg::Max => Speed::Max,
    };
    let mut server = Server::new(bench, link, speed, args.seed);
    server.log(
        "serving",
        json!({
            "link": server.link.description,
            "symlink": args.link,
            "speed": format!("{:?}", args.speed).to_lowercase(),
            "baud": args.baud,
            "profile": profile.name(),
        }),
    );
    server.run()
}

/// Counters of the link layer.
#[derive(Debug, Clone, Copy, Default, serde::Serialize)]
struct Stats {
    frames_sent: u64,
    telemetry_dropped_link_full: u64,
    frames_corrupted: u64,
    frames_dropped_fault: u64,
    host_bad_frames: u64,
}

struct Server {
    bench: VirtualBench,
    link: Link,
    pacer: Pacer,
    rng: Pcg64,
    out: Outgoing,
    last_heartbeat_bench_us: Option<u64>,
    stats: Stats,
    host_pacing: bool,
    /// Since when, at which table lead, the bench waits for table chunks.
    table_wait: Option<(Instant, u64)>,
}

impl Server {
    fn new(bench: VirtualBench, link: Link, speed: Speed, seed: u64) -> Self {
        let pacer = Pacer::new(speed, bench.bench_time_us(), Instant::now());
        Self {
            bench,
            link,
            pacer,
            rng: Pcg64::seed_from_u64(seed ^ 0x6c69_6e6b_6661_756c),
            out: Vec::new(),
            last_heartbeat_bench_us: None,
            stats: Stats::default(),
            host_pacing: false,
            table_wait: None,
        }
    }

    fn run(&mut self) -> anyhow::Result<()> {
        loop {
            while let Ok(msg) = self.link.inbound.try_recv() {
                self.on_inbound(msg);
            }
            let period_us = u64::from(self.bench.control_period_us());
            let pace = self.pacer.next(
                Instant::now(),
                self.bench.bench_time_us(),
                self.bench.mcu_time_us(),
                period_us,
                self.bench.run_in_progress(),
            );
            self.note_pacing();
            match pace {
                Pace::Step { lossless: true }
                    if self.link.in_flight() >= TX_QUEUE_FRAMES_LOSSLESS =>
                {
                    self.wait(Duration::from_micros(200))?;
                }
                Pace::Step { lossless: true } if self.table_starving() => {
                    self.wait(Duration::from_micros(200))?;
                }
                Pace::Step { lossless } => self.step(lossless),
                Pace::Wait(d) => self.wait(d)?,
            }
        }
    }

    /// Host-paced: the streamed point table covers less than
    /// [`TABLE_LEAD_MIN_US`] of bench time ahead, so the bench waits for the
    /// host's next chunks — unless the table has not grown for
    /// [`pacing::HOST_SILENT_AFTER`] (a host that stopped streaming meets
    /// the underrun fault, as on hardware).
    fn table_starving(&mut self) -> bool {
        let Some(lead_us) = self.bench.streamed_table_lead_us() else {
            self.table_wait = None;
            return false;
        };
        if lead_us >= TABLE_LEAD_MIN_US {
            self.table_wait = None;
            return false;
        }
        let now = Instant::now();
        match self.table_wait {
            Some((since, lead)) if lead == lead_us => {
                now.duration_since(since) < pacing::HOST_SILENT_AFTER
            }
            _ => {
                self.table_wait = Some((now, lead_us));
                true
            }
        }
    }

    /// Wait up to `d` for a host message (handled at once).
    fn wait(&mut self, d: Duration) -> anyhow::Result<()> {
        match self.link.inbound.recv_timeout(d) {
            Ok(msg) => self.on_inbound(msg),
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => anyhow::bail!("the link's reader stopped"),
        }
        Ok(())
    }

    fn note_pacing(&mut self) {
        let now_host = self.pacer.host_pacing();
        if now_host != self.host_pacing {
            self.host_pacing = now_host;
            let mode = if now_host { "host" } else { "wall" };
            self.log("pacing", json!({ "mode": mode }));
        }
    }

    fn on_inbound(&mut self, msg: Inbound) {
        match msg {
            Inbound::Message(env) => {
                let mut out = std::mem::take(&mut self.out);
                out.clear();
                self.bench.handle(env.seq, &env.msg, &mut out);
                if let HostToMcu::Heartbeat {
                    ack_mcu_time_us, ..
                } = env.msg
                {
                    self.last_heartbeat_bench_us = Some(self.bench.bench_time_us());
                    // The host cannot have seen the future: an acknowledgement
                    // beyond the MCU clock predates an MCU reset.
                    let ack = ack_mcu_time_us.min(self.bench.mcu_time_us());
                    self.pacer.on_ack(ack, Instant::now());
                }
                self.emit(&out, true);
                self.out = out;
            }
            Inbound::Connected(peer) => self.log("host_connected", json!({ "peer": peer })),
            Inbound::Disconnected(peer) => {
                self.log("host_disconnected", json!({ "peer": peer }));
            }
            Inbound::BadFrames(n) => self.stats.host_bad_frames += n,
        }
    }

    fn step(&mut self, lossless: bool) {
        let mut out = std::mem::take(&mut self.out);
        out.clear();
        self.bench.step(&mut out);
        self.emit(&out, lossless);
        self.out = out;
    }

    /// Frame and send `msgs`; telemetry is dropped (and counted) when the
    /// transmit queue is full and the step was not host-paced.
    /// The envelopes carry the MCU's own sequence numbers, so a dropped
    /// frame is a gap the host sees.
    fn emit(&mut self, msgs: &[Envelope<McuToHost>], lossless: bool) {
        for env in msgs {
            self.log_message(&env.msg);
            let telemetry = matches!(env.msg, McuToHost::Telemetry(_));
            if telemetry
                && !lossless
                && (self.link.on_wire() >= TX_QUEUE_FRAMES
                    || self.link.in_flight() >= TX_QUEUE_FRAMES_LOSSLESS)
            {
                self.stats.telemetry_dropped_link_full += 1;
                continue;
            }
            let mut buf = [0u8; ankle_protocol::MAX_FRAME_LEN];
            let Ok(frame) = encode_frame(env, &mut buf) else {
                // Every message fits a frame (checked at compile time by the protocol).
                continue;
            };
            if let Some(frame) = self.apply_faults(frame) {
                self.stats.frames_sent += 1;
                self.link.send(frame);
            }
        }
    }

    /// The frame as the wire delivers it under the requested link faults
    /// (`None`: dropped).
    fn apply_faults(&mut self, frame: &[u8]) -> Option<Vec<u8>> {
        let LinkFaults {
            corrupt_per_million,
            drop_per_million,
        } = self.bench.link_faults();
        if drop_per_million > 0 && self.rng.random_range(0..1_000_000) < drop_per_million {
            self.stats.frames_dropped_fault += 1;
            return None;
        }
        let mut bytes = frame.to_vec();
        if corrupt_per_million > 0
            && self.rng.random_range(0..1_000_000) < corrupt_per_million
            && bytes.len() > 1
        {
            // Flip one bit of one byte before the delimiter, never making a
            // new delimiter (a COBS byte is never 0).
            let i = self.rng.random_range(0..bytes.len() - 1);
            let bit = self.rng.random_range(0..8u32);
            let mut flipped = bytes[i] ^ (1 << bit);
            if flipped == 0 {
                flipped = bytes[i] ^ (1 << ((bit + 1) % 8));
            }
            bytes[i] = flipped;
            self.stats.frames_corrupted += 1;
        }
        Some(bytes)
    }

    fn log_message(&mut self, msg: &McuToHost) {
        match msg {
            McuToHost::State(sc) => self.log(
                "state",
                json!({ "state": format!("{:?}", sc.state), "reason": format!("{:?}", sc.reason) }),
            ),
            McuToHost::Fault(f) => self.log(
                "fault",
                json!({ "reason": format!("{:?}", f.reason), "detail": f.detail }),
            ),
            McuToHost::RunFinished { samples, reason } => {
                let stats = self.stats;
                self.log(
                    "run_finished",
                    json!({ "samples": samples, "reason": format!("{reason:?}"), "link": stats }),
                );
            }
            _ => {}
        }
    }

    /// One JSON line on stderr.
    fn log(&self, event: &str, fields: serde_json::Value) {
        let mut line = json!({
            "event": event,
            "bench_time_us": self.bench.bench_time_us(),
            "mcu_time_us": self.bench.mcu_time_us(),
            "last_heartbeat_bench_us": self.last_heartbeat_bench_us,
        });
        if let (Some(obj), serde_json::Value::Object(extra)) = (line.as_object_mut(), fields) {
            obj.extend(extra);
        }
        let mut err = std::io::stderr().lock();
        // Nowhere to report a failing stderr.
        let _ = writeln!(err, "{line}");
    }
}
