//! The plant link: lockstep requests to `ankle-emulator plant`.
//!
//! * Data: FIFOs of the plant's working directory, through semihosting
//!   ([`HostFile`]): `mcu-to-plant` (requests) and `plant-to-mcu` (replies),
//!   one host call per frame and direction; and `mcu-to-host`, the bench
//!   link's outgoing frames, which the plant passes on to the host
//!   (UART0's transmitter would cost QEMU a host `sendmsg` and a wake-up of
//!   the plant per byte, most of a period's wall time).
//! * Wake-up: UART1. The plant answers every request at once (a blocked
//!   semihosting read would hold QEMU's big lock, and with it UART0's
//!   bytes); when its pacing holds a period it answers `Wait` and later
//!   sends one byte on UART1, the doorbell, which ends the firmware's WFI
//!   ([`PlantLink::await_go`]).

use ankle_protocol::plant_link::{McuToPlant, PLANT_LINK_MAX_FRAME_LEN, PlantToMcu};
use ankle_protocol::{FrameDecoder, SeqCounter, encode_frame};

use crate::host_rx::HostRx;
use crate::hw::{self, HostFile, Uart};

/// Wake-ups without a doorbell, a host byte or a request answered after
/// which the plant counts as gone and the firmware ends QEMU (semihosting
/// exit). Each such wake-up is a SysTick wrap, 84 ms of virtual time (with
/// `-icount` sleep, about as much wall time while the CPU sleeps): the plant
/// rings within a millisecond, so 120 of them (≈ 10 s) only pass when the
/// plant process died and QEMU would otherwise run on as an orphan.
const PLANT_SILENT_WAKEUPS: u32 = 120;

/// The plant's FIFOs, opened in the order the plant expects: the two the
/// plant reads first (it has them open already, so these opens return at
/// once), then the replies, whose open waits until the plant writes it.
#[derive(Debug)]
pub struct PlantFiles {
    /// The firmware's requests (`mcu-to-plant`).
    pub requests: HostFile,
    /// The bench link's outgoing frames (`mcu-to-host`).
    pub to_host: HostFile,
    /// The plant's replies (`plant-to-mcu`).
    pub replies: HostFile,
}

impl PlantFiles {
    /// Open the three (the firmware ends QEMU if the plant has none).
    pub fn open() -> Self {
        let open = |name: &'static [u8], write: bool| {
            HostFile::open(name, write).unwrap_or_else(|| hw::exit_plant_gone())
        };
        let requests = open(b"mcu-to-plant\0", true);
        let to_host = open(b"mcu-to-host\0", true);
        let replies = open(b"plant-to-mcu\0", false);
        Self {
            requests,
            to_host,
            replies,
        }
    }
}

/// The firmware's end of the plant link.
#[derive(Debug)]
pub struct PlantLink {
    requests: HostFile,
    replies: HostFile,
    /// Bytes read from `replies` and not decoded yet (`[at..len]`).
    buf: [u8; PLANT_LINK_MAX_FRAME_LEN],
    at: usize,
    len: usize,
    doorbell: Uart,
    decoder: FrameDecoder<PlantToMcu, PLANT_LINK_MAX_FRAME_LEN>,
    seq: SeqCounter,
    /// The bench link's receiver, kept draining while the plant is awaited.
    pub host_rx: HostRx,
}

impl PlantLink {
    /// The link on the plant's `requests` and `replies`, its doorbell on
    /// `doorbell` (UART1, initialised here); `host_rx` is drained while the
    /// plant is awaited.
    pub fn new(requests: HostFile, replies: HostFile, doorbell: Uart, host_rx: HostRx) -> Self {
        doorbell.init();
        Self {
            requests,
            replies,
            buf: [0; PLANT_LINK_MAX_FRAME_LEN],
            at: 0,
            len: 0,
            doorbell,
            decoder: FrameDecoder::new(),
            seq: SeqCounter::new(),
            host_rx,
        }
    }

    /// Send `msg` and wait for the plant's one reply (answered at once).
    pub fn request(&mut self, msg: McuToPlant) -> PlantToMcu {
        let mut frame = [0u8; PLANT_LINK_MAX_FRAME_LEN];
        if let Ok(frame) = encode_frame(&self.seq.envelope(msg), &mut frame)
            && !self.requests.write_all(frame)
        {
            hw::exit_plant_gone();
        }
        loop {
            if self.at == self.len {
                self.at = 0;
                self.len = self.replies.read(&mut self.buf);
                if self.len == 0 {
                    hw::exit_plant_gone();
                }
            }
            while self.at < self.len {
                let byte = self.buf[self.at];
                self.at += 1;
                if let Some(Ok(envelope)) = self.decoder.feed(byte) {
                    return envelope.msg;
                }
            }
        }
    }

    /// After a `Wait`: sleep until the plant rings the doorbell (its pacing
    /// lets the period start, or a millisecond passed) or, if `host`, the
    /// host's bytes arrive, whichever comes first. The host's bytes go into
    /// RAM as they come, so that they never wait in UART0's FIFO.
    pub fn await_go(&mut self, host: bool) {
        let mut silent = 0u32;
        let _ = hw::systick_wrapped();
        loop {
            let mut rung = false;
            while self.doorbell.try_read().is_some() {
                rung = true;
            }
            self.host_rx.pump();
            if rung || (host && self.host_rx.has_bytes()) {
                return;
            }
            // Drained: both request lines are low, their pending bits may go.
            hw::UART0.unpend();
            self.doorbell.wait();
            if self.doorbell.try_read_pending() || !hw::systick_wrapped() {
                continue;
            }
            silent += 1;
            if silent >= PLANT_SILENT_WAKEUPS {
                hw::exit_plant_gone();
            }
        }
    }
}
