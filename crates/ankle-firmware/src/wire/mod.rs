//! The MCU side of the wire protocol, for every platform: [`Mcu`] answers
//! host messages for the control core and turns its control periods into
//! the messages the host receives.
//!
//! The emulator's virtual bench, the processor-in-the-loop binary and the
//! STM32F103 board binary all run this one module; they differ only in
//! their [`crate::Board`] and in what they do with emulator commands
//! ([`Dispatch::Emulator`]). What it does with each command — answer,
//! refusal, state change, the run's start and end — is decided by the
//! protocol's one state function, `ankle_protocol::contract::decide`, which
//! [`Mcu::handle`] executes.
//!
//! Envelope sequence numbers of MCU → host frames are assigned here (so an
//! MCU reset restarts them): every message leaves through [`Outbox::send`]
//! already in its [`Envelope`].

pub mod telemetry;

pub use ankle_protocol::contract::Handshake;
use ankle_protocol::contract::{self, Change, McuView, Verdict};
use ankle_protocol::{
    self as proto, Capabilities, EmulatorCommand, Envelope, ErrorCode, HelloReply, HostToMcu,
    McuToHost, PlantReport, SeqCounter,
};

use crate::board::Board;
use crate::config::ControlConfig;
use crate::controller::{Controller, StateFlags, StepOutput, TableStatus};
use crate::safety::{BenchState, StateChange};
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

    /// What the protocol's state machine sees of this MCU.
    pub fn view(&self) -> McuView {
        McuView {
            handshake: self.handshake,
            run_in_progress: self.run.is_some(),
            ..self.controller.view()
        }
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
    /// time `now_us` (the heartbeat watchdog's clock), as the protocol's
    /// state function decides ([`contract::decide`]); the control core
    /// checks the contents. Replies and the events they cause go to `out`;
    /// emulator commands are handed back.
    pub fn handle(
        &mut self,
        seq: u32,
        msg: &HostToMcu,
        now_us: u64,
        out: &mut impl Outbox,
    ) -> Dispatch {
        match contract::decide(&self.view(), msg) {
            Verdict::Ignore => {
                self.ignored_before_handshake = self.ignored_before_handshake.saturating_add(1);
            }
            Verdict::Refuse(code) => self.ack(seq, Err(code), out),
            Verdict::Hello(result) => self.hello(seq, result, out),
            Verdict::Platform => {
                if let HostToMcu::Emulator(command) = msg {
                    return Dispatch::Emulator {
                        seq,
                        command: *command,
                    };
                }
            }
            Verdict::Accept { change, .. } => self.execute(seq, msg, now_us, &change, out),
        }
        Dispatch::Done
    }

    /// An accepted command: the core checks its contents and carries it
    /// out; then its answer, the `State` of its change and the run's start
    /// or end, in the contract's order.
    fn execute(
        &mut self,
        seq: u32,
        msg: &HostToMcu,
        now_us: u64,
        change: &Change,
        out: &mut impl Outbox,
    ) {
        let c = &mut self.controller;
        let answer = match msg {
            HostToMcu::Configure(cfg) => c.configure(ControlConfig::from(*cfg)).map(|()| None),
            HostToMcu::SetTrajectory(t) => c.set_trajectory((*t).into()).map(|()| None),
            HostToMcu::BeginPoints {
                total_points,
                duration_s,
            } => c.begin_points(*total_points, *duration_s).map(Some),
            HostToMcu::PointsChunk { offset, points } => {
                let points: &[TablePoint] = points;
                c.push_points(*offset, points).map(Some)
            }
            HostToMcu::Arm => c.arm().map(|_| None),
            HostToMcu::Start => c.start().map(|_| None),
            HostToMcu::Stop => c.stop().map(|_| None),
            HostToMcu::Abort => c.abort().map(|_| None),
            HostToMcu::EStop => {
                c.estop();
                Ok(None)
            }
            HostToMcu::EStopReset => c.estop_reset().map(|_| None),
            HostToMcu::Heartbeat {
                ack_mcu_time_us, ..
            } => {
                c.heartbeat(now_us);
                self.last_ack_mcu_time_us = self.last_ack_mcu_time_us.max(*ack_mcu_time_us);
                Ok(None)
            }
            // Decided before: never accepted here.
            HostToMcu::Hello { .. } | HostToMcu::Emulator(_) => return,
        };
        let status: Option<TableStatus> = match answer {
            Ok(status) => status,
            Err(e) => return self.ack(seq, Err(e.code()), out),
        };
        match status {
            Some(status) => self.send(
                McuToHost::ChunkAck {
                    seq,
                    next_offset: status.next_offset,
                    window: status.window,
                },
                out,
            ),
            None => self.ack(seq, Ok(()), out),
        }
        if let Some(state) = change.state {
            self.send(McuToHost::State(state), out);
        }
        if change.run_starts {
            self.run = Some(RunBook { samples: 0 });
        }
        if change.run_ends {
            self.finish_run(out);
        }
    }

    /// The platform's answer to an emulator command ([`Dispatch::Emulator`]).
    pub fn answer(&mut self, seq: u32, result: Result<(), ErrorCode>, out: &mut impl Outbox) {
        self.ack(seq, result, out);
    }

    fn hello(&mut self, seq: u32, result: Result<(), ErrorCode>, out: &mut impl Outbox) {
        if let Err(code) = result {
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
            // Every command-less transition ends the run in progress
            // (`contract::on_event`).
            self.finish_run(out);
        }
        output
    }

    /// The end of the run in progress, if any: `PlantReport` (virtual
    /// benches), the end-of-run `Log` (PIL), `RunFinished` with the reason
    /// of the state change that ended it.
    fn finish_run(&mut self, out: &mut impl Outbox) {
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
