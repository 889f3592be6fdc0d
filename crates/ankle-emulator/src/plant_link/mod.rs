//! `ankle-emulator plant`: the processor-in-the-loop bench — the PIL
//! firmware (`firmware/pil`, compiled for the Cortex-M3) under QEMU's
//! `lm3s6965evb`, and the `ankle-model` plant here, in lockstep.
//!
//! This process starts `qemu-system-arm` in a private directory of its own
//! with both UARTs on Unix sockets there (QEMU's `socket` character
//! device). The plant link (`ankle_protocol::plant_link`), answered here,
//! carries its frames through two FIFOs of that directory that the firmware
//! opens by semihosting (`mcu-to-plant`, `plant-to-mcu`: one host `read` or
//! `write` per frame, where QEMU's UART moves one byte per round of its I/O
//! thread), and UART1 is its doorbell ([`Doorbell`]). UART0 is the bench
//! link (the host protocol), bridged to a pseudo-terminal (`--link PATH`
//! symlinks it, so `ankle-daemon --serial PATH` talks to the compiled
//! firmware as it would to the STM32F103 board) or, with `--tcp ADDR`, to
//! a loopback TCP listener (`ankle-daemon --tcp ADDR`; `--emulate-pil`
//! starts this command that way). Sockets, not pseudo-terminals, between
//! QEMU and this process: a terminal's bytes reach their reader only after
//! the kernel's tty receive work (a kworker at the normal priority) has run,
//! once per direction and hop — the plant link's two exchanges per control
//! period paid that four times, and on a loaded machine each time late. The
//! plant answers the firmware's requests ([`Station`]) at once and paces
//! bench time like `serve --speed max` (during a run within 80 ms of the
//! host's acknowledgement, otherwise the wall clock): a period the pacing
//! holds is answered `Wait`, and the doorbell rings when it may start.
//!
//! Events go to stderr as JSON lines like `serve`'s: `serving`, `booted`,
//! `pacing`, `state`, `fault` (each with `bench_time_us`, `mcu_time_us` and
//! `last_heartbeat_bench_us`), `run_finished` (with the firmware's
//! instructions per control step: median / p99 / max), `firmware` (a line of
//! QEMU's output) and `qemu_exited`.

pub mod cost;
pub mod station;

use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, ErrorKind, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::os::unix::fs::OpenOptionsExt;
use std::os::unix::net::{UnixListener, UnixStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex};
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

/// Longest the firmware sleeps after a `Wait` before the doorbell rings (it
/// then asks again; the host's bytes wake it earlier).
pub const MAX_HOLD: Duration = Duration::from_millis(1);

/// Options of `ankle-emulator plant`.
#[derive(Debug, Clone, Args)]
pub struct PlantArgs {
    /// Symlink to create to the bench link (the firmware's UART0 terminal).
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
    let replies = dir.replies(&qemu)?;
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

/// The private directory QEMU runs in: its two UART sockets and the plant
/// link's two FIFOs (removed when dropped).
struct LinkDir(PathBuf);

/// The FIFO of the firmware's requests (its name is in `firmware/pil/src/plant.rs`).
const REQUESTS_FIFO: &str = "mcu-to-plant";
/// The FIFO of the plant's replies.
const REPLIES_FIFO: &str = "plant-to-mcu";
/// The FIFO of the firmware's frames to the host (the bench link's outgoing side).
const HOST_OUT_FIFO: &str = "mcu-to-host";

impl LinkDir {
    fn new() -> anyhow::Result<Self> {
        static NEXT: AtomicU64 = AtomicU64::new(0);
        let dir = std::env::temp_dir().join(format!(
            "ankle-plant-{}-{}",
            std::process::id(),
            NEXT.fetch_add(1, Ordering::Relaxed)
        ));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        for fifo in [REQUESTS_FIFO, REPLIES_FIFO, HOST_OUT_FIFO] {
            let path = dir.join(fifo);
            rustix::fs::mkfifoat(
                rustix::fs::CWD,
                &path,
                rustix::fs::Mode::RUSR | rustix::fs::Mode::WUSR,
            )
            .with_context(|| format!("creating the FIFO {}", path.display()))?;
        }
        Ok(Self(dir))
    }

    fn socket(&self, name: &str) -> PathBuf {
        self.0.join(format!("{name}.sock"))
    }

    fn listen(&self, name: &str) -> anyhow::Result<UnixListener> {
        let path = self.socket(name);
        UnixListener::bind(&path).with_context(|| format!("listening on {}", path.display()))
    }

    /// The read end of the FIFO `name`, opened before QEMU starts (so the
    /// firmware's open for writing does not wait), then made blocking.
    fn reader(&self, name: &str) -> anyhow::Result<File> {
        let path = self.0.join(name);
        let file = OpenOptions::new()
            .read(true)
            .custom_flags(rustix::fs::OFlags::NONBLOCK.bits() as i32)
            .open(&path)
            .with_context(|| format!("opening {}", path.display()))?;
        rustix::fs::fcntl_setfl(&file, rustix::fs::OFlags::empty())
            .with_context(|| format!("making {} blocking", path.display()))?;
        Ok(file)
    }

    /// The write end of the replies FIFO, once the firmware has opened it
    /// for reading (within 10 s of QEMU's start).
    fn replies(&self, qemu: &QemuSlot) -> anyhow::Result<File> {
        let path = self.0.join(REPLIES_FIFO);
        let deadline = Instant::now() + Duration::from_secs(10);
        loop {
            // Without a reader, a non-blocking open for writing fails with ENXIO.
            match OpenOptions::new()
                .write(true)
                .custom_flags(rustix::fs::OFlags::NONBLOCK.bits() as i32)
                .open(&path)
            {
                Ok(file) => {
                    rustix::fs::fcntl_setfl(&file, rustix::fs::OFlags::empty())
                        .context("making the replies FIFO blocking")?;
                    return Ok(file);
                }
                Err(e) if e.raw_os_error() == Some(rustix::io::Errno::NXIO.raw_os_error()) => {}
                Err(e) => return Err(e).with_context(|| format!("opening {}", path.display())),
            }
            if qemu_exited(qemu) {
                bail!("QEMU exited before the firmware opened the plant link");
            }
            if Instant::now() > deadline {
                bail!("the firmware did not open the plant link within 10 s");
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }
}

impl Drop for LinkDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// UART1, the plant link's doorbell: one byte ends the firmware's sleep
/// after a `Wait` when the pacing lets the period start ([`MAX_HOLD`] at
/// the latest). A request from the firmware cancels a ring not yet sent
/// (the firmware is awake); a ring that crosses a request only makes the
/// firmware ask once more.
struct Doorbell {
    due: Mutex<Option<Instant>>,
    changed: Condvar,
}

impl Doorbell {
    /// The doorbell on `uart1`, rung by a thread of its own.
    fn start(mut uart1: UnixStream) -> Arc<Self> {
        let bell = Arc::new(Self {
            due: Mutex::new(None),
            changed: Condvar::new(),
        });
        let ringer = bell.clone();
        std::thread::spawn(move || {
            let mut due = ringer.due.lock().unwrap_or_else(|e| e.into_inner());
            loop {
                match *due {
                    None => {
                        due = ringer.changed.wait(due).unwrap_or_else(|e| e.into_inner());
                    }
                    Some(at) => {
                        let now = Instant::now();
                        if now >= at {
                            *due = None;
                            drop(due);
                            if uart1.write_all(b"!").is_err() {
                                return;
                            }
                            due = ringer.due.lock().unwrap_or_else(|e| e.into_inner());
                        } else {
                            due = ringer
                                .changed
                                .wait_timeout(due, at - now)
                                .unwrap_or_else(|e| e.into_inner())
                                .0;
                        }
                    }
                }
            }
        });
        bell
    }

    /// Ring at `at`.
    fn ring_at(&self, at: Instant) {
        *self.due.lock().unwrap_or_else(|e| e.into_inner()) = Some(at);
        self.changed.notify_one();
    }

    /// The firmware is awake: no ring due.
    fn cancel(&self) {
        *self.due.lock().unwrap_or_else(|e| e.into_inner()) = None;
    }
}

/// The plant's end of the plant link.
struct PlantFiles {
    requests: File,
    replies: File,
    doorbell: Arc<Doorbell>,
    inbox: Arc<HostInbox>,
}

/// The host's bytes on their way to the firmware, which takes them with the
/// plant's replies (as many as the room its request announced). While the
/// firmware sleeps after a `Wait`, bytes that arrive ring the doorbell.
/// Bounded: a host that sends faster than the firmware takes waits.
struct HostInbox {
    state: Mutex<InboxState>,
    room: Condvar,
    doorbell: Arc<Doorbell>,
}

#[derive(Default)]
struct InboxState {
    bytes: std::collections::VecDeque<u8>,
    /// The firmware sleeps until the doorbell (its last reply was `Wait`).
    firmware_waiting: bool,
}

/// Most host bytes the inbox holds before the host's link waits.
const INBOX_BYTES: usize = 8192;

impl HostInbox {
    fn new(doorbell: Arc<Doorbell>) -> Arc<Self> {
        Arc::new(Self {
            state: Mutex::new(InboxState::default()),
            room: Condvar::new(),
            doorbell,
        })
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, InboxState> {
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Add the host's `bytes`, waiting while the inbox is full.
    fn push(&self, bytes: &[u8]) {
        let mut state = self.lock();
        while state.bytes.len() >= INBOX_BYTES {
            state = self.room.wait(state).unwrap_or_else(|e| e.into_inner());
        }
        state.bytes.extend(bytes);
        if state.firmware_waiting {
            state.firmware_waiting = false;
            self.doorbell.ring_at(Instant::now());
        }
    }

    /// A request came: the firmware is awake.
    fn firmware_awake(&self) {
        self.lock().firmware_waiting = false;
        self.doorbell.cancel();
    }

    /// Move at most `room` bytes to `out`; `waiting`: the reply they go
    /// with is `Wait` (bytes that come later ring the doorbell).
    /// Returns whether bytes are left (the firmware must take them soon).
    fn take(&self, room: usize, waiting: bool, out: &mut Vec<u8>) -> bool {
        let mut state = self.lock();
        let n = room.min(state.bytes.len());
        out.extend(state.bytes.drain(..n));
        state.firmware_waiting = waiting;
        let left = !state.bytes.is_empty();
        drop(state);
        if n > 0 {
            self.room.notify_all();
        }
        left
    }
}

/// QEMU's connection to `listener` (it connects at start-up), within 10 s.
fn accept_from_qemu(
    listener: &UnixListener,
    qemu: &QemuSlot,
    what: &str,
) -> anyhow::Result<UnixStream> {
    listener.set_nonblocking(true)?;
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        match listener.accept() {
            Ok((stream, _)) => {
                stream.set_nonblocking(false)?;
                return Ok(stream);
            }
            Err(e) if e.kind() == ErrorKind::WouldBlock => {}
            Err(e) => return Err(e).with_context(|| format!("accepting QEMU's {what}")),
        }
        if qemu_exited(qemu) {
            bail!("QEMU exited before connecting its {what}");
        }
        if Instant::now() > deadline {
            bail!("QEMU did not connect its {what} within 10 s");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// The bench link on TCP: one host at a time (a new connection replaces the
/// old one, as a re-plugged serial cable). The firmware's frames
/// (`from_mcu`) go to the host connected (none connected: they are lost, as
/// on an unplugged line); the host's bytes go to the `inbox`.
fn serve_tcp(
    listener: TcpListener,
    mut from_mcu: File,
    inbox: Arc<HostInbox>,
    to_host: Arc<BridgeCounters>,
    to_mcu: Arc<BridgeCounters>,
) -> anyhow::Result<()> {
    let current: Arc<Mutex<Option<TcpStream>>> = Arc::new(Mutex::new(None));
    let host = current.clone();
    std::thread::spawn(move || {
        let mut buf = [0u8; 512];
        loop {
            let n = match from_mcu.read(&mut buf) {
                // No writer (QEMU gone, or the firmware reset and not yet back).
                Ok(0) => {
                    std::thread::sleep(Duration::from_millis(1));
                    continue;
                }
                Err(e) if e.kind() == ErrorKind::Interrupted => continue,
                Err(_) => return,
                Ok(n) => n,
            };
            let started = Instant::now();
            let mut guard = host.lock().unwrap_or_else(|e| e.into_inner());
            if let Some(stream) = guard.as_mut() {
                if stream.write_all(&buf[..n]).is_ok() {
                    to_host.bytes.fetch_add(n as u64, Ordering::Relaxed);
                } else {
                    *guard = None;
                }
            }
            drop(guard);
            let waited = started.elapsed().as_micros() as u64;
            if waited > 1_000 {
                to_host.blocked_us.fetch_add(waited, Ordering::Relaxed);
            }
        }
    });
    std::thread::spawn(move || {
        for stream in listener.incoming() {
            let Ok(stream) = stream else { continue };
            let _ = stream.set_nodelay(true);
            let Ok(mut reader) = stream.try_clone() else {
                continue;
            };
            *current.lock().unwrap_or_else(|e| e.into_inner()) = Some(stream);
            let counters = to_mcu.clone();
            let inbox = inbox.clone();
            std::thread::spawn(move || {
                let mut buf = [0u8; 512];
                loop {
                    match reader.read(&mut buf) {
                        Ok(0) | Err(_) => return,
                        Ok(n) => {
                            let started = Instant::now();
                            inbox.push(&buf[..n]);
                            counters.bytes.fetch_add(n as u64, Ordering::Relaxed);
                            let waited = started.elapsed().as_micros() as u64;
                            if waited > 1_000 {
                                counters.blocked_us.fetch_add(waited, Ordering::Relaxed);
                            }
                        }
                    }
                }
            });
        }
    });
    Ok(())
}

/// What one direction of the bench-link bridge did (for the `link_stats` event).
#[derive(Debug, Default)]
struct BridgeCounters {
    /// Bytes copied.
    bytes: AtomicU64,
    /// Time spent waiting for the receiving terminal to take bytes, µs.
    blocked_us: AtomicU64,
}

/// A byte stream the bench-link bridge copies between (the firmware's FIFO,
/// QEMU's UART0 socket, the host's pseudo-terminal).
trait BridgeEnd: Read + Write + Send + 'static {
    /// Reads and writes give up after `timeout` (and are retried).
    fn set_io_timeout(&mut self, timeout: Duration) -> std::io::Result<()>;
}

impl BridgeEnd for TTYPort {
    fn set_io_timeout(&mut self, timeout: Duration) -> std::io::Result<()> {
        self.set_timeout(timeout).map_err(std::io::Error::other)
    }
}

impl BridgeEnd for File {
    /// A FIFO: reads wait for the firmware's frames (no timeout needed).
    fn set_io_timeout(&mut self, _timeout: Duration) -> std::io::Result<()> {
        Ok(())
    }
}

impl BridgeEnd for UnixStream {
    fn set_io_timeout(&mut self, timeout: Duration) -> std::io::Result<()> {
        self.set_read_timeout(Some(timeout))?;
        self.set_write_timeout(Some(timeout))
    }
}

/// Copy every byte from `from` to `to` on a thread of its own.
fn bridge(
    mut from: impl BridgeEnd,
    mut to: impl BridgeEnd,
    counters: Arc<BridgeCounters>,
) -> anyhow::Result<()> {
    from.set_io_timeout(Duration::from_millis(100))?;
    to.set_io_timeout(Duration::from_millis(100))?;
    std::thread::spawn(move || {
        let mut buf = [0u8; 512];
        loop {
            match from.read(&mut buf) {
                // End of file (a FIFO without a writer): wait for one.
                Ok(0) => std::thread::sleep(Duration::from_millis(1)),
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

/// Copy the host's bytes from its pseudo-terminal to the `inbox`, on a
/// thread of its own.
fn from_host(
    mut host: TTYPort,
    inbox: Arc<HostInbox>,
    counters: Arc<BridgeCounters>,
) -> anyhow::Result<()> {
    host.set_io_timeout(Duration::from_millis(100))?;
    std::thread::spawn(move || {
        let mut buf = [0u8; 512];
        loop {
            match host.read(&mut buf) {
                Ok(0) => std::thread::sleep(Duration::from_millis(1)),
                Ok(n) => {
                    let started = Instant::now();
                    inbox.push(&buf[..n]);
                    counters.bytes.fetch_add(n as u64, Ordering::Relaxed);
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

/// Start QEMU in `dir` with UART1 connecting to its socket `doorbell`
/// (UART0 unconnected: the bench link goes through the plant); QEMU's
/// output becomes `firmware` events.
fn start_qemu(
    args: &PlantArgs,
    firmware: &Path,
    dir: &LinkDir,
    slot: &QemuSlot,
) -> anyhow::Result<()> {
    let chardev = |id: &str| format!("socket,id={id},path={}", dir.socket(id).display());
    let mut child = Command::new(&args.qemu)
        // The firmware opens the plant link's FIFOs by name, relative to here.
        .current_dir(&dir.0)
        .args(["-machine", "lm3s6965evb", "-cpu", "cortex-m3"])
        .args(["-nodefaults", "-display", "none", "-monitor", "none"])
        .args(["-semihosting-config", "enable=on,target=native"])
        // One instruction per nanosecond of virtual time: SysTick counts
        // instructions (the on-target cost figures).
        .args(["-icount", "shift=0"])
        .arg("-chardev")
        .arg(chardev("doorbell"))
        .args(["-serial", "null", "-serial", "chardev:doorbell"])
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
    /// Wall time the pacing held periods (the doorbell's delays after `Wait`), µs.
    hold_us: u64,
    /// Wall time between a reply and the firmware's next request, µs
    /// (the firmware's turnaround: QEMU, its step, UART0, the host frames
    /// and, after a `Wait`, the doorbell).
    turnaround_us: u64,
    /// Longest such turnaround, µs.
    turnaround_max_us: u64,
    /// Largest lead of the MCU clock over the host's acknowledgement seen in a `Sense`, µs.
    ack_lead_max_us: u64,
}

/// Answer the firmware's requests until QEMU exits.
fn serve_plant(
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
    let mut record = Vec::with_capacity(MAX_FRAME_LEN + 2 + HOST_BYTES_PER_REPLY);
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
            let (reply, ring) = handle(&mut station, &mut pacer, &mut view, &msg);
            record.clear();
            record.resize(MAX_FRAME_LEN, 0);
            let len = encode_frame(&seq.envelope(reply), &mut record)
                .context("encoding a plant-link reply")?
                .len();
            record.truncate(len);
            record.extend_from_slice(&[0, 0]);
            let room = usize::from(room).min(HOST_BYTES_PER_REPLY);
            let left = inbox.take(room, ring.is_some(), &mut record);
            let host_bytes = (record.len() - len - 2) as u16;
            record[len..len + 2].copy_from_slice(&host_bytes.to_le_bytes());
            if let Err(e) = replies.write_all(&record) {
                if qemu_exited(qemu) {
                    return Ok(());
                }
                return Err(e).context("writing the plant link");
            }
            if let Some(at) = ring {
                // More of the host's bytes than the firmware had room for: at once.
                doorbell.ring_at(if left { Instant::now() } else { at });
            }
            replied = Some(Instant::now());
        }
    }
}

/// Most host bytes one reply carries (the firmware's buffer is sized for it:
/// `HOST_BYTES_PER_REPLY` in `firmware/pil/src/plant.rs`).
const HOST_BYTES_PER_REPLY: usize = 512;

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

/// One request → its one reply, and when a `Wait` is to end (the doorbell).
fn handle(
    station: &mut Station,
    pacer: &mut Pacer,
    view: &mut McuView,
    msg: &McuToPlant,
) -> (PlantToMcu, Option<Instant>) {
    if let McuToPlant::Sense(pacing) = msg {
        return sense(station, pacer, view, pacing);
    }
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
        McuToPlant::Sense(_) => unreachable!("answered above"),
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
