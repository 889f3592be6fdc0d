//! The bench link's receiver (UART0 → a RAM ring).

use crate::hw::Uart;

/// Bytes from the host held in RAM until the firmware handles them (between
/// control periods): room for about a hundred heartbeats or a few point
/// chunks.
pub const HOST_RX_BYTES: usize = 2048;

/// The bench link's receiver: UART0's 16-byte FIFO emptied into a RAM ring
/// whenever the firmware waits (for the plant, see
/// [`crate::plant::PlantLink::await_go`]) or reads — what the STM32 board's
/// ring-buffered DMA receiver does in hardware. Without it the host's bytes
/// would move only 16 at a time, once per control period: a heartbeat
/// (about 20 bytes) took two periods, and when periods slowed down (a loaded
/// machine, the plant holding `Sense` for the host's acknowledgements) the
/// host's frames queued up in the terminal, their answers came late, the
/// acknowledgements that pace the plant came later still — the PIL bench
/// crawled and the host declared the link lost.
///
/// Nothing is dropped: when the ring is full the FIFO stays full and QEMU
/// keeps the rest in its terminal (flow control back to the host).
pub struct HostRx {
    uart: Uart,
    ring: heapless::Deque<u8, HOST_RX_BYTES>,
    /// Bytes taken from the UART since boot (wraps).
    pub received: u32,
}

impl core::fmt::Debug for HostRx {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("HostRx")
            .field("uart", &self.uart)
            .field("held", &self.ring.len())
            .finish()
    }
}

impl HostRx {
    /// The receiver of `uart` (initialised by `main`).
    pub fn new(uart: Uart) -> Self {
        Self {
            uart,
            ring: heapless::Deque::new(),
            received: 0,
        }
    }

    /// Move what the UART holds into the ring, as far as there is room;
    /// returns whether the ring is full.
    pub fn pump(&mut self) -> bool {
        while !self.ring.is_full() {
            let Some(byte) = self.uart.try_read() else {
                break;
            };
            // Cannot fail: the ring is not full.
            let _ = self.ring.push_back(byte);
            self.received = self.received.wrapping_add(1);
        }
        self.ring.is_full()
    }

    /// Whether bytes from the host wait in the ring.
    pub fn has_bytes(&self) -> bool {
        !self.ring.is_empty()
    }

    /// The next byte from the host, if one has arrived.
    pub fn next_byte(&mut self) -> Option<u8> {
        self.pump();
        self.ring.pop_front()
    }
}
