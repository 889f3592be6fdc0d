//! `--emulate`: run `ankle-emulator serve` as a child process on a
//! pseudo-terminal and use it as the bench; `--emulate-pil`: the same with
//! `ankle-emulator plant` (the compiled firmware under QEMU and the plant).
//! The daemon treats both as a serial device; only the firmware's
//! `HelloReply` tells it that the bench is virtual.
//!
//! The emulator creates the PTY and symlinks its slave side to
//! `<data-dir>/emulator.pty` (`--link`); the daemon's link opens that path
//! like any serial device. If the child exits it is started again after a
//! second (the link reconnects by itself); it is killed when the daemon stops.
//!
//! A realtime `serve` child is the virtual MCU, and the host must not be able
//! to stall it in ways a real MCU cannot be stalled:
//! * it runs under `SCHED_FIFO` at [`EMULATOR_RT_PRIORITY`] where the OS
//!   permits it (started from a short-lived thread of that policy, which the
//!   child and all its threads inherit);
//! * its link is a loopback TCP connection, not a PTY ([`EmulatorLink`]): on
//!   a PTY every byte the host writes reaches the emulator only when the
//!   kernel's tty receive work (`flush_to_ldisc`, an `events_unbound`
//!   kworker at the normal priority) has run — measured, with both cores
//!   saturated, heartbeats sent on time reached the emulator > 90 ms late and
//!   tripped its watchdog. A real MCU's UART receives the host's bytes with
//!   no host kernel work in between (the host's `write` goes to the driver
//!   directly), so the PTY was the emulation's artefact, not the bench's.
//!
//! At `--speed max` (host-paced: a late byte only pauses it; it runs flat
//! out, so it keeps the normal policy) the `serve` child stays on the PTY,
//! which also keeps the daemon's serial path under test end to end. The PIL
//! bench (`plant`, QEMU) is reached over loopback TCP too, at any speed
//! (normal policy): its MCU runs in virtual time, as fast as QEMU is
//! scheduled, and a PTY between it and the daemon only adds the tty
//! receive work's delays to every exchange (on a loaded machine: the
//! daemon's link went stale waiting for them).

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::Duration;

use anyhow::{Context, bail};
use tokio::io::{AsyncBufReadExt, BufReader};
use tokio::process::{Child, ChildStdout, Command};
use tokio::sync::watch;

use crate::cli::EmulateSpeed;
use crate::link::Scheduling;
use crate::link::priority::{EMULATOR_RT_PRIORITY, raise_current_thread};

/// Which emulated bench.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum EmulatorMode {
    /// `ankle-emulator serve`: the virtual MCU (control core on x86).
    Serve,
    /// `ankle-emulator plant`: the PIL firmware on an emulated Cortex-M3.
    Pil {
        /// `--firmware` (default: the emulator's own default).
        firmware: Option<PathBuf>,
    },
}

impl EmulatorMode {
    /// From `--emulate-pil` / `--pil-firmware`.
    pub fn from_args(args: &crate::cli::ServeArgs) -> Self {
        if args.emulate_pil {
            Self::Pil {
                firmware: args.pil_firmware.clone(),
            }
        } else {
            Self::Serve
        }
    }

    fn args(&self) -> Vec<std::ffi::OsString> {
        match self {
            Self::Serve => vec!["serve".into()],
            Self::Pil { firmware } => {
                let mut v = vec!["plant".into()];
                if let Some(f) = firmware {
                    v.push("--firmware".into());
                    v.push(f.clone().into_os_string());
                }
                v
            }
        }
    }
}

/// How to start the emulator.
#[derive(Debug, Clone)]
pub struct EmulatorSpec {
    /// `serve` or the PIL bench.
    pub mode: EmulatorMode,
    /// The `ankle-emulator` binary.
    pub bin: PathBuf,
    /// Where the emulator puts the symlink to its PTY.
    pub link_path: PathBuf,
    /// `--speed`.
    pub speed: EmulateSpeed,
    /// Extra arguments for `serve`.
    pub extra_args: Vec<String>,
}

/// Find `ankle-emulator`: `explicit`, else next to the running executable
/// (and its parent, for test binaries in `target/debug/deps`), else `$PATH`.
///
/// Under `cargo run` (which sets `CARGO` and `CARGO_MANIFEST_DIR`), the
/// emulator is built first with the same cargo and profile, so
/// `cargo run --bin ankle-daemon -- --emulate` works on a clean clone and never
/// starts a stale emulator.
pub fn locate_emulator(explicit: Option<&Path>) -> anyhow::Result<PathBuf> {
    if let Some(p) = explicit {
        if p.is_file() {
            return Ok(p.to_owned());
        }
        bail!("--emulator-bin {} does not exist", p.display());
    }
    let name = format!("ankle-emulator{}", std::env::consts::EXE_SUFFIX);
    let exe = std::env::current_exe().context("cannot find this executable's path")?;
    build_under_cargo(&exe)?;
    let beside = exe
        .ancestors()
        .skip(1)
        .take(2)
        .map(|dir| dir.join(&name))
        .find(|p| p.is_file());
    if let Some(p) = beside {
        return Ok(p);
    }
    let on_path = std::env::var_os("PATH").and_then(|paths| {
        std::env::split_paths(&paths)
            .map(|d| d.join(&name))
            .find(|p| p.is_file())
    });
    on_path.ok_or_else(|| {
        anyhow::anyhow!(
            "cannot find {name} next to {} or on $PATH; build it with \
             `cargo build --bin ankle-emulator` or pass --emulator-bin",
            exe.display()
        )
    })
}

/// When started by `cargo run`, `cargo build --bin ankle-emulator` in the
/// same profile (the daemon does not depend on the emulator, so cargo did
/// not), from the workspace root: like the README's `cargo run --bin
/// ankle-daemon`, it selects the workspace's default members, so cargo
/// resolves the same features for both and the emulator's build reuses every
/// dependency the daemon's built (`-p ankle-emulator` would resolve them for
/// the emulator alone and rebuild part of the graph).
fn build_under_cargo(exe: &Path) -> anyhow::Result<()> {
    let (Some(cargo), Some(manifest_dir)) = (
        std::env::var_os("CARGO"),
        std::env::var_os("CARGO_MANIFEST_DIR"),
    ) else {
        return Ok(());
    };
    let release = exe
        .parent()
        .and_then(Path::file_name)
        .is_some_and(|d| d == "release");
    let mut cmd = std::process::Command::new(cargo);
    let root = Path::new(&manifest_dir).join("../..");
    cmd.args(["build", "--bin", "ankle-emulator"])
        .current_dir(root);
    if release {
        cmd.arg("--release");
    }
    tracing::info!("building ankle-emulator (started by cargo)");
    let status = cmd
        .status()
        .context("cannot run cargo build --bin ankle-emulator")?;
    if !status.success() {
        bail!("cargo build --bin ankle-emulator failed ({status})");
    }
    Ok(())
}

/// Where the daemon finds the emulated bench.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum EmulatorLink {
    /// The PTY's slave side (symlink), a serial device for the link.
    Pty(PathBuf),
    /// The emulator's loopback TCP listener (a realtime `serve`).
    Tcp(SocketAddr),
}

impl EmulatorSpec {
    /// A realtime `serve` child: real-time priority and a TCP link.
    fn is_realtime_serve(&self) -> bool {
        self.mode == EmulatorMode::Serve && self.speed == EmulateSpeed::Realtime
    }

    /// Whether the child serves its link on loopback TCP (a realtime
    /// `serve`, the PIL bench) rather than on a PTY.
    fn uses_tcp(&self) -> bool {
        self.is_realtime_serve() || matches!(self.mode, EmulatorMode::Pil { .. })
    }
}

/// Start the emulator and keep it running until `stop` turns true. Returns
/// once the first instance has its link ready, with where that link is (a
/// restarted emulator listens on the same address).
pub async fn supervise_emulator(
    spec: EmulatorSpec,
    mut stop: watch::Receiver<bool>,
) -> anyhow::Result<(tokio::task::JoinHandle<()>, EmulatorLink)> {
    let (first, link) = start(&spec, None).await?;
    let again = link.clone();
    let task = tokio::spawn(async move {
        let mut child = first;
        loop {
            tokio::select! {
                status = child.wait() => {
                    tracing::warn!(?status, "ankle-emulator exited; restarting in 1 s");
                }
                _ = stop.changed() => {
                    let _ = child.kill().await;
                    return;
                }
            }
            tokio::time::sleep(Duration::from_secs(1)).await;
            if *stop.borrow() {
                return;
            }
            match start(&spec, Some(&again)).await {
                Ok((c, _)) => child = c,
                Err(e) => {
                    tracing::error!("cannot restart ankle-emulator: {e:#}");
                    return;
                }
            }
        }
    });
    Ok((task, link))
}

/// Start one emulator; `previous` is the link of the instance it replaces.
async fn start(
    spec: &EmulatorSpec,
    previous: Option<&EmulatorLink>,
) -> anyhow::Result<(Child, EmulatorLink)> {
    let mut cmd = Command::new(&spec.bin);
    cmd.args(spec.mode.args());
    let realtime = spec.is_realtime_serve();
    let tcp = spec.uses_tcp();
    if tcp {
        let addr = match previous {
            Some(EmulatorLink::Tcp(addr)) => addr.to_string(),
            _ => "127.0.0.1:0".to_owned(),
        };
        cmd.arg("--tcp").arg(addr);
    } else {
        // A link left by a previous emulator would point at a dead PTY.
        let _ = tokio::fs::remove_file(&spec.link_path).await;
        cmd.arg("--link").arg(&spec.link_path);
    }
    cmd.arg("--speed")
        .arg(spec.speed.as_arg())
        .arg("--exit-with-parent")
        .args(&spec.extra_args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .kill_on_drop(true);
    let mut child = if realtime {
        spawn_real_time(&mut cmd, EMULATOR_RT_PRIORITY)
    } else {
        cmd.spawn()
    }
    .with_context(|| format!("cannot start {}", spec.bin.display()))?;
    forward_lines(child.stderr.take().map(BufReader::new), "stderr");
    if tcp {
        let addr = listening_on(child.stdout.take()).await?;
        tracing::info!(link = %addr, "emulated bench started (TCP)");
        return Ok((child, EmulatorLink::Tcp(addr)));
    }
    forward_lines(child.stdout.take().map(BufReader::new), "stdout");
    for _ in 0..200 {
        if tokio::fs::symlink_metadata(&spec.link_path).await.is_ok() {
            tracing::info!(link = %spec.link_path.display(), "emulated bench started");
            return Ok((child, EmulatorLink::Pty(spec.link_path.clone())));
        }
        if let Some(status) = child.try_wait()? {
            bail!("ankle-emulator exited at start ({status})");
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    bail!(
        "ankle-emulator did not create {} within 10 s",
        spec.link_path.display()
    )
}

/// Spawn `cmd` from a short-lived thread under `SCHED_FIFO` at `priority`:
/// the child inherits the policy of the thread that forks it (for all of its
/// threads). Refused by the OS, the child is started at the normal policy
/// and a warning says so.
fn spawn_real_time(cmd: &mut Command, priority: u8) -> std::io::Result<Child> {
    let runtime = tokio::runtime::Handle::current();
    let spawned = std::thread::scope(|scope| {
        scope
            .spawn(|| {
                // The child's exit is reaped by this runtime.
                let _entered = runtime.enter();
                let scheduling = raise_current_thread(priority);
                (cmd.spawn(), scheduling)
            })
            .join()
    });
    match spawned {
        Ok((child, scheduling)) => {
            match &scheduling {
                Scheduling::Fifo { .. } => tracing::info!("ankle-emulator: {scheduling}"),
                Scheduling::Normal { .. } => tracing::warn!(
                    "ankle-emulator: {scheduling}; its watchdog may trip on a loaded machine"
                ),
            }
            child
        }
        Err(_) => Err(std::io::Error::other("the spawning thread panicked")),
    }
}

/// The address a `serve --tcp` child listens on: the first line it prints
/// (within 10 s); the rest of its stdout is forwarded to the log.
async fn listening_on(stdout: Option<ChildStdout>) -> anyhow::Result<SocketAddr> {
    let mut out = BufReader::new(stdout.context("no stdout of ankle-emulator")?);
    let mut first = String::new();
    tokio::time::timeout(Duration::from_secs(10), out.read_line(&mut first))
        .await
        .context("ankle-emulator did not say where it listens within 10 s")?
        .context("reading ankle-emulator's stdout")?;
    let addr = first
        .trim()
        .parse()
        .with_context(|| format!("ankle-emulator's first line is not an address: {first:?}"))?;
    forward_lines(Some(out), "stdout");
    Ok(addr)
}

fn forward_lines<R: tokio::io::AsyncBufRead + Unpin + Send + 'static>(
    stream: Option<R>,
    which: &'static str,
) {
    let Some(stream) = stream else { return };
    tokio::spawn(async move {
        let mut lines = stream.lines();
        while let Ok(Some(line)) = lines.next_line().await {
            tracing::info!(target: "ankle_emulator", stream = which, "{line}");
        }
    });
}
