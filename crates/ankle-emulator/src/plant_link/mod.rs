//! `ankle-emulator plant`: the processor-in-the-loop bench — the PIL
//! firmware (`firmware/pil`, compiled for the Cortex-M3) under QEMU's
//! `lm3s6965evb`, and the `ankle-model` plant here, in lockstep.
//!
//! This process starts `qemu-system-arm` in a private directory of its own
//! (`link_dir.rs`) and carries both links of the firmware:
//!
//! * the plant link (`ankle_protocol::plant_link`), answered here
//!   (`plant_loop.rs`, [`Station`]): its frames go through FIFOs of that
//!   directory that the firmware opens by semihosting (one host `read` or
//!   `write` per frame, where QEMU's UARTs move one byte per round of QEMU's
//!   I/O thread, each round a few system calls and a wake-up of the vCPU);
//!   UART1, on a Unix socket, is only its doorbell (`doorbell.rs`);
//! * the bench link (the host protocol), through the plant too
//!   (`bench_link.rs`): the firmware's frames come out of the `mcu-to-host`
//!   FIFO, the host's bytes ride the plant's replies (`inbox.rs`). Its host
//!   side is a pseudo-terminal (`--link PATH` symlinks it, so `ankle-daemon
//!   --serial PATH` talks to the compiled firmware as it would to the
//!   STM32F103 board) or, with `--tcp ADDR`, a loopback TCP listener
//!   (`ankle-daemon --tcp ADDR`; `--emulate-pil` starts this command that
//!   way).
//!
//! The plant answers every request at once and paces bench time like
//! `serve --speed max` (during a run within 80 ms of the host's
//! acknowledgement, otherwise the wall clock): a period the pacing holds is
//! answered `Wait`, and the doorbell rings when it may start.
//!
//! Events go to stderr as JSON lines like `serve`'s: `serving`, `booted`,
//! `pacing`, `state`, `fault` (each with `bench_time_us`, `mcu_time_us` and
//! `last_heartbeat_bench_us`), `run_finished` (with the firmware's
//! instructions per control step: median / p99 / max), `firmware` (a line of
//! QEMU's output) and `qemu_exited`.

mod bench_link;
pub mod cost;
mod doorbell;
mod inbox;
mod link_dir;
mod plant_loop;
mod qemu;
pub mod station;

use std::io::Write;
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use ankle_profile::BenchProfile;
use anyhow::{Context, bail};
use clap::Args;
use serde_json::{Value, json};
use serialport::{SerialPort, TTYPort};

use crate::offline::plant_params;
use crate::serve::SpeedArg;
use crate::serve::pacing::Speed;
use ankle_protocol::plant_link::{HOST_OUT_FIFO, REQUESTS_FIFO};
use bench_link::{BridgeCounters, bridge, from_host, make_symlink, serve_tcp};
use doorbell::Doorbell;
use inbox::HostInbox;
use link_dir::LinkDir;
use plant_loop::{PlantFiles, serve_plant};
use qemu::{accept_from_qemu, kill_qemu, start_qemu};
pub use station::Station;

/// Longest the firmware sleeps after a `Wait` before the doorbell rings (it
/// then asks again; the host's bytes wake it earlier).
pub const MAX_HOLD: Duration = Duration::from_millis(1);

/// Options of `ankle-emulator plant`.
#[derive(Debug, Clone, Args)]
pub struct PlantArgs {
    /// Symlink to create to the bench link (the host's pseudo-terminal).
    #[arg(long, value_name = "PATH", conflicts_with = "tcp")]
    pub link: Option<PathBuf>,
    /// Serve the bench link on this TCP address instead of a pseudo-terminal
    /// (`127.0.0.1:0`: any free port); the address is the first line on stdout.
    #[arg(long, value_name = "ADDR")]
    pub tcp: Option<String>,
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
    let firmware = firmware
        .canonicalize()
        .with_context(|| format!("resolving {}", firmware.display()))?;
    let station = Station::new(plant_params(&profile), args.seed)?;

    // Kept for the whole run: the firmware opens the FIFOs again after a reset.
    let dir = LinkDir::new()?;
    let doorbell_listener = dir.listen("doorbell")?;
    let requests = dir.reader(REQUESTS_FIFO)?;
    let from_mcu = dir.reader(HOST_OUT_FIFO)?;
    let qemu = Arc::new(Mutex::new(None));
    start_qemu(args, &firmware, &dir, &qemu)?;
    let doorbell = accept_from_qemu(&doorbell_listener, &qemu, "UART1 (the doorbell)")?;
    drop(doorbell_listener);
    let doorbell = Doorbell::start(doorbell);
    let inbox = HostInbox::new(doorbell.clone());
    // Open once the firmware has opened all three (the replies last).
    let replies = dir.replies(|| qemu::qemu_exited(&qemu))?;
    let to_host = Arc::new(BridgeCounters::default());
    let to_mcu = Arc::new(BridgeCounters::default());
    // Kept open for the run (a PTY's slave, so the host may close and reopen it).
    let mut _host_slave = None;
    let link = match &args.tcp {
        Some(addr) => {
            let listener =
                TcpListener::bind(addr).with_context(|| format!("listening on {addr}"))?;
            let local = listener.local_addr()?.to_string();
            serve_tcp(
                listener,
                from_mcu,
                inbox.clone(),
                to_host.clone(),
                to_mcu.clone(),
            )?;
            local
        }
        None => {
            let (host_master, host_slave) = TTYPort::pair().context("creating the bench link")?;
            let bench_tty = host_slave
                .name()
                .ok_or_else(|| anyhow::anyhow!("the new pseudo-terminal has no name"))?;
            bridge(from_mcu, host_master.try_clone_native()?, to_host.clone())?;
            from_host(host_master, inbox.clone(), to_mcu.clone())?;
            if let Some(link) = &args.link {
                make_symlink(Path::new(&bench_tty), link)?;
            }
            _host_slave = Some(host_slave);
            bench_tty
        }
    };
    println!("{link}");
    std::io::stdout().flush()?;
    event(json!({
        "event": "serving", "link": link, "plant_link": "semihosting",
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
    let link = PlantFiles {
        requests,
        replies,
        doorbell,
        inbox,
    };
    let result = serve_plant(link, station, speed, &qemu, &bridges);
    kill_qemu(&qemu);
    drop(dir);
    result
}
