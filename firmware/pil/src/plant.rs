//! The plant link (UART1): lockstep requests to `ankle-emulator plant`.

use ankle_protocol::plant_link::{McuToPlant, PLANT_LINK_MAX_FRAME_LEN, PlantToMcu};
use ankle_protocol::{FrameDecoder, SeqCounter, encode_frame};

use crate::hw::{self, Uart};
use crate::host_rx::HostRx;

/// Wake-ups of the plant-link wait without a byte after which the plant
/// counts as gone and the firmware ends QEMU (semihosting exit). Each
/// wake-up without a byte is a SysTick wrap, 84 ms of virtual time (with
/// `-icount` sleep, about as much wall time while the CPU sleeps): a plant
/// answers within a millisecond, so 120 of them (≈ 10 s) only pass when the
/// plant process died and QEMU would otherwise run on as an orphan.
const PLANT_SILENT_WAKEUPS: u32 = 120;

/// The firmware's end of the plant link.
#[derive(Debug)]
pub struct PlantLink {
    uart: Uart,
    decoder: FrameDecoder<PlantToMcu, PLANT_LINK_MAX_FRAME_LEN>,
    seq: SeqCounter,
    /// The bench link's receiver, kept draining while the plant is awaited.
    pub host_rx: HostRx,
}

impl PlantLink {
    /// The link on `uart` (initialised); `host_rx` is drained while the
    /// plant is awaited.
    pub fn new(uart: Uart, host_rx: HostRx) -> Self {
        uart.init();
        Self {
            uart,
            decoder: FrameDecoder::new(),
            seq: SeqCounter::new(),
            host_rx,
        }
    }

    /// Send `msg` and wait for the plant's one reply.
    pub fn request(&mut self, msg: McuToPlant) -> PlantToMcu {
        let mut buf = [0u8; PLANT_LINK_MAX_FRAME_LEN];
        if let Ok(frame) = encode_frame(&self.seq.envelope(msg), &mut buf) {
            self.uart.write_all(frame);
        }
        let mut silent = 0u32;
        let _ = hw::systick_wrapped();
        let reply = loop {
            match self.uart.try_read() {
                Some(byte) => {
                    silent = 0;
                    if let Some(Ok(envelope)) = self.decoder.feed(byte) {
                        break envelope.msg;
                    }
                }
                None => {
                    // The host's bytes go on arriving while the plant is
                    // awaited: into RAM with them (they are handled between
                    // periods), so that they never wait in UART0's FIFO.
                    // Only a full ring keeps UART0 from ending the WFI.
                    if self.host_rx.pump() {
                        hw::UART0.mute();
                    }
                    // Drained: UART0's request line is low, its pending bit may go.
                    hw::UART0.unpend();
                    self.uart.wait();
                    if self.uart.try_read_pending() || !hw::systick_wrapped() {
                        continue;
                    }
                    silent += 1;
                    if silent >= PLANT_SILENT_WAKEUPS {
                        hw::exit_plant_gone();
                    }
                }
            }
        };
        hw::UART0.unmute();
        reply
    }
}
