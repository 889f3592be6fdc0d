//! UART1, the plant link's doorbell.

use std::io::Write;
use std::os::unix::net::UnixStream;
use std::sync::{Arc, Condvar, Mutex};
use std::time::Instant;

/// UART1, the plant link's doorbell: one byte ends the firmware's sleep
/// after a `Wait` — when the pacing lets the period start
/// ([`MAX_HOLD`](super::MAX_HOLD) at the latest), or at once when the
/// host's bytes arrive ([`super::inbox::HostInbox`]). A request from the firmware cancels a ring not yet sent
/// (the firmware is awake); a ring that crosses a request only makes the
/// firmware ask once more.
pub(super) struct Doorbell {
    due: Mutex<Option<Instant>>,
    changed: Condvar,
}

impl Doorbell {
    /// The doorbell on `uart1`, rung by a thread of its own.
    pub(super) fn start(mut uart1: UnixStream) -> Arc<Self> {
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
    pub(super) fn ring_at(&self, at: Instant) {
        *self.due.lock().unwrap_or_else(|e| e.into_inner()) = Some(at);
        self.changed.notify_one();
    }

    /// The firmware is awake: no ring due.
    pub(super) fn cancel(&self) {
        *self.due.lock().unwrap_or_else(|e| e.into_inner()) = None;
    }
}
