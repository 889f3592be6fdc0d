//! The MCU side of the wire protocol, for every platform: [`Mcu`] answers
//! host messages for the control core and turns its control periods into
//! the messages the host receives.
//!
//! The emulator's virtual bench, the processor-in-the-loop binary and the
//! STM32F103 board binary all run this one module; they differ only in
//! their [`crate::Board`] and in what they do with emulator commands
//! ([`Dispatch::Emulator`]). The rules it follows are written down, as a
//! table, in [`state_machine`].
//!
//! Envelope sequence numbers of MCU → host frames are assigned here (so an
//! MCU reset restarts them): every message leaves through [`Outbox::send`]
//! already in its [`Envelope`].

pub mod state_machine;
pub mod telemetry;

use ankle_protocol::{
    self as proto, Capabilities, EmulatorCommand, Envelope, ErrorCode, HelloReply, HostToMcu,
    McuToHost, PlantReport, SeqCounter,
};

use crate::board::Board;
use crate::config::ControlConfig;
use crate::controller::{Controller, StateFlags, StepOutput};
use crate::safety::{BenchState, CommandError, StateChange};
use crate::trajectory::{TABLE_CAPACITY, TablePoint};

/// Where the MCU's messages go (a UART, a PTY, a test's vector).
pub trait Outbox {
    /// Send one message in its envelope.
    fn send(&mut self, envelope: Envelope<McuToHost>);

    /// The plant's figures of the run that is ending, sent as `PlantReport`
    /// just before `RunFinished`: a virtual bench knows them, real hardware
    /// returns `None` (the default).
    fn plant_report(&mut self) -> Option<PlantReport> {
        None
    }

    /// A line about the run that is ending (the PIL firmware: the
    /// instructions its control steps took on the Cortex-M3), sent as an
    /// `Info` `Log` after `PlantReport` and before `RunFinished`, so that the
    /// host files it with the run; `None` (the default): no line.
    fn end_of_run_log(&mut self) -> Option<heapless::String<{ proto::LOG_TEXT_LEN }>> {
        None
    }
}

/// Idle control periods a bench runs after an accepted `ResetPlant`: longer
/// than the core's encoder rate window, so that its history is the rest
/// position and not where the previous run left the ankle. The virtual
/// bench and the PIL firmware run the same settle from this one constant.
pub const SETTLE_PERIODS: usize = crate::pid::RATE_WINDOW_SAMPLES + 4;

impl<F: FnMut(Envelope<McuToHost>)> Outbox for F {
    fn send(&mut self, envelope: Envelope<McuToHost>) {
        self(envelope);
    }
}

/// Who the MCU is, for `HelloReply`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Identity {
    /// Firmware name (at most [`proto::FIRMWARE_NAME_LEN`] bytes; longer is cut).
    pub firmware_name: &'static str,
    /// Firmware version (at most [`proto::FIRMWARE_VERSION_LEN`] bytes).
    pub firmware_version: &'static str,
    /// `true` for a bench whose plant is simulated (accepts emulator commands).
    pub is_virtual: bool,
}

/// Where the link's handshake stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Handshake {
    /// No `Hello` yet since the MCU started: it answers nothing but `Hello`
    /// (and `EStop`) and sends no telemetry.
    Pending,
    /// The last `Hello` matched.
    Done,
    /// The last `Hello` did not match: everything but `Hello` (and `EStop`)
    /// is refused `Nack(NoHandshake)` and no telemetry flows; the events of
    /// a run still in progress (faults, its end) are still reported — its
    /// heartbeats are refused too, so the watchdog ends it.
    Refused,
}

/// What [`Mcu::handle`] left to the platform.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Dispatch {
    /// The message was answered (or, before the handshake, ignored).
    Done,
    /// An emulator command for the platform to carry out; it must then call
    /// [`Mcu::answer`] with `seq` (real hardware: `Err(ErrorCode::NotVirtual)`).
    Emulator {
        /// `seq` of the host envelope.
        seq: u32,
        /// The command.
        command: EmulatorCommand,
    },
}

/// Telemetry samples of the run in progress.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct RunBook {
    samples: u32,
}

/// The MCU: control core + handshake + envelope numbering + run bookkeeping.
#[derive(Debug, Clone)]
pub struct Mcu {
    controller: Controller,
    identity: Identity,
    handshake: Handshake,
    tx: SeqCounter,
    run: Option<RunBook>,
    last_ack_mcu_time_us: u64,
    ignored_before_handshake: u32,
    /// Reset announced at the next send (`State { Disarmed, McuReset }`).
    announce_reset: bool,
}

impl Mcu {
    /// An MCU at power-up: Disarmed, not configured, handshake pending,
    /// silent until a `Hello`.
    pub fn new(identity: Identity) -> Self {
        Self {
            controller: Controller::new(),
            identity,
            handshake: Handshake::Pending,
            tx: SeqCounter::new(),
            run: None,
            last_ack_mcu_time_us: 0,
            ignored_before_handshake: 0,
            announce_reset: false,
        }
    }

    /// Announce a boot after a reset the platform detected (watchdog, reset
    /// request): the first frame, seq 0, is `State { Disarmed, McuReset }`.
    /// Call once, right after [`Mcu::new`], before anything else is sent.
    pub fn announce_boot(&mut self, out: &mut impl Outbox) {
        if self.tx.peek() == 0 {
            self.announce_reset = true;
            self.announce(out);
        }
    }

    /// The MCU restarts (watchdog, the emulator's `McuReset`): as
    /// [`Mcu::new`], and the restarted MCU's first frame (envelope seq 0) is
    /// `State { Disarmed, McuReset }`. A run in progress just stops: no
    /// `RunFinished`.
    pub fn reset(&mut self, out: &mut impl Outbox) {
        *self = Self::new(self.identity);
        self.announce_reset = true;
        self.announce(out);
    }

    // ----------------------------------------------------------------- queries

    /// The control core.
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// The supervisor's state.
    pub fn state(&self) -> BenchState {
        self.controller.state()
    }

    /// Where the handshake stands.
    pub fn handshake(&self) -> Handshake {
        self.handshake
    }

    /// Whether a run is in progress (between `Start` and `RunFinished`).
    pub fn run_in_progress(&self) -> bool {
        self.run.is_some()
    }

    /// The newest MCU time the host acknowledged in a `Heartbeat`, µs (flow
    /// control of an accelerated bench).
    pub fn last_ack_mcu_time_us(&self) -> u64 {
        self.last_ack_mcu_time_us
    }

    /// Host messages ignored because no handshake had succeeded.
    pub fn ignored_before_handshake(&self) -> u32 {
        self.ignored_before_handshake
    }

    /// The control period in force, µs (1000 before `Configure`).
    pub fn control_period_us(&self) -> u32 {
        self.controller
            .config()
            .map_or(DEFAULT_CONTROL_PERIOD_US, |c| c.control_period_us)
    }

    /// The capabilities `HelloReply` announces.
    pub fn capabilities(&self) -> Capabilities {
        let period = self.control_period_us();
        Capabilities {
            pmas_per_side_max: proto::MAX_PMAS_PER_SIDE,
            encoder_counts_per_rev: proto::COUNTS_PER_REV,
            control_period_us: period,
            max_telemetry_hz: 1_000_000 / period.max(1),
            max_trajectory_points: TABLE_CAPACITY as u32,
            is_virtual: self.identity.is_virtual,
        }
    }

    // -------------------------------------------------------------------- send

    fn announce(&mut self, out: &mut impl Outbox) {
        if self.announce_reset {
            self.announce_reset = false;
            let env = self.tx.envelope(McuToHost::State(StateChange {
                state: BenchState::Disarmed,
                reason: proto::Reason::McuReset,
            }));
            out.send(env);
        }
    }

    fn send(&mut self, msg: McuToHost, out: &mut impl Outbox) {
        self.announce(out);
        out.send(self.tx.envelope(msg));
    }

    /// Send a `Log` line (`text` cut to [`proto::LOG_TEXT_LEN`] bytes at a
    /// character boundary), numbered like every other message; nothing
    /// before the handshake.
    pub fn log(&mut self, level: proto::LogLevel, text: &str, out: &mut impl Outbox) {
        if self.handshake == Handshake::Done {
            let text = proto::samples::truncated_string(text);
            self.send(McuToHost::Log { level, text }, out);
        }
    }

    fn ack(&mut self, seq: u32, result: Result<(), ErrorCode>, out: &mut impl Outbox) {
        let msg = match result {
            Ok(()) => McuToHost::Ack { seq },
            Err(code) => McuToHost::Nack { seq, code },
        };
        self.send(msg, out);
    }

    // ---------------------------------------------------------------- commands

    /// Answer one host message carried in the envelope numbered `seq`, at MCU
    /// time `now_us` (the heartbeat watchdog's clock). Replies and the events
    /// they cause go to `out`; emulator commands are handed back.
    pub fn handle(
        &mut self,
        seq: u32,
        msg: &HostToMcu,
        now_us: u64,
        out: &mut impl Outbox,
    ) -> Dispatch {
        if let HostToMcu::Hello {
            protocol_version,
            schema_fingerprint,
        } = msg
        {
            self.hello(seq, *protocol_version, *schema_fingerprint, out);
            return Dispatch::Done;
        }
        match (self.handshake, msg) {
            (Handshake::Done, _) | (_, HostToMcu::EStop) => {}
            (Handshake::Pending, _) => {
                self.ignored_before_handshake = self.ignored_before_handshake.saturating_add(1);
                return Dispatch::Done;
            }
            (Handshake::Refused, _) => {
                self.ack(seq, Err(ErrorCode::NoHandshake), out);
                return Dispatch::Done;
            }
        }
        let result = match msg {
            HostToMcu::Hello { .. } => return Dispatch::Done,
            HostToMcu::Configure(c) => self
                .controller
                .configure(ControlConfig::from(*c))
                .map_err(|e| e.code()),
            HostToMcu::SetTrajectory(t) => self
                .controller
                .set_trajectory((*t).into())
                .map_err(|e| e.code()),
            HostToMcu::BeginPoints {
                total_points,
                duration_s,
            } => {
                let status = self.controller.begin_points(*total_points, *duration_s);
                self.chunk_answer(seq, status, out);
                return Dispatch::Done;
            }
            HostToMcu::PointsChunk { offset, points } => {
                let points: &[TablePoint] = points;
                let status = self.controller.push_points(*offset, points);
                self.chunk_answer(seq, status, out);
                return Dispatch::Done;
            }
            HostToMcu::Arm => return self.command(seq, out, Controller::arm),
            HostToMcu::Start => {
                let dispatch = self.command(seq, out, Controller::start);
                if self.controller.state() == BenchState::Running && self.run.is_none() {
                    self.run = Some(RunBook { samples: 0 });
                }
                return dispatch;
            }
            HostToMcu::Stop => return self.command(seq, out, Controller::stop),
            HostToMcu::Abort => return self.command(seq, out, Controller::abort),
            HostToMcu::EStop => {
                let change = self.controller.estop();
                self.ack(seq, Ok(()), out);
                self.send(McuToHost::State(change), out);
                self.finish_run_if_over(out);
                return Dispatch::Done;
            }
            HostToMcu::EStopReset => return self.command(seq, out, Controller::estop_reset),
            HostToMcu::Heartbeat {
                ack_mcu_time_us, ..
            } => {
                self.controller.heartbeat(now_us);
                self.last_ack_mcu_time_us = self.last_ack_mcu_time_us.max(*ack_mcu_time_us);
                Ok(())
            }
            HostToMcu::Emulator(command) => {
                return Dispatch::Emulator {
                    seq,
                    command: *command,
                };
            }
        };
        self.ack(seq, result, out);
        Dispatch::Done
    }

    /// The platform's answer to an emulator command ([`Dispatch::Emulator`]).
    pub fn answer(&mut self, seq: u32, result: Result<(), ErrorCode>, out: &mut impl Outbox) {
        self.ack(seq, result, out);
    }

    fn hello(&mut self, seq: u32, version: u16, fingerprint: u64, out: &mut impl Outbox) {
        if let Err(e) = proto::check_handshake(version, fingerprint) {
            let code = if e.version_differs() {
                ErrorCode::VersionMismatch
            } else {
                ErrorCode::FingerprintMismatch
            };
            self.handshake = Handshake::Refused;
            self.ack(seq, Err(code), out);
            return;
        }
        self.handshake = Handshake::Done;
        let reply = self.hello_reply();
        self.send(McuToHost::HelloReply(reply), out);
    }

    fn hello_reply(&self) -> HelloReply {
        let mut firmware_name = heapless::String::new();
        for ch in self.identity.firmware_name.chars() {
            if firmware_name.push(ch).is_err() {
                break;
            }
        }
        let mut firmware_version = heapless::String::new();
        for ch in self.identity.firmware_version.chars() {
            if firmware_version.push(ch).is_err() {
                break;
            }
        }
        HelloReply {
            protocol_version: proto::PROTOCOL_VERSION,
            schema_fingerprint: proto::SCHEMA_FINGERPRINT,
            firmware_name,
            firmware_version,
            capabilities: self.capabilities(),
        }
    }

    fn chunk_answer(
        &mut self,
        seq: u32,
        status: Result<crate::controller::TableStatus, CommandError>,
        out: &mut impl Outbox,
    ) {
        match status {
            Ok(status) => self.send(
                McuToHost::ChunkAck {
                    seq,
                    next_offset: status.next_offset,
                    window: status.window,
                },
                out,
            ),
            Err(e) => self.ack(seq, Err(e.code()), out),
        }
    }

    /// A supervisor command: its answer, then its state change as a `State`.
    fn command(
        &mut self,
        seq: u32,
        out: &mut impl Outbox,
        f: impl FnOnce(&mut Controller) -> Result<StateChange, CommandError>,
    ) -> Dispatch {
        match f(&mut self.controller) {
            Ok(change) => {
                self.ack(seq, Ok(()), out);
                self.send(McuToHost::State(change), out);
            }
            Err(e) => self.ack(seq, Err(e.code()), out),
        }
        self.finish_run_if_over(out);
        Dispatch::Done
    }

    // -------------------------------------------------------------------- step

    /// One control period on `board`: the core's step, then its telemetry
    /// (every `telemetry_divider` periods, once the handshake is done), fault,
    /// state change and, when the run ended, `PlantReport` (virtual benches)
    /// and `RunFinished`.
    pub fn step(&mut self, board: &mut impl Board, out: &mut impl Outbox) -> StepOutput {
        let output = self.controller.step(board);
        let sample = &output.sample;
        if self.handshake == Handshake::Done && sample.telemetry_due {
            self.send(McuToHost::Telemetry(telemetry::telemetry(sample)), out);
            let running = sample.flags & StateFlags::RUNNING != 0;
            if let Some(run) = self.run.as_mut().filter(|_| running) {
                run.samples += 1;
            }
        }
        if let Some(fault) = output.fault {
            self.send(McuToHost::Fault(fault), out);
        }
        if let Some(change) = output.state_change {
            self.send(McuToHost::State(change), out);
        }
        self.finish_run_if_over(out);
        output
    }

    fn finish_run_if_over(&mut self, out: &mut impl Outbox) {
        if self.run.is_none() || self.controller.state().is_controlling() {
            return;
        }
        let Some(run) = self.run.take() else { return };
        if let Some(report) = out.plant_report() {
            self.send(McuToHost::PlantReport(report), out);
        }
        if let Some(text) = out.end_of_run_log() {
            let level = proto::LogLevel::Info;
            self.send(McuToHost::Log { level, text }, out);
        }
        let reason = self.controller.reason();
        self.send(
            McuToHost::RunFinished {
                samples: run.samples,
                reason,
            },
            out,
        );
    }
}

/// Control period before any `Configure`, µs (the paper's 1 ms).
pub const DEFAULT_CONTROL_PERIOD_US: u32 = 1_000;
