//! The QEMU child: started in the link directory with the PIL firmware,
//! its UART1 socket accepted, its exit noticed, killed at the end.

use std::io::{BufRead, BufReader, ErrorKind, Read};
use std::os::unix::net::{UnixListener, UnixStream};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use serde_json::json;

use super::link_dir::LinkDir;
use super::{PlantArgs, event};

/// The QEMU child, killed when this process ends (normally, or because its
/// parent died).
pub(super) type QemuSlot = Arc<Mutex<Option<Child>>>;

pub(super) fn kill_qemu(slot: &QemuSlot) {
    if let Ok(mut guard) = slot.lock()
        && let Some(child) = guard.as_mut()
    {
        let _ = child.kill();
        let _ = child.wait();
    }
}

/// QEMU's connection to `listener` (it connects at start-up), within 10 s.
pub(super) fn accept_from_qemu(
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

/// Start QEMU in `dir` with UART1 connecting to its socket `doorbell`
/// (UART0 unconnected: the bench link goes through the plant); QEMU's
/// output becomes `firmware` events.
pub(super) fn start_qemu(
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

pub(super) fn qemu_exited(slot: &QemuSlot) -> bool {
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
