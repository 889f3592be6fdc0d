//! The bench link's receiver: the host's bytes, held in RAM until the
//! firmware handles them (between control periods).

/// Room for about a hundred heartbeats or a few point chunks.
pub const HOST_RX_BYTES: usize = 2048;

/// The host's bytes as the plant passes them on: appended to its replies
/// ([`crate::plant::PlantLink::request`]), never more than the room this
/// ring announces in each request — what the STM32 board's ring-buffered
/// DMA receiver does in hardware. Nothing is dropped: while the ring is
/// full the plant keeps the host's bytes (and the host waits on its link).
pub struct HostRx {
    ring: heapless::Deque<u8, HOST_RX_BYTES>,
}

impl core::fmt::Debug for HostRx {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("HostRx")
            .field("held", &self.ring.len())
            .finish()
    }
}

impl HostRx {
    /// An empty receiver.
    pub fn new() -> Self {
        Self {
            ring: heapless::Deque::new(),
        }
    }

    /// Free bytes of the ring (what the plant may send).
    pub fn room(&self) -> usize {
        HOST_RX_BYTES - self.ring.len()
    }

    /// Take `bytes` (at most [`HostRx::room`]; any excess is a plant fault
    /// and dropped).
    pub fn extend(&mut self, bytes: &[u8]) {
        for &byte in bytes {
            if self.ring.push_back(byte).is_err() {
                return;
            }
        }
    }

    /// The next byte from the host, if one has arrived.
    pub fn next_byte(&mut self) -> Option<u8> {
        self.ring.pop_front()
    }
}
