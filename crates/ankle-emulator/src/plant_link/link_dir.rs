//! The private directory QEMU runs in: the doorbell's socket and the plant
//! link's FIFOs.

use std::ffi::{CStr, OsStr};
use std::fs::{File, OpenOptions};
use std::os::unix::ffi::OsStrExt;
use std::os::unix::fs::OpenOptionsExt;
use std::os::unix::net::UnixListener;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use ankle_protocol::plant_link::{HOST_OUT_FIFO, REPLIES_FIFO, REQUESTS_FIFO};
use anyhow::{Context, bail};

/// The private directory QEMU runs in: the doorbell's socket and the plant
/// link's three FIFOs (removed when dropped).
pub(super) struct LinkDir(pub(super) PathBuf);

/// The name of one of the plant link's FIFOs (`ankle_protocol::plant_link`).
fn fifo_name(name: &CStr) -> &Path {
    Path::new(OsStr::from_bytes(name.to_bytes()))
}

impl LinkDir {
    pub(super) fn new() -> anyhow::Result<Self> {
        static NEXT: AtomicU64 = AtomicU64::new(0);
        let dir = std::env::temp_dir().join(format!(
            "ankle-plant-{}-{}",
            std::process::id(),
            NEXT.fetch_add(1, Ordering::Relaxed)
        ));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        for fifo in [REQUESTS_FIFO, REPLIES_FIFO, HOST_OUT_FIFO] {
            let path = dir.join(fifo_name(fifo));
            rustix::fs::mkfifoat(
                rustix::fs::CWD,
                &path,
                rustix::fs::Mode::RUSR | rustix::fs::Mode::WUSR,
            )
            .with_context(|| format!("creating the FIFO {}", path.display()))?;
        }
        Ok(Self(dir))
    }

    pub(super) fn socket(&self, name: &str) -> PathBuf {
        self.0.join(format!("{name}.sock"))
    }

    pub(super) fn listen(&self, name: &str) -> anyhow::Result<UnixListener> {
        let path = self.socket(name);
        UnixListener::bind(&path).with_context(|| format!("listening on {}", path.display()))
    }

    /// The read end of the FIFO `name`, opened before QEMU starts (so the
    /// firmware's open for writing does not wait), then made blocking.
    pub(super) fn reader(&self, name: &CStr) -> anyhow::Result<File> {
        let path = self.0.join(fifo_name(name));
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
    /// for reading (within 10 s of QEMU's start, unless `qemu_exited`).
    pub(super) fn replies(&self, qemu_exited: impl Fn() -> bool) -> anyhow::Result<File> {
        let path = self.0.join(fifo_name(REPLIES_FIFO));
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
            if qemu_exited() {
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
