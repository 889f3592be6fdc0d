//! The bench link's outgoing side (the plant's `mcu-to-host` FIFO, see
//! `plant.rs`): frames to the host, with the link faults a host
//! may inject into a virtual bench (corrupt / drop outgoing frames), and the
//! copies of supervisor events and the end-of-run report for the plant.

use ankle_firmware::wire::Outbox;
use ankle_protocol::plant_link::{PlantToMcu, RunReport, TraceEvent};
use ankle_protocol::{Envelope, MAX_FRAME_LEN, McuToHost, McuToPlant, PlantReport, encode_frame};

use crate::hw::{self, HostFile};
use crate::plant::PlantLink;

/// Outgoing-frame faults requested by the host (`CorruptFrames`, `DropFrames`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LinkFaults {
    /// Frames to corrupt (one bit flipped), per million.
    pub corrupt_per_million: u32,
    /// Frames to drop, per million.
    pub drop_per_million: u32,
}

/// Control periods of telemetry gathered into one write at most (at max
/// speed; a period the plant holds, and every frame but telemetry, sends
/// what is gathered at once).
pub const BATCH_PERIODS: u32 = 8;

/// Bytes gathered at most (about twenty telemetry frames).
const BATCH_BYTES: usize = 1024;

/// The outgoing bench link and its fault decisions (xorshift32 from a
/// fixed seed: the same frames are hit on every run of the same sequence).
///
/// Telemetry frames are gathered for up to [`BATCH_PERIODS`] control
/// periods and written in one host call: each write costs QEMU a system
/// call and wakes the plant and then the host — per period, that was a
/// third of a period's wall time at max speed.
#[derive(Debug)]
pub struct BenchOut {
    out: HostFile,
    /// Faults in force.
    pub faults: LinkFaults,
    rng: u32,
    batch: heapless::Vec<u8, BATCH_BYTES>,
    /// Control periods since the batch was last written.
    periods: u32,
}

impl BenchOut {
    /// The link writing to `out`, no faults.
    pub fn new(out: HostFile) -> Self {
        Self {
            out,
            faults: LinkFaults::default(),
            rng: 0x2545_F491,
            batch: heapless::Vec::new(),
            periods: 0,
        }
    }

    /// Write what is gathered.
    pub fn send_batch(&mut self) {
        if !self.batch.is_empty() && !self.out.write_all(&self.batch) {
            hw::exit_plant_gone();
        }
        self.batch.clear();
        self.periods = 0;
    }

    /// A control period ended: write the batch every [`BATCH_PERIODS`].
    pub fn period_done(&mut self) {
        self.periods += 1;
        if self.periods >= BATCH_PERIODS {
            self.send_batch();
        }
    }

    fn next_per_million(&mut self) -> u32 {
        let mut x = self.rng;
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        self.rng = x;
        x % 1_000_000
    }

    fn write_frame(&mut self, envelope: &Envelope<McuToHost>) {
        let mut buf = [0u8; MAX_FRAME_LEN];
        let Ok(frame) = encode_frame(envelope, &mut buf) else {
            return;
        };
        let len = frame.len();
        if self.faults.drop_per_million > 0
            && self.next_per_million() < self.faults.drop_per_million
        {
            return;
        }
        if self.faults.corrupt_per_million > 0
            && self.next_per_million() < self.faults.corrupt_per_million
            && len > 1
        {
            // Flip one bit of the body (never the terminator, never to 0x00).
            let i = self.next_per_million() as usize % (len - 1);
            let flipped = buf[i] ^ (1 << (self.next_per_million() % 8));
            if flipped != 0 {
                buf[i] = flipped;
            }
        }
        if self.batch.len() + len > BATCH_BYTES {
            self.send_batch();
        }
        // Cannot fail: the batch has room for a frame (BATCH_BYTES ≥ MAX_FRAME_LEN).
        let _ = self.batch.extend_from_slice(&buf[..len]);
        if !matches!(envelope.msg, McuToHost::Telemetry(_)) {
            self.send_batch();
        }
    }

    /// An [`Outbox`] for one call into the `Mcu`, at MCU time `now_us`;
    /// its messages go out at [`Sink::flush`] (after the call, so that the
    /// cost of a control step does not include the link).
    pub fn sink<'a>(
        &'a mut self,
        plant: &'a mut PlantLink,
        now_us: u64,
        last_heartbeat_mcu_us: u64,
    ) -> Sink<'a> {
        Sink {
            out: self,
            plant,
            now_us,
            last_heartbeat_mcu_us,
            pending: heapless::Vec::new(),
            plant_io: false,
            run_report: None,
        }
    }
}

/// Messages of one call into the `Mcu`, sent by [`Sink::flush`]: frames to
/// the host; state changes, faults and the end of a run also traced to the
/// plant. The plant's report for `PlantReport` is fetched at once.
pub struct Sink<'a> {
    out: &'a mut BenchOut,
    plant: &'a mut PlantLink,
    now_us: u64,
    last_heartbeat_mcu_us: u64,
    pending: heapless::Vec<Envelope<McuToHost>, PENDING>,
    /// The plant link was used during the call (its step cost is not the MCU's).
    pub plant_io: bool,
    /// The plant's report of the run that is ending (for the end-of-run `Log`).
    run_report: Option<RunReport>,
}

/// Most messages one call into the `Mcu` produces (telemetry, fault, state,
/// plant report, end of run, a reset announcement; several for a command).
const PENDING: usize = 8;

impl Sink<'_> {
    fn trace(&mut self, event: TraceEvent) {
        self.plant.request(McuToPlant::Trace {
            event,
            mcu_time_us: self.now_us,
            last_heartbeat_mcu_time_us: self.last_heartbeat_mcu_us,
        });
    }

    fn emit(&mut self, envelope: &Envelope<McuToHost>) {
        self.out.write_frame(envelope);
        match envelope.msg {
            McuToHost::State(s) => self.trace(TraceEvent::State(s)),
            McuToHost::Fault(f) => self.trace(TraceEvent::Fault(f)),
            McuToHost::RunFinished { samples, reason } => {
                self.trace(TraceEvent::RunFinished { samples, reason });
            }
            _ => {}
        }
    }

    /// Send what the call produced, in order.
    pub fn flush(mut self) {
        let pending = core::mem::take(&mut self.pending);
        for envelope in &pending {
            self.emit(envelope);
        }
    }
}

impl Outbox for Sink<'_> {
    fn send(&mut self, envelope: Envelope<McuToHost>) {
        if let Err(envelope) = self.pending.push(envelope) {
            // More than PENDING in one call: send at once.
            self.emit(&envelope);
            self.plant_io = true;
        }
    }

    fn plant_report(&mut self) -> Option<PlantReport> {
        self.plant_io = true;
        match self.plant.request(McuToPlant::RunEnded {
            stack_peak_bytes: crate::hw::stack_peak_bytes(),
        }) {
            PlantToMcu::Report(r) => {
                self.run_report = Some(r);
                Some(r.plant)
            }
            _ => None,
        }
    }

    /// The instructions per control step of the run on this Cortex-M3
    /// (median / p99 / max of the control and of the recruitment periods),
    /// as the plant summed them up: e.g.
    /// `step instructions ctl 8195/9820/9895 rec 11465/13100/13135`.
    fn end_of_run_log(&mut self) -> Option<heapless::String<{ ankle_protocol::LOG_TEXT_LEN }>> {
        let r = self.run_report.take()?;
        Some(ankle_firmware::step_cost::end_of_run_line(
            "instructions",
            &r.control,
            &r.recruitment,
        ))
    }
}
