//! The plant link (UART1): lockstep requests to `ankle-emulator plant`.

use ankle_protocol::plant_link::{McuToPlant, PLANT_LINK_MAX_FRAME_LEN, PlantToMcu};
use ankle_protocol::{FrameDecoder, SeqCounter, encode_frame};

use crate::hw::{self, Uart};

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
}

impl PlantLink {
    /// The link on `uart` (initialised).
    pub fn new(uart: Uart) -> Self {
        uart.init();
        Self {
            uart,
            decoder: FrameDecoder::new(),
            seq: SeqCounter::new(),
        }
    }

    /// Send `msg` and wait for the plant's one reply.
    pub fn request(&mut self, msg: McuToPlant) -> PlantToMcu {
        let mut buf = [0u8; PLANT_LINK_MAX_FRAME_LEN];
        if let Ok(frame) = encode_frame(&self.seq.envelope(msg), &mut buf) {
            self.uart.write_all(frame);
        }
        let mut silent = 0u32;
        // Host bytes waiting on UART0 must not end every WFI while the plant
        // is awaited (they are handled between periods).
        hw::UART0.mute();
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
