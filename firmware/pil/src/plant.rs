//! The plant link: lockstep requests to `ankle-emulator plant`, which also
//! carries the bench link (the firmware sees no UART of the host's).
//!
//! * Data: FIFOs of the plant's working directory, through semihosting
//!   ([`HostFile`]), one host call per record and direction:
//!   - `mcu-to-plant`: requests, each `room: u16 LE` (free bytes of the
//!     host receiver, [`HostRx::room`]) then the COBS frame;
//!   - `plant-to-mcu`: replies, each the COBS frame, then `n: u16 LE` and
//!     `n ≤ room` bytes from the host;
//!   - `mcu-to-host`: the bench link's outgoing frames, which the plant
//!     passes on to the host.
//!
//!   QEMU's UARTs move one byte per round of its I/O thread, each round a
//!   few system calls and a wake-up of the vCPU: at a few bytes per control
//!   period that was most of a period's wall time.
//! * Wake-up: UART1. The plant answers every request at once (a blocked
//!   semihosting read would hold QEMU's big lock); when its pacing holds a
//!   period it answers `Wait` and later sends one byte on UART1, the
//!   doorbell — when the period may start, or when the host's bytes arrive —
//!   which ends the firmware's WFI ([`PlantLink::await_go`]).

use ankle_protocol::plant_link::{
    HOST_BYTES_PER_REPLY, HOST_OUT_FIFO, McuToPlant, PLANT_LINK_MAX_FRAME_LEN, PlantToMcu,
    REPLIES_FIFO, REQUESTS_FIFO,
};
use ankle_protocol::{FrameDecoder, SeqCounter, encode_frame};

use crate::host_rx::HostRx;
use crate::hw::{self, HostFile, Uart};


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
        let open = |name: &'static core::ffi::CStr, write: bool| {
            HostFile::open(name.to_bytes_with_nul(), write).unwrap_or_else(|| hw::exit_plant_gone())
        };
        let requests = open(REQUESTS_FIFO, true);
        let to_host = open(HOST_OUT_FIFO, true);
        let replies = open(REPLIES_FIFO, false);
        Self {
            requests,
            to_host,
            replies,
        }
    }
}

/// Where the reading of a reply record is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Part {
    /// The COBS frame.
    Frame,
    /// The host byte count (`u16` LE), so many bytes of it read.
    Count(u8),
    /// The host bytes, so many left.
    Host(usize),
}

/// The firmware's end of the plant link.
#[derive(Debug)]
pub struct PlantLink {
    requests: HostFile,
    replies: HostFile,
    /// Bytes read from `replies` and not consumed yet (`[at..len]`).
    buf: [u8; PLANT_LINK_MAX_FRAME_LEN + 2 + HOST_BYTES_PER_REPLY],
    at: usize,
    len: usize,
    doorbell: Uart,
    decoder: FrameDecoder<PlantToMcu, PLANT_LINK_MAX_FRAME_LEN>,
    seq: SeqCounter,
    /// The host's bytes, as the replies bring them.
    pub host_rx: HostRx,
    /// The reply due to a request sent by [`PlantLink::post`], not read yet.
    posted: Option<PlantToMcu>,
    /// Request records not written yet: a posted one goes with the next.
    out: heapless::Vec<u8, { 2 * (2 + PLANT_LINK_MAX_FRAME_LEN) }>,
}

impl PlantLink {
    /// The link on the plant's `requests` and `replies`, its doorbell on
    /// `doorbell` (UART1, initialised here).
    pub fn new(requests: HostFile, replies: HostFile, doorbell: Uart) -> Self {
        doorbell.init();
        Self {
            requests,
            replies,
            buf: [0; PLANT_LINK_MAX_FRAME_LEN + 2 + HOST_BYTES_PER_REPLY],
            at: 0,
            len: 0,
            doorbell,
            decoder: FrameDecoder::new(),
            seq: SeqCounter::new(),
            host_rx: HostRx::new(),
            posted: None,
            out: heapless::Vec::new(),
        }
    }

    /// Read from the replies FIFO if nothing is left of the last read
    /// (waiting for the plant's write).
    fn fill(&mut self) {
        if self.at == self.len {
            self.at = 0;
            self.len = self.replies.read(&mut self.buf);
            if self.len == 0 {
                hw::exit_plant_gone();
            }
        }
    }

    /// The next byte of the replies FIFO.
    fn next_reply_byte(&mut self) -> u8 {
        self.fill();
        let byte = self.buf[self.at];
        self.at += 1;
        byte
    }

    /// Send `msg` and wait for the plant's one reply (answered at once);
    /// the host's bytes that came with it go to [`PlantLink::host_rx`]. A
    /// posted request's reply is read first (the plant answers in order).
    pub fn request(&mut self, msg: McuToPlant) -> PlantToMcu {
        let room = self.host_rx.room().min(HOST_BYTES_PER_REPLY) as u16;
        self.queue(msg, room);
        self.read_posted();
        self.read_reply()
    }

    /// Send `msg` with the next [`PlantLink::request`], in the same write,
    /// whose wait then also reads its reply, which must be `expect`: one
    /// write and one wait for two exchanges (`Actuate`, whose reply the
    /// firmware knows beforehand, then the next `Sense`). It announces no
    /// room, so the host's bytes come with the next reply only.
    pub fn post(&mut self, msg: McuToPlant, expect: PlantToMcu) {
        self.read_posted();
        self.queue(msg, 0);
        self.posted = Some(expect);
    }

    /// Write what is queued and read the reply to a posted request (also
    /// before a reset: a reply left in the FIFO would be read as the next
    /// boot's); any other than the one expected ends QEMU (the plant broke
    /// the contract).
    pub fn read_posted(&mut self) {
        self.write_out();
        if let Some(expect) = self.posted.take()
            && self.read_reply() != expect
        {
            hw::exit_plant_gone();
        }
    }

    /// Add `msg`'s record (`room`, then the frame) to those not written yet.
    fn queue(&mut self, msg: McuToPlant, room: u16) {
        let mut record = [0u8; 2 + PLANT_LINK_MAX_FRAME_LEN];
        record[..2].copy_from_slice(&room.to_le_bytes());
        let Ok(frame) = encode_frame(&self.seq.envelope(msg), &mut record[2..]) else {
            hw::exit_plant_gone();
        };
        let len = 2 + frame.len();
        // Room for two records: at most one posted one waits.
        if self.out.extend_from_slice(&record[..len]).is_err() {
            hw::exit_plant_gone();
        }
    }

    /// Write the records not written yet, in one host call.
    fn write_out(&mut self) {
        if !self.out.is_empty() && !self.requests.write_all(&self.out) {
            hw::exit_plant_gone();
        }
        self.out.clear();
    }

    /// The next reply record: its message, its host bytes to [`PlantLink::host_rx`].
    fn read_reply(&mut self) -> PlantToMcu {
        let mut part = Part::Frame;
        let mut reply = None;
        let mut count = [0u8; 2];
        loop {
            match part {
                Part::Frame => {
                    let byte = self.next_reply_byte();
                    if let Some(Ok(envelope)) = self.decoder.feed(byte) {
                        reply = Some(envelope.msg);
                        part = Part::Count(0);
                    }
                }
                Part::Count(i) => {
                    count[usize::from(i)] = self.next_reply_byte();
                    part = if i == 0 {
                        Part::Count(1)
                    } else {
                        Part::Host(usize::from(u16::from_le_bytes(count)))
                    };
                }
                Part::Host(0) => break,
                Part::Host(left) => {
                    self.fill();
                    let take = left.min(self.len - self.at);
                    self.host_rx.extend(&self.buf[self.at..self.at + take]);
                    self.at += take;
                    part = Part::Host(left - take);
                }
            }
        }
        match reply {
            Some(reply) => reply,
            None => hw::exit_plant_gone(),
        }
    }

    /// After a `Wait`: sleep until the plant rings the doorbell (its pacing
    /// lets the period start, the host's bytes arrived, or a millisecond
    /// passed) or SysTick wraps (84 ms of virtual time; with `-icount`
    /// sleep about as much wall time while the CPU sleeps). The caller then
    /// asks the plant again: if the plant process died, that request fails
    /// (its FIFO has no reader) and the firmware ends QEMU instead of running
    /// on as an orphan.
    pub fn await_go(&mut self) {
        let _ = hw::systick_wrapped();
        loop {
            let mut rung = false;
            while self.doorbell.try_read().is_some() {
                rung = true;
            }
            if rung {
                return;
            }
            self.doorbell.wait();
            if !self.doorbell.try_read_pending() && hw::systick_wrapped() {
                return;
            }
        }
    }
}
