//! The host's bytes on their way to the firmware.

use std::collections::VecDeque;
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::Instant;

use super::doorbell::Doorbell;

/// The host's bytes on their way to the firmware, which takes them with the
/// plant's replies (as many as the room its request announced). While the
/// firmware sleeps after a `Wait`, bytes that arrive ring the doorbell.
/// Bounded: a host that sends faster than the firmware takes waits.
pub(super) struct HostInbox {
    state: Mutex<InboxState>,
    room: Condvar,
    doorbell: Arc<Doorbell>,
}

#[derive(Default)]
struct InboxState {
    bytes: VecDeque<u8>,
    /// The firmware sleeps until the doorbell (its last reply was `Wait`).
    firmware_waiting: bool,
}

/// Most host bytes the inbox holds before the host's link waits.
const INBOX_BYTES: usize = 8192;

impl HostInbox {
    pub(super) fn new(doorbell: Arc<Doorbell>) -> Arc<Self> {
        Arc::new(Self {
            state: Mutex::new(InboxState::default()),
            room: Condvar::new(),
            doorbell,
        })
    }

    fn lock(&self) -> MutexGuard<'_, InboxState> {
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Add the host's `bytes`, waiting while the inbox is full.
    pub(super) fn push(&self, bytes: &[u8]) {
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
    pub(super) fn firmware_awake(&self) {
        self.lock().firmware_waiting = false;
        self.doorbell.cancel();
    }

    /// Move at most `room` bytes to `out`; `waiting`: the reply they go
    /// with is `Wait` (bytes that come later ring the doorbell).
    /// Returns whether bytes are left (the firmware must take them soon).
    pub(super) fn take(&self, room: usize, waiting: bool, out: &mut Vec<u8>) -> bool {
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
