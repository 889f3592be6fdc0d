//! A scriptable fake MCU: plays the device side of the link over a real
//! pseudo-terminal with the real `ankle-protocol` crate, and misbehaves as
//! its [`Script`] says — silence, a wrong fingerprint, garbage, corrupted,
//! cut or concatenated frames, tail loss, duplicates, reordering, a rate
//! flood, a `Log` flood, a `Fault` without the safe state, an unannounced
//! reset, going quiet mid-run, a lost `RunFinished`, telemetry that stops
//! mid-run while the device still answers.
//!
//! The device executes the protocol's state function
//! (`ankle_protocol::contract::decide`, and `on_event` for the end of a run
//! or of a stop): what it answers, refuses, which `State` follows and when a
//! run starts and ends are the contract's, as in the firmware's `Mcu` (a
//! property test holds the two to each other step for step, through
//! [`InProcess`]). It is a "real" MCU (`Nack(NotVirtual)` to emulator
//! commands) that trusts the contents of `Configure` and trajectories and
//! checks a point table's offsets. A run lasts [`Script::run_s`] seconds of
//! MCU time at one sample per [`Script::period_us`] (realtime) and ends with
//! `RunFinished` (its sample count includes whatever the script then failed
//! to deliver); a stop ramps from the fake's 0° at once. It records when
//! each heartbeat arrived, so a test can measure the host's worst heartbeat
//! gap, and every command it refused.

use std::io::{ErrorKind, Read, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, mpsc};
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};

use ankle_protocol::contract::{
    Change, Handshake, Loaded, McuEvent, McuView, Verdict, decide, on_event,
};
use ankle_protocol::{
    BenchState, Capabilities, ErrorCode, Fault, HelloReply, HostDecoder, HostToMcu, LogLevel,
    McuDecoder, McuToHost, PROTOCOL_VERSION, Reason, SCHEMA_FINGERPRINT, SeqCounter, StateChange,
    StateFlags, Telemetry, encode_frame,
};
use serialport::{SerialPort, TTYPort};

use crate::{Daemon, RELAXED_WATCHDOG};

/// How the fake device behaves.
#[derive(Debug, Clone)]
pub struct Script {
    /// Never send anything (not even a `HelloReply`).
    pub silent: bool,
    /// Schema fingerprint in the `HelloReply`.
    pub fingerprint: u64,
    /// Garbage bytes sent before the first `HelloReply`.
    pub garbage_before_hello: usize,
    /// Length of a run, s of MCU time.
    pub run_s: f64,
    /// Sample period, µs of MCU time.
    pub period_us: u64,
    /// `max_telemetry_hz` declared in the `HelloReply`.
    pub max_telemetry_hz: u32,
    /// Samples sent per period (a rate flood when > 1; MCU time spaced evenly).
    pub samples_per_period: u32,
    /// The last N samples of a run are not sent (still counted in `RunFinished`).
    pub tail_loss: u32,
    /// Every Nth sample is sent twice.
    pub duplicate_every: Option<u32>,
    /// Every Nth sample is sent after the next one (adjacent pair swapped).
    pub swap_every: Option<u32>,
    /// Every Nth telemetry frame is sent after the next frame, as a link
    /// that reorders would deliver it (its envelope `seq` too).
    pub swap_frames_every: Option<u32>,
    /// At this run time (s) the sample sequence jumps back by this many
    /// (the MCU clock goes on): the host must take it for an MCU reset.
    pub sample_seq_back_at: Option<(f64, u32)>,
    /// At this run time (s) a `Fault` and, as the very next frame, the
    /// `State(SafeState)` SPEC §6.1 orders, then `RunFinished`; the device is
    /// then in its safe state and refuses `Abort` (`Nack(BadState)`).
    pub fault_then_safe_at: Option<(f64, Reason, i32)>,
    /// Every Nth telemetry frame gets one byte flipped.
    pub corrupt_every: Option<u32>,
    /// Every Nth telemetry frame is cut short (its second half never sent).
    pub cut_every: Option<u32>,
    /// Every Nth telemetry frame is sent without its delimiter, glued to the next.
    pub glue_every: Option<u32>,
    /// `Log` frames sent with every sample.
    pub logs_per_sample: u32,
    /// A `Fault` at this run time (s), without any state change.
    pub fault_at: Option<(f64, Reason, i32)>,
    /// At this run time (s) the MCU restarts without saying so: clock,
    /// sample and envelope sequences from 0, no handshake.
    pub reset_at: Option<f64>,
    /// At this run time (s) the device stops sending anything.
    pub quiet_at: Option<f64>,
    /// The `RunFinished` of a run ended by `EStop` is lost.
    pub lose_run_finished: bool,
    /// At this run time (s) of the first run the device stops sending
    /// telemetry but goes on answering (heartbeats, commands); that run
    /// never ends by itself (it stays `Running` until `Abort`/`EStop`/`Stop`).
    pub telemetry_quiet_at: Option<f64>,
}

impl Default for Script {
    fn default() -> Self {
        Self {
            silent: false,
            fingerprint: SCHEMA_FINGERPRINT,
            garbage_before_hello: 0,
            run_s: 1.0,
            period_us: 1_000,
            max_telemetry_hz: 1_000,
            samples_per_period: 1,
            tail_loss: 0,
            duplicate_every: None,
            swap_every: None,
            swap_frames_every: None,
            sample_seq_back_at: None,
            fault_then_safe_at: None,
            corrupt_every: None,
            cut_every: None,
            glue_every: None,
            logs_per_sample: 0,
            fault_at: None,
            reset_at: None,
            quiet_at: None,
            lose_run_finished: false,
            telemetry_quiet_at: None,
        }
    }
}

/// What the fake saw.
#[derive(Debug, Clone, Default)]
pub struct Observed {
    /// Host receive times of every heartbeat.
    pub heartbeats: Vec<Instant>,
    /// Hellos received.
    pub hellos: u64,
    /// Runs started.
    pub runs: u64,
    /// Names of the commands received (not heartbeats), in order.
    pub commands: Vec<&'static str>,
    /// The commands it refused, with the `Nack` code, in order.
    pub refusals: Vec<(&'static str, ErrorCode)>,
    /// Telemetry samples whose frame the script damaged (corrupted, cut or glued).
    pub samples_damaged: u64,
    /// Frames the host receives damaged (a glued pair is one).
    pub frames_damaged: u64,
}

impl Observed {
    /// The longest time between two consecutive heartbeats during `[from, to]`.
    pub fn worst_heartbeat_gap(&self, from: Instant, to: Instant) -> Duration {
        self.heartbeats
            .windows(2)
            .filter(|w| w[0] >= from && w[1] <= to)
            .map(|w| w[1] - w[0])
            .max()
            .unwrap_or_default()
    }
}

/// A running fake MCU.
#[derive(Debug)]
pub struct FakeMcu {
    /// The PTY slave path the host opens.
    pub path: String,
    observed: Arc<Mutex<Observed>>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
    /// Keeps the slave open so the PTY survives the host reopening it.
    _slave: TTYPort,
}

impl FakeMcu {
    /// Start a fake MCU playing `script` on a new PTY.
    pub fn start(script: Script) -> Self {
        let (master, slave) = TTYPort::pair().expect("a PTY pair");
        let path = slave.name().expect("the PTY slave's name");
        let observed = Arc::new(Mutex::new(Observed::default()));
        let stop = Arc::new(AtomicBool::new(false));
        let device = Device::new(script, Some(master), observed.clone());
        let stop_flag = stop.clone();
        let thread = thread::Builder::new()
            .name("fake-mcu".into())
            .spawn(move || device.run(&stop_flag))
            .expect("the fake MCU's thread");
        Self {
            path,
            observed,
            stop,
            thread: Some(thread),
            _slave: slave,
        }
    }

    /// What it saw so far.
    pub fn observed(&self) -> Observed {
        self.observed
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }
}

impl Drop for FakeMcu {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// A fake MCU and the real daemon on its PTY (`--serial`), with a data
/// directory of their own: the set-up of every test against the fake.
#[derive(Debug)]
pub struct FakeBench {
    // The daemon first: it lets go of the PTY before the device goes.
    /// The daemon process.
    pub daemon: Daemon,
    /// The device.
    pub fake: FakeMcu,
    _dir: tempfile::TempDir,
}

impl FakeBench {
    /// A fake MCU playing `script` and a daemon on it with the tests'
    /// [`RELAXED_WATCHDOG`]; not waited for (the handshake may fail).
    pub fn start(script: Script) -> Self {
        Self::start_with(script, &RELAXED_WATCHDOG)
    }

    /// As [`FakeBench::start`], the daemon given `args` after `--serial PATH`.
    pub fn start_with(script: Script, args: &[&str]) -> Self {
        let dir = tempfile::tempdir().expect("temp dir");
        let fake = FakeMcu::start(script);
        let mut all = vec!["--serial", fake.path.as_str()];
        all.extend_from_slice(args);
        let daemon = Daemon::start(&dir.path().join("data"), &all);
        Self {
            daemon,
            fake,
            _dir: dir,
        }
    }

    /// As [`FakeBench::start`], and the daemon connected to the device.
    pub fn connected(script: Script) -> Self {
        Self::start(script).wait_connected()
    }

    /// The daemon connected to the device (within 15 s).
    pub fn wait_connected(self) -> Self {
        self.daemon.wait_connected(Duration::from_secs(15));
        self
    }
}

struct Run {
    /// MCU time of the run's start, µs.
    start_us: u64,
    /// Samples produced so far (by the MCU's count).
    produced: u64,
    /// A sample held back to be sent after the next (reordering).
    held: Option<Telemetry>,
    /// A frame held back without its delimiter (gluing).
    glued: Option<Vec<u8>>,
    /// A whole frame held back to be sent after the next (link reordering).
    swapped: Option<Vec<u8>>,
    fault_sent: bool,
}

/// A point table being loaded (the fake holds all of it).
#[derive(Debug, Clone, Copy)]
struct Table {
    total: u32,
    next: u32,
}

/// Points the fake's table holds (its `max_trajectory_points`).
const TABLE_POINTS: u32 = 4_096;

impl Table {
    fn window(&self) -> u16 {
        (TABLE_POINTS.saturating_sub(self.next))
            .min(self.total - self.next)
            .min(u32::from(u16::MAX)) as u16
    }

    fn loaded(&self) -> Loaded {
        Loaded::Table {
            armable: self.next > 0 && (self.next == self.total || self.next >= TABLE_POINTS),
        }
    }
}

struct Device {
    script: Script,
    port: Option<TTYPort>,
    observed: Arc<Mutex<Observed>>,
    seq: SeqCounter,
    boot: Instant,
    handshake: Handshake,
    configured: bool,
    trajectory: Loaded,
    table: Option<Table>,
    sample_seq: u32,
    run: Option<Run>,
    telemetry_frames: u64,
    quiet: bool,
    /// The current run sends no telemetry ([`Script::telemetry_quiet_at`]).
    telemetry_quiet: bool,
    /// The supervisor's state (the contract's).
    state: BenchState,
    out: Vec<u8>,
}

impl Device {
    fn new(script: Script, mut port: Option<TTYPort>, observed: Arc<Mutex<Observed>>) -> Self {
        if let Some(port) = port.as_mut() {
            port.set_timeout(Duration::from_millis(1))
                .expect("PTY timeout");
        }
        Self {
            script,
            port,
            observed,
            seq: SeqCounter::new(),
            boot: Instant::now(),
            handshake: Handshake::Pending,
            configured: false,
            trajectory: Loaded::None,
            table: None,
            sample_seq: 0,
            run: None,
            telemetry_frames: 0,
            quiet: false,
            telemetry_quiet: false,
            state: BenchState::Disarmed,
            out: Vec::new(),
        }
    }

    fn now_us(&self) -> u64 {
        self.boot.elapsed().as_micros() as u64
    }

    fn observe(&self, f: impl FnOnce(&mut Observed)) {
        f(&mut self.observed.lock().unwrap_or_else(|e| e.into_inner()));
    }

    fn run(mut self, stop: &AtomicBool) {
        // A reader thread of its own: it timestamps what arrives (the
        // heartbeats) however long the device's writes take.
        let (tx, rx) = mpsc::channel();
        let mut reader = self
            .port
            .as_ref()
            .expect("a PTY")
            .try_clone_native()
            .expect("a second PTY handle");
        let observed = self.observed.clone();
        let reading = Arc::new(AtomicBool::new(true));
        let reading_flag = reading.clone();
        let reader_thread = thread::spawn(move || {
            let mut decoder = McuDecoder::new();
            let mut buf = [0u8; 1024];
            while reading_flag.load(Ordering::Relaxed) {
                match reader.read(&mut buf) {
                    Ok(n) if n > 0 => {
                        let now = Instant::now();
                        let mut msgs = Vec::new();
                        decoder.push(&buf[..n], |env| msgs.push(env));
                        for env in msgs {
                            if matches!(env.msg, HostToMcu::Heartbeat { .. }) {
                                observed
                                    .lock()
                                    .unwrap_or_else(|e| e.into_inner())
                                    .heartbeats
                                    .push(now);
                            }
                            if tx.send(env).is_err() {
                                return;
                            }
                        }
                    }
                    Ok(_) => thread::sleep(Duration::from_millis(1)),
                    Err(e) if matches!(e.kind(), ErrorKind::TimedOut | ErrorKind::WouldBlock) => {}
                    Err(_) => thread::sleep(Duration::from_millis(1)),
                }
            }
        });
        while !stop.load(Ordering::Relaxed) {
            if let Ok(env) = rx.recv_timeout(Duration::from_millis(1)) {
                self.on_message(env.seq, env.msg);
                while let Ok(env) = rx.try_recv() {
                    self.on_message(env.seq, env.msg);
                }
            }
            self.step_run();
            self.flush();
        }
        reading.store(false, Ordering::Relaxed);
        let _ = reader_thread.join();
    }

    fn flush(&mut self) {
        if self.out.is_empty() {
            return;
        }
        if self.quiet || self.script.silent {
            self.out.clear();
            return;
        }
        let Some(port) = self.port.as_mut() else {
            return;
        };
        let mut rest = &self.out[..];
        let deadline = Instant::now() + Duration::from_millis(200);
        while !rest.is_empty() && Instant::now() < deadline {
            match port.write(rest) {
                Ok(n) => rest = &rest[n..],
                Err(e) if matches!(e.kind(), ErrorKind::TimedOut | ErrorKind::WouldBlock) => {}
                Err(_) => break,
            }
        }
        self.out.clear();
    }

    fn frame(&mut self, msg: McuToHost) -> Vec<u8> {
        let env = self.seq.envelope(msg);
        let mut buf = [0u8; ankle_protocol::MAX_FRAME_LEN];
        encode_frame(&env, &mut buf)
            .expect("every message fits a frame")
            .to_vec()
    }

    fn send(&mut self, msg: McuToHost) {
        let f = self.frame(msg);
        self.out.extend_from_slice(&f);
    }

    /// What the protocol's state machine sees of the fake.
    fn view(&self) -> McuView {
        McuView {
            handshake: self.handshake,
            state: self.state,
            configured: self.configured,
            trajectory: self.trajectory,
            run_in_progress: self.run.is_some(),
        }
    }

    fn on_message(&mut self, seq: u32, msg: HostToMcu) {
        if let HostToMcu::Hello { .. } = msg {
            self.observe(|o| o.hellos += 1);
        }
        let verdict = decide(&self.view(), &msg);
        if verdict == Verdict::Ignore {
            return;
        }
        let name = msg.kind().name();
        if !matches!(msg, HostToMcu::Hello { .. } | HostToMcu::Heartbeat { .. }) {
            self.observe(|o| o.commands.push(name));
        }
        match verdict {
            Verdict::Ignore => {}
            Verdict::Refuse(code) => self.refuse(seq, name, code),
            Verdict::Hello(Err(code)) => {
                self.handshake = Handshake::Refused;
                self.refuse(seq, name, code);
            }
            Verdict::Hello(Ok(())) => self.hello(),
            Verdict::Platform => self.refuse(seq, name, ErrorCode::NotVirtual),
            Verdict::Accept { change, .. } => self.accept(seq, &msg, &change),
        }
    }

    fn refuse(&mut self, seq: u32, name: &'static str, code: ErrorCode) {
        self.observe(|o| o.refusals.push((name, code)));
        self.send(McuToHost::Nack { seq, code });
    }

    fn hello(&mut self) {
        if self.script.garbage_before_hello > 0 && self.handshake != Handshake::Done {
            // Bytes that never make a valid frame (no zero byte: one
            // long run the decoder discards as oversize).
            let garbage: Vec<u8> = (0..self.script.garbage_before_hello)
                .map(|i| (i % 251 + 1) as u8)
                .collect();
            self.out.extend_from_slice(&garbage);
            self.out.push(0);
            self.script.garbage_before_hello = 0;
        }
        self.handshake = Handshake::Done;
        let reply = HelloReply {
            protocol_version: PROTOCOL_VERSION,
            schema_fingerprint: self.script.fingerprint,
            firmware_name: ankle_protocol::samples::truncated_string("fake-mcu"),
            firmware_version: ankle_protocol::samples::truncated_string("0.0.1"),
            capabilities: Capabilities {
                pmas_per_side_max: 4,
                encoder_counts_per_rev: ankle_protocol::COUNTS_PER_REV,
                control_period_us: 1_000,
                max_telemetry_hz: self.script.max_telemetry_hz,
                max_trajectory_points: TABLE_POINTS,
                is_virtual: false,
            },
        };
        self.send(McuToHost::HelloReply(reply));
    }

    /// A command the contract accepts: the fake's content check (the point
    /// table's offsets), its answer, then the contract's change.
    fn accept(&mut self, seq: u32, msg: &HostToMcu, change: &Change) {
        let name = msg.kind().name();
        let mut chunk_ack = None;
        match msg {
            HostToMcu::Configure(_) => self.configured = true,
            HostToMcu::SetTrajectory(_) => {
                self.table = None;
                self.trajectory = Loaded::Parametric;
            }
            HostToMcu::BeginPoints { total_points, .. } => {
                if *total_points == 0 {
                    return self.refuse(seq, name, ErrorCode::BadTrajectory);
                }
                let table = Table {
                    total: *total_points,
                    next: 0,
                };
                self.table = Some(table);
                self.trajectory = table.loaded();
                chunk_ack = Some(table);
            }
            HostToMcu::PointsChunk { offset, points } => {
                let Some(mut table) = self.table else {
                    return self.refuse(seq, name, ErrorCode::NoTrajectory);
                };
                if *offset != table.next {
                    return self.refuse(seq, name, ErrorCode::ChunkOutOfOrder);
                }
                if points.len() as u32 > table.total - table.next {
                    return self.refuse(seq, name, ErrorCode::TableFull);
                }
                if points.len() > usize::from(table.window()) {
                    return self.refuse(seq, name, ErrorCode::Busy);
                }
                table.next += points.len() as u32;
                self.table = Some(table);
                self.trajectory = table.loaded();
                chunk_ack = Some(table);
            }
            _ => {}
        }
        match chunk_ack {
            Some(table) => self.send(McuToHost::ChunkAck {
                seq,
                next_offset: table.next,
                window: table.window(),
            }),
            None => self.send(McuToHost::Ack { seq }),
        }
        self.apply(change);
    }

    /// Carry out a change of the contract: the `State`, the run's start or end.
    fn apply(&mut self, change: &Change) {
        let view = change.apply(&self.view());
        self.state = view.state;
        if change.consumes_trajectory {
            self.trajectory = Loaded::None;
            self.table = None;
        }
        if let Some(state) = change.state {
            self.send(McuToHost::State(state));
        }
        if change.run_starts {
            self.observe(|o| o.runs += 1);
            self.run = Some(Run {
                start_us: self.now_us(),
                produced: 0,
                held: None,
                glued: None,
                swapped: None,
                fault_sent: false,
            });
        }
        if change.run_ends {
            self.telemetry_quiet = false;
            let reason = change.state.map_or(Reason::None, |s| s.reason);
            let lost = self.script.lose_run_finished && reason == Reason::EStop;
            if let Some(run) = self.run.take()
                && !lost
            {
                self.send(McuToHost::RunFinished {
                    samples: run.produced as u32,
                    reason,
                });
            }
        }
    }

    /// A command-less transition of the contract, if it applies now.
    fn event(&mut self, event: McuEvent) {
        if let Some(change) = on_event(&self.view(), event) {
            self.apply(&change);
        }
    }

    /// Produce the samples due by now.
    fn step_run(&mut self) {
        let Some(start_us) = self.run.as_ref().map(|r| r.start_us) else {
            return;
        };
        if self.state == BenchState::Stopping {
            // The stop ramp from the fake's 0° is over at once.
            return self.event(McuEvent::StopRampDone);
        }
        let now = self.now_us();
        let run_us = (self.script.run_s * 1e6) as u64;
        let per = u64::from(self.script.samples_per_period.max(1));
        let total = run_us / self.script.period_us * per;
        let step_us = self.script.period_us / per;
        loop {
            let Some(run) = self.run.as_ref() else { return };
            let produced = run.produced;
            if produced >= total {
                self.finish_run(total);
                return;
            }
            let at_us = start_us + produced * step_us;
            if at_us > now {
                return;
            }
            let t_s = (at_us - start_us) as f64 * 1e-6;
            if self.script.quiet_at.is_some_and(|q| t_s >= q) {
                self.quiet = true;
            }
            if self.script.telemetry_quiet_at.is_some_and(|q| t_s >= q) {
                self.script.telemetry_quiet_at = None;
                self.telemetry_quiet = true;
            }
            if self.telemetry_quiet {
                // The run goes on (its clock), nothing of it is sent.
                return;
            }
            if let Some(at) = self.script.reset_at
                && t_s >= at
            {
                self.script.reset_at = None;
                self.reset();
                return;
            }
            if let Some((at, back)) = self.script.sample_seq_back_at
                && t_s >= at
            {
                self.script.sample_seq_back_at = None;
                self.sample_seq = self.sample_seq.wrapping_sub(back);
            }
            if let Some((at, reason, detail)) = self.script.fault_then_safe_at
                && t_s >= at
            {
                self.script.fault_then_safe_at = None;
                self.send(McuToHost::Fault(Fault { reason, detail }));
                self.send(McuToHost::State(StateChange {
                    state: BenchState::SafeState,
                    reason,
                }));
                self.send(McuToHost::RunFinished {
                    samples: produced as u32,
                    reason,
                });
                self.state = BenchState::SafeState;
                self.run = None;
                return;
            }
            if let Some((at, reason, detail)) = self.script.fault_at
                && t_s >= at
                && !run.fault_sent
            {
                if let Some(r) = self.run.as_mut() {
                    r.fault_sent = true;
                }
                self.send(McuToHost::Fault(Fault { reason, detail }));
            }
            self.sample(at_us, produced, total);
        }
    }

    fn sample(&mut self, mcu_time_us: u64, index: u64, total: u64) {
        let t = Telemetry {
            mcu_time_us,
            sample_seq: self.sample_seq,
            desired_angle_mdeg: 0,
            flags: StateFlags::ARMED | StateFlags::RUNNING,
            ..Telemetry::default()
        };
        self.sample_seq = self.sample_seq.wrapping_add(1);
        if let Some(r) = self.run.as_mut() {
            r.produced += 1;
        }
        let n = index + 1;
        for i in 0..self.script.logs_per_sample {
            let text =
                format!("sample {index} log {i}: the quick brown fox jumps over the lazy dog");
            self.send(McuToHost::Log {
                level: LogLevel::Info,
                text: ankle_protocol::samples::truncated_string(&text),
            });
        }
        if index >= total.saturating_sub(u64::from(self.script.tail_loss)) {
            return;
        }
        if self
            .script
            .swap_every
            .is_some_and(|k| n.is_multiple_of(u64::from(k)))
        {
            if let Some(r) = self.run.as_mut() {
                r.held = Some(t);
            }
            return;
        }
        self.telemetry(t);
        if self
            .script
            .duplicate_every
            .is_some_and(|k| n.is_multiple_of(u64::from(k)))
        {
            self.telemetry(t);
        }
        if let Some(held) = self.run.as_mut().and_then(|r| r.held.take()) {
            self.telemetry(held);
        }
    }

    fn telemetry(&mut self, t: Telemetry) {
        self.telemetry_frames += 1;
        let k = self.telemetry_frames;
        let every = |e: Option<u32>| e.is_some_and(|e| k.is_multiple_of(u64::from(e)));
        let mut frame = self.frame(McuToHost::Telemetry(t));
        let damaged = every(self.script.corrupt_every) || every(self.script.cut_every);
        if damaged {
            self.observe(|o| {
                o.samples_damaged += 1;
                o.frames_damaged += 1;
            });
        }
        if every(self.script.corrupt_every) {
            let mid = frame.len() / 2;
            frame[mid] ^= 0x5a;
            if frame[mid] == 0 {
                frame[mid] = 0x11;
            }
        }
        if every(self.script.cut_every) {
            let half = frame.len() / 2;
            frame.truncate(half);
            frame.push(0);
        }
        if let Some(mut glued) = self.run.as_mut().and_then(|r| r.glued.take()) {
            // The held frame and this one reach the host as one bad frame.
            self.observe(|o| {
                o.samples_damaged += 2 - u64::from(damaged);
                o.frames_damaged += 1 - u64::from(damaged);
            });
            glued.extend_from_slice(&frame);
            frame = glued;
        } else if !damaged && every(self.script.glue_every) {
            frame.pop(); // the delimiter
            if let Some(r) = self.run.as_mut() {
                r.glued = Some(frame);
            }
            return;
        }
        if every(self.script.swap_frames_every)
            && let Some(r) = self.run.as_mut()
            && r.swapped.is_none()
        {
            r.swapped = Some(frame);
            return;
        }
        self.out.extend_from_slice(&frame);
        if let Some(held) = self.run.as_mut().and_then(|r| r.swapped.take()) {
            self.out.extend_from_slice(&held);
        }
    }

    fn finish_run(&mut self, total: u64) {
        if let Some(held) = self.run.as_mut().and_then(|r| r.held.take()) {
            self.telemetry(held);
        }
        if let Some(frame) = self.run.as_mut().and_then(|r| r.swapped.take()) {
            self.out.extend_from_slice(&frame);
        }
        if let Some(run) = self.run.as_mut() {
            run.produced = total;
        }
        self.event(McuEvent::TrajectoryDone);
    }

    /// An unannounced restart: the clock, the sample and envelope sequences
    /// from 0, the run gone, a handshake needed.
    fn reset(&mut self) {
        self.boot = Instant::now();
        self.seq = SeqCounter::new();
        self.sample_seq = 0;
        self.run = None;
        self.state = BenchState::Disarmed;
        self.handshake = Handshake::Pending;
        self.configured = false;
        self.trajectory = Loaded::None;
        self.table = None;
        // It sends telemetry again (idle), as MCUs do after boot.
        for i in 0..5u64 {
            let t = Telemetry {
                mcu_time_us: i * 1_000,
                sample_seq: self.sample_seq,
                ..Telemetry::default()
            };
            self.sample_seq += 1;
            self.telemetry(t);
        }
    }
}

/// The fake's device without its PTY, for tests that drive it message by
/// message (the contract's property test).
pub struct InProcess {
    device: Device,
    decoder: HostDecoder,
}

impl std::fmt::Debug for InProcess {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("InProcess")
            .field("view", &self.view())
            .finish_non_exhaustive()
    }
}

impl InProcess {
    /// A fake device playing `script`, at power-up.
    pub fn new(script: Script) -> Self {
        Self {
            device: Device::new(script, None, Arc::new(Mutex::new(Observed::default()))),
            decoder: HostDecoder::new(),
        }
    }

    /// What the protocol's state machine sees of it.
    pub fn view(&self) -> McuView {
        self.device.view()
    }

    /// Hand it one host message (envelope `seq`); everything it sent in answer.
    pub fn handle(&mut self, seq: u32, msg: HostToMcu) -> Vec<McuToHost> {
        self.device.on_message(seq, msg);
        let bytes = std::mem::take(&mut self.device.out);
        let mut sent = Vec::new();
        self.decoder.push(&bytes, |env| sent.push(env.msg));
        sent
    }
}
