//! The bench link's two sides: the firmware's frames (the `mcu-to-host`
//! FIFO) to the host, the host's bytes to the [`HostInbox`] — on a
//! pseudo-terminal or a loopback TCP listener.

use std::fs::File;
use std::io::{ErrorKind, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::Context;
use serialport::{SerialPort, TTYPort};

use super::inbox::HostInbox;

/// The bench link on TCP: one host at a time (a new connection replaces the
/// old one, as a re-plugged serial cable). The firmware's frames
/// (`from_mcu`) go to the host connected (none connected: they are lost, as
/// on an unplugged line); the host's bytes go to the `inbox`.
pub(super) fn serve_tcp(
    listener: TcpListener,
    from_mcu: File,
    inbox: Arc<HostInbox>,
    to_host: Arc<BridgeCounters>,
    to_mcu: Arc<BridgeCounters>,
) -> anyhow::Result<()> {
    let current: Arc<Mutex<Option<TcpStream>>> = Arc::new(Mutex::new(None));
    let host = current.clone();
    pump(from_mcu, to_host, move |bytes| {
        let mut guard = host.lock().unwrap_or_else(|e| e.into_inner());
        let Some(stream) = guard.as_mut() else {
            return Some(0);
        };
        if stream.write_all(bytes).is_ok() {
            Some(bytes.len())
        } else {
            *guard = None;
            Some(0)
        }
    })?;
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
pub(super) struct BridgeCounters {
    /// Bytes copied.
    pub(super) bytes: AtomicU64,
    /// Time spent waiting for the receiving terminal to take bytes, µs.
    pub(super) blocked_us: AtomicU64,
}

/// A byte stream the bench-link bridge copies between (the firmware's FIFO,
/// the host's pseudo-terminal).
pub(super) trait BridgeEnd: Read + Write + Send + 'static {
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

/// Whether an I/O error only means "try again" (a timeout on a terminal).
fn retry(e: &std::io::Error) -> bool {
    matches!(
        e.kind(),
        ErrorKind::TimedOut | ErrorKind::WouldBlock | ErrorKind::Interrupted
    )
}

/// On a thread of its own: read `from` for ever (the end of a file — a FIFO
/// without a writer: QEMU gone, or the firmware reset and not back yet —
/// and timeouts are waited out) and give each chunk to `deliver`, counting
/// the bytes it passed on and the time it waited; `None` from `deliver`
/// ends the thread.
fn pump(
    mut from: impl BridgeEnd,
    counters: Arc<BridgeCounters>,
    mut deliver: impl FnMut(&[u8]) -> Option<usize> + Send + 'static,
) -> anyhow::Result<()> {
    from.set_io_timeout(Duration::from_millis(100))?;
    std::thread::spawn(move || {
        let mut buf = [0u8; 512];
        loop {
            match from.read(&mut buf) {
                Ok(0) => std::thread::sleep(Duration::from_millis(1)),
                Ok(n) => {
                    let started = Instant::now();
                    let Some(passed) = deliver(&buf[..n]) else {
                        return;
                    };
                    counters.bytes.fetch_add(passed as u64, Ordering::Relaxed);
                    let waited = started.elapsed().as_micros() as u64;
                    if waited > 1_000 {
                        counters.blocked_us.fetch_add(waited, Ordering::Relaxed);
                    }
                }
                Err(e) if retry(&e) => {}
                Err(_) => std::thread::sleep(Duration::from_millis(10)),
            }
        }
    });
    Ok(())
}

/// Copy every byte from `from` to `to` on a thread of its own. A full
/// terminal buffer (a slow reader) times the write out: wait and go on,
/// never drop or give up.
pub(super) fn bridge(
    from: impl BridgeEnd,
    mut to: impl BridgeEnd,
    counters: Arc<BridgeCounters>,
) -> anyhow::Result<()> {
    to.set_io_timeout(Duration::from_millis(100))?;
    pump(from, counters, move |bytes| {
        let mut rest = bytes;
        while !rest.is_empty() {
            match to.write(rest) {
                Ok(k) => rest = &rest[k..],
                Err(e) if retry(&e) => {}
                Err(_) => return None,
            }
        }
        Some(bytes.len())
    })
}

/// Copy the host's bytes from its pseudo-terminal to the `inbox`, on a
/// thread of its own.
pub(super) fn from_host(
    host: TTYPort,
    inbox: Arc<HostInbox>,
    counters: Arc<BridgeCounters>,
) -> anyhow::Result<()> {
    pump(host, counters, move |bytes| {
        inbox.push(bytes);
        Some(bytes.len())
    })
}

pub(super) fn make_symlink(target: &Path, link: &Path) -> anyhow::Result<()> {
    match std::fs::remove_file(link) {
        Ok(()) => {}
        Err(e) if e.kind() == ErrorKind::NotFound => {}
        Err(e) => return Err(e).with_context(|| format!("removing {}", link.display())),
    }
    std::os::unix::fs::symlink(target, link)
        .with_context(|| format!("linking {} to {}", link.display(), target.display()))
}
