//! The link to the bench MCU over a serial port (tokio-serial) or TCP.
//!
//! One task, on a thread of its own, owns the connection: it opens the
//! port, does the handshake (`Hello` → `HelloReply`, accepted only with our
//! protocol version and schema fingerprint), then keeps the MCU's watchdog
//! fed with a [`HostToMcu::Heartbeat`] every [`HEARTBEAT_PERIOD`] — and
//! sooner, every [`ACK_STEP_US`] of newly received bench time, because the
//! heartbeat's `ack_mcu_time_us` is the flow control of an accelerated
//! virtual MCU. Bytes, frames and errors are counted from the first byte,
//! the handshake's included.
//!
//! Every message received goes, in order, to the single consumer of
//! [`LinkEvent`]s (the run manager): first into a bounded backlog of the
//! link's own ([`BACKLOG_MAX`]), from there into the bounded channel. The
//! heartbeat never waits for the consumer: when the consumer falls behind
//! and the backlog is full, the link only stops *reading* (an accelerated
//! bench then waits for our acknowledgements) — nothing is dropped, and the
//! heartbeat and the commands go on.
//!
//! Liveness is judged from evidence: the link is `connected` while the MCU
//! answers (heartbeat `Ack`s, command answers); after [`STALE_AFTER`]
//! without an answer it is `stale`, after [`LOST_AFTER`] lost — the session
//! ends. It also ends on a port failure (EOF, I/O error), an announced MCU
//! reset, or an unannounced one (MCU time going back by more than
//! [`RESET_TIME_BACK_US`] or the sample sequence by more than
//! [`RESET_SEQ_BACK`]). Each end is [`LinkEvent::Disconnected`] with the
//! reason; the task reopens the port with exponential backoff
//! ([`BACKOFF_MIN`]..[`BACKOFF_MAX`]) and handshakes again before any
//! command.
//!
//! Commands go through the typed [`BenchClient`]; each waits for the answer
//! of its own kind, matched by sequence number. The session follows the
//! MCU's state as it is told it ([`tracked`]): `State` messages, telemetry
//! flags, and the protocol table's transition of every accepted command;
//! the client refuses locally, and names, what the table refuses there.
//!
//! Nothing the HTTP side does can hold the link thread: it runs under a
//! real-time scheduling policy where the OS allows it ([`priority`]), and
//! its health is published lock-free ([`health`]: readers never block the
//! writer). It takes no lock that any other thread holds.

mod client;
mod health;
pub mod priority;
mod session_error;
#[cfg(test)]
mod tests;
mod tracked;
mod transport;

use std::collections::VecDeque;
use std::time::{Duration, Instant};

use ankle_protocol::{
    CommandKind, ErrorCode, HelloReply, HostDecoder, HostToMcu, McuToHost, Reason, SeqCounter,
    check_hello_reply, encode_frame,
};
use tokio::io::{AsyncRead, AsyncReadExt, AsyncWrite, AsyncWriteExt};
use tokio::sync::{mpsc, oneshot};

pub use client::{BenchClient, BenchError, ChunkWindow};
pub use health::{FirmwareInfo, LinkHealth, LinkState, LinkTotals};
use health::{HealthReader, HealthWriter};
pub use priority::Scheduling;
pub use session_error::{ClosedAt, SessionError};
use tracked::TrackedState;
pub use transport::{LinkTarget, open_transport};

/// Heartbeat period (wall clock).
pub const HEARTBEAT_PERIOD: Duration = Duration::from_millis(10);
/// No answer from the MCU (to heartbeats or commands) for this long: the
/// link is `stale` (10 heartbeat periods).
pub const STALE_AFTER: Duration = Duration::from_millis(100);
/// No answer for this long: the link is lost — the session ends, a running
/// run fails "link lost (no answer for N ms)", a new handshake follows
/// (50 heartbeat periods).
pub const LOST_AFTER: Duration = Duration::from_millis(500);
/// MCU time going back by more than this (µs) is an MCU reset.
pub const RESET_TIME_BACK_US: u64 = 100_000;
/// The sample sequence going back by more than this is an MCU reset (less
/// is reordering on the link): the run's sample accounting's own distance,
/// so that what the link takes for reordering the accounting puts back in
/// order. A later sample with an earlier MCU time is a reset too
/// (`ankle_analysis::accounting::is_reset`).
pub const RESET_SEQ_BACK: i32 =
    ankle_analysis::accounting::reset_distance(ankle_analysis::accounting::REORDER_WINDOW) as i32;
/// Messages from the MCU held for a consumer that falls behind; when full
/// the link stops reading (heartbeats go on).
const BACKLOG_MAX: usize = 4096;
/// Bytes queued for the MCU beyond which the session ends ("link write
/// stalled"): the MCU has stopped taking bytes (at 10 ms heartbeats, half a
/// minute of them) — long after [`LOST_AFTER`] has ended it for silence.
const UNSENT_MAX: usize = 64 * 1024;
/// `Hello` is repeated this often until answered.
const HELLO_RESEND: Duration = Duration::from_millis(300);
/// A gap between two heartbeats longer than this is logged (a warning: the
/// MCU's watchdog is 90 ms by default).
const HEARTBEAT_LATE_WARN: Duration = Duration::from_millis(40);
/// A heartbeat also goes out whenever this much new bench time has been received, µs.
pub const ACK_STEP_US: u64 = 10_000;
/// How long the MCU has to answer `Hello`.
pub const HANDSHAKE_TIMEOUT: Duration = Duration::from_millis(1500);
/// How long the MCU has to answer a command with `Ack`/`Nack`.
pub const REPLY_TIMEOUT: Duration = Duration::from_secs(2);
/// First reconnect delay.
pub const BACKOFF_MIN: Duration = Duration::from_millis(100);
/// Longest reconnect delay.
pub const BACKOFF_MAX: Duration = Duration::from_secs(2);

/// What the link tells its consumer, in order.
#[derive(Debug, Clone)]
pub enum LinkEvent {
    /// Handshake done with this MCU.
    Connected(HelloReply),
    /// A message from the MCU, with its host receive time.
    Message(McuToHost, Instant),
    /// The MCU stopped answering for [`STALE_AFTER`] (`Stale`) or answers
    /// again (`Connected`); at [`LOST_AFTER`] the session ends.
    Liveness {
        /// `Connected` or `Stale`.
        state: LinkState,
        /// How long the MCU has not answered, ms.
        silent_ms: u64,
    },
    /// The session ended (port error, EOF, MCU reset, no answer for
    /// [`LOST_AFTER`]); a new handshake follows.
    Disconnected(SessionError),
}

/// The counters of one session, for [`LinkHealth`].
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct SessionCounters {
    pub rx: ankle_protocol::LinkCounters,
    pub tx_frames: u64,
    pub tx_bytes: u64,
    pub rtt_us: Option<u64>,
    pub protocol_violations: u64,
    pub heartbeat_worst_gap_us: u64,
}

/// Why a command did not get an answer.
#[derive(Debug, Clone, thiserror::Error, PartialEq, Eq)]
pub enum LinkError {
    /// No connected MCU.
    #[error("link not connected")]
    NotConnected,
    /// The MCU did not answer in time.
    #[error("no reply from the MCU within {0:?}")]
    Timeout(Duration),
    /// The session ended before the answer came.
    #[error("link lost before the reply")]
    Lost,
    /// The MCU refused the command with this `Nack` code.
    #[error("refused by the MCU: {0:?}")]
    Refused(ErrorCode),
    /// The MCU answered with a reply of another kind than the command gets
    /// (a protocol violation, counted in the link's health).
    #[error("the MCU answered with {got} instead of {expected}")]
    WrongReply {
        /// The reply kind the command gets.
        expected: &'static str,
        /// The reply kind that came.
        got: &'static str,
    },
    /// The message does not fit a frame (a bug: every message fits one).
    #[error("the message does not fit a frame")]
    Encode,
}

/// Who waits for the answer to a frame sent, and of which kind it must be.
#[derive(Debug)]
enum Waiter {
    /// A heartbeat: its `Ack` only measures the round trip.
    Heartbeat,
    /// A command answered by `Ack` / `Nack`.
    Ack(oneshot::Sender<Result<(), LinkError>>),
    /// A point-table command answered by `ChunkAck` / `Nack`.
    Chunk(oneshot::Sender<Result<ChunkWindow, LinkError>>),
}

impl Waiter {
    /// Hand the MCU's answer to the waiter; a `ChunkAck` to an `Ack`
    /// command (or the reverse) is a wrong reply.
    fn settle(self, answer: Answer) {
        match (self, answer) {
            (Self::Heartbeat, _) => {}
            (Self::Ack(tx), Answer::Ack) => {
                let _ = tx.send(Ok(()));
            }
            (Self::Chunk(tx), Answer::Chunk(w)) => {
                let _ = tx.send(Ok(w));
            }
            (Self::Ack(tx), Answer::Nack(code)) => {
                let _ = tx.send(Err(LinkError::Refused(code)));
            }
            (Self::Chunk(tx), Answer::Nack(code)) => {
                let _ = tx.send(Err(LinkError::Refused(code)));
            }
            (Self::Ack(tx), Answer::Chunk(_)) => {
                let _ = tx.send(Err(LinkError::WrongReply {
                    expected: "Ack",
                    got: "ChunkAck",
                }));
            }
            (Self::Chunk(tx), Answer::Ack) => {
                let _ = tx.send(Err(LinkError::WrongReply {
                    expected: "ChunkAck",
                    got: "Ack",
                }));
            }
        }
    }
}

/// What the session hands on, in the order the MCU sent it.
#[derive(Debug)]
enum Delivery {
    /// To the consumer.
    Event(LinkEvent),
    /// To the command's waiter.
    Answer(Waiter, Answer),
}

/// An answer from the MCU, before it is matched to its command.
#[derive(Debug, Clone, Copy)]
enum Answer {
    Ack,
    Nack(ErrorCode),
    Chunk(ChunkWindow),
}

struct Command {
    msg: HostToMcu,
    waiter: Waiter,
}

/// Handle to the link task (cheap to clone).
#[derive(Debug, Clone)]
pub struct LinkHandle {
    commands: mpsc::Sender<Command>,
    health: HealthReader,
    /// The MCU's state as the session was told it.
    tracked: TrackedState,
}

impl std::fmt::Debug for Command {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Command").field("msg", &self.msg).finish()
    }
}

impl LinkHandle {
    /// Send `msg` (answered by `Ack`) and wait for the answer.
    pub(crate) async fn request_ack(&self, msg: HostToMcu) -> Result<(), LinkError> {
        let (tx, rx) = oneshot::channel();
        self.request(msg, Waiter::Ack(tx), rx).await
    }

    /// Send `msg` (answered by `ChunkAck`) and wait for the answer.
    pub(crate) async fn request_chunk(&self, msg: HostToMcu) -> Result<ChunkWindow, LinkError> {
        let (tx, rx) = oneshot::channel();
        self.request(msg, Waiter::Chunk(tx), rx).await
    }

    async fn request<T>(
        &self,
        msg: HostToMcu,
        waiter: Waiter,
        rx: oneshot::Receiver<Result<T, LinkError>>,
    ) -> Result<T, LinkError> {
        if !self.state().is_up() {
            return Err(LinkError::NotConnected);
        }
        self.commands
            .send(Command { msg, waiter })
            .await
            .map_err(|_| LinkError::NotConnected)?;
        match tokio::time::timeout(REPLY_TIMEOUT, rx).await {
            Ok(Ok(answer)) => answer,
            Ok(Err(_)) => Err(LinkError::Lost),
            Err(_) => Err(LinkError::Timeout(REPLY_TIMEOUT)),
        }
    }

    /// Snapshot of the link's state and counters (lock-free: never delays
    /// the link).
    pub fn health(&self) -> LinkHealth {
        self.health.snapshot()
    }

    /// The link's connection state alone (lock-free, no copy of the rest).
    pub fn state(&self) -> LinkState {
        self.health.state()
    }
}

/// Start the link task on `target`; its events go to `events`.
pub fn spawn_link(target: LinkTarget, events: mpsc::Sender<LinkEvent>) -> LinkHandle {
    let (writer, health) = HealthWriter::new(target.to_string());
    let (commands, command_rx) = mpsc::channel(256);
    let tracked = TrackedState::default();
    let mut task = LinkTask {
        target,
        events,
        commands: command_rx,
        health: writer,
        tracked: tracked.clone(),
    };
    // The link runs on a thread of its own, real-time where permitted:
    // whatever the rest of the daemon does (SQLite, HTTP, SSE, CSV) and
    // whatever else the machine runs, the heartbeat keeps its period.
    let spawned = std::thread::Builder::new()
        .name("bench-link".into())
        .spawn(move || {
            let scheduling = priority::raise_current_thread(priority::LINK_RT_PRIORITY);
            match &scheduling {
                Scheduling::Fifo { .. } => tracing::info!("link thread: {scheduling}"),
                Scheduling::Normal { .. } => tracing::warn!(
                    "link thread: {scheduling}; the heartbeat may come late on a loaded machine"
                ),
            }
            task.health.update(|h| h.scheduling = scheduling);
            match tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()
            {
                Ok(rt) => rt.block_on(task.run()),
                Err(e) => tracing::error!("cannot start the link's runtime: {e}"),
            }
        });
    if let Err(e) = spawned {
        tracing::error!("cannot start the link thread: {e}");
    }
    LinkHandle {
        commands,
        health,
        tracked,
    }
}

struct LinkTask {
    target: LinkTarget,
    events: mpsc::Sender<LinkEvent>,
    commands: mpsc::Receiver<Command>,
    health: HealthWriter,
    tracked: TrackedState,
}

enum SessionEnd {
    /// The peer is gone or failed; reconnect after a backoff.
    Lost(SessionError),
    /// The event consumer is gone: the daemon is stopping.
    Shutdown,
}

impl LinkTask {
    fn update(&mut self, f: impl FnOnce(&mut LinkHealth)) {
        self.health.update(f);
    }

    async fn run(mut self) {
        let mut backoff = BACKOFF_MIN;
        loop {
            self.update(|h| h.state = LinkState::Connecting);
            let reason = match open_transport(&self.target).await {
                Ok(stream) => {
                    let started = Instant::now();
                    match self.session(stream).await {
                        SessionEnd::Shutdown => return,
                        SessionEnd::Lost(reason) => {
                            if started.elapsed() > Duration::from_secs(2) {
                                backoff = BACKOFF_MIN;
                            }
                            reason
                        }
                    }
                }
                Err(e) => SessionError::Open {
                    target: self.target.to_string(),
                    message: e.to_string(),
                },
            };
            tracing::warn!(target = %self.target, %reason, "link down; retrying in {backoff:?}");
            self.update(|h| h.disconnected(&reason.to_string()));
            self.fail_pending_commands();
            tokio::time::sleep(backoff).await;
            backoff = (backoff * 2).min(BACKOFF_MAX);
        }
    }

    /// Drop commands queued while no MCU was there (their senders see `Lost`).
    fn fail_pending_commands(&mut self) {
        while self.commands.try_recv().is_ok() {}
    }

    async fn session<S: AsyncRead + AsyncWrite + Send + 'static>(
        &mut self,
        stream: S,
    ) -> SessionEnd {
        let (reader, writer) = tokio::io::split(stream);
        // A new session knows nothing of the MCU's state until it is told.
        self.tracked.set(None);
        let mut session = Session::new(reader, writer, self.tracked.clone());
        let end = self.session_inner(&mut session).await;
        self.tracked.set(None);
        // Counted from the first byte, handshake included.
        self.health.end_session(&session.counters());
        if let SessionEnd::Lost(reason) = &end
            && session.handshaken
            && self
                .events
                .send(LinkEvent::Disconnected(reason.clone()))
                .await
                .is_err()
        {
            return SessionEnd::Shutdown;
        }
        end
    }

    async fn session_inner<R: AsyncRead + Unpin, W: AsyncWrite + Unpin>(
        &mut self,
        session: &mut Session<R, W>,
    ) -> SessionEnd {
        let health = &mut self.health;
        let hello = match session.handshake(|c| health.live(c)).await {
            Ok(hello) => hello,
            Err(reason) => {
                self.update(|h| h.handshake_failed());
                return SessionEnd::Lost(reason);
            }
        };
        tracing::info!(
            firmware = %hello.firmware_name,
            version = %hello.firmware_version,
            "link connected"
        );
        session.handshaken = true;
        self.update(|h| h.connected(&hello, session.rtt_us));
        if self.events.send(LinkEvent::Connected(hello)).await.is_err() {
            return SessionEnd::Shutdown;
        }
        self.serve(session).await
    }

    /// The connected session: heartbeats on their period whatever else
    /// happens (the MCU's messages wait in a bounded backlog for the
    /// consumer; while it is full the link stops reading, so an accelerated
    /// bench waits for our acknowledgements — nothing is dropped), commands,
    /// and the liveness of the link from the MCU's answers.
    async fn serve<R: AsyncRead + Unpin, W: AsyncWrite + Unpin>(
        &mut self,
        s: &mut Session<R, W>,
    ) -> SessionEnd {
        let mut heartbeat = tokio::time::interval(HEARTBEAT_PERIOD);
        heartbeat.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        let mut buf = vec![0u8; 4096];
        let mut backlog: VecDeque<Delivery> = VecDeque::new();
        let mut liveness = LinkState::Connected;
        let end = loop {
            let room = backlog.len() < BACKLOG_MAX;
            tokio::select! {
                biased;
                _ = heartbeat.tick() => {
                    if let Err(e) = s.heartbeat() {
                        break SessionEnd::Lost(e);
                    }
                    let silent = s.last_answer.elapsed();
                    if silent >= LOST_AFTER {
                        break SessionEnd::Lost(SessionError::Silent {
                            silent_ms: silent.as_millis() as u64,
                        });
                    }
                    let now = if silent >= STALE_AFTER { LinkState::Stale } else { LinkState::Connected };
                    if now != liveness {
                        liveness = now;
                        let silent_ms = silent.as_millis() as u64;
                        self.health.update(|h| h.liveness(now, silent_ms));
                        backlog.push_back(Delivery::Event(LinkEvent::Liveness { state: now, silent_ms }));
                    }
                    self.health.live(&s.counters());
                }
                cmd = self.commands.recv() => {
                    let Some(cmd) = cmd else { return SessionEnd::Shutdown };
                    if let Err(e) = s.command(cmd) {
                        break SessionEnd::Lost(e);
                    }
                }
                // Writes go out from their own arm, so that a peer that
                // stops taking bytes never stops the reading (nor the
                // liveness checks): a blocking write on each side — ours to
                // the bench, the bench's (QEMU's UART) to us — was a deadlock.
                written = s.writer.write(s.unsent.as_slices().0), if !s.unsent.is_empty() => {
                    match written {
                        Ok(0) => break SessionEnd::Lost(SessionError::Closed(ClosedAt::Write)),
                        Ok(n) => {
                            s.unsent.drain(..n);
                        }
                        Err(e) => break SessionEnd::Lost(SessionError::Write(e.to_string())),
                    }
                }
                permit = self.events.reserve(), if !backlog.is_empty() => {
                    let Ok(permit) = permit else { return SessionEnd::Shutdown };
                    let mut permit = Some(permit);
                    while let Some(item) = backlog.pop_front() {
                        match item {
                            // An answer is handed over once everything the
                            // MCU sent before it is with the consumer.
                            Delivery::Answer(waiter, answer) => waiter.settle(answer),
                            Delivery::Event(ev) => {
                                let p = match permit.take() {
                                    Some(p) => p,
                                    None => match self.events.try_reserve() {
                                        Ok(p) => p,
                                        Err(_) => {
                                            backlog.push_front(Delivery::Event(ev));
                                            break;
                                        }
                                    },
                                };
                                p.send(ev);
                            }
                        }
                    }
                }
                read = s.reader.read(&mut buf), if room => {
                    let n = match read {
                        Ok(0) => break SessionEnd::Lost(SessionError::Closed(ClosedAt::Eof)),
                        Ok(n) => n,
                        Err(e) => break SessionEnd::Lost(SessionError::Read(e.to_string())),
                    };
                    let received = Instant::now();
                    let mut frames = Vec::new();
                    s.decoder.push(&buf[..n], |env| frames.push(env));
                    let mut ended = None;
                    for env in frames {
                        if let Some(answered) = s.settle_reply(&env.msg) {
                            backlog.push_back(answered);
                        }
                        if let Some(why) = s.on_frame(&env.msg) {
                            ended = Some(why);
                        }
                        backlog.push_back(Delivery::Event(LinkEvent::Message(env.msg, received)));
                        if ended.is_some() {
                            break;
                        }
                    }
                    self.health.live(&s.counters());
                    if let Some(why) = ended {
                        break SessionEnd::Lost(why);
                    }
                    if s.newest_mcu_time_us.saturating_sub(s.acked_mcu_time_us) >= ACK_STEP_US
                        && let Err(e) = s.heartbeat()
                    {
                        break SessionEnd::Lost(e);
                    }
                }
            }
        };
        // What came before the end goes to the consumer before the end itself.
        for item in backlog {
            match item {
                Delivery::Answer(waiter, answer) => waiter.settle(answer),
                Delivery::Event(ev) => {
                    if self.events.send(ev).await.is_err() {
                        return SessionEnd::Shutdown;
                    }
                }
            }
        }
        end
    }
}

/// One connected session: the two halves, the decoder, the outgoing
/// sequence, and the commands waiting for an answer.
struct Session<R, W> {
    reader: R,
    writer: W,
    /// Encoded frames not yet taken by the port, in order.
    unsent: VecDeque<u8>,
    decoder: HostDecoder,
    seq: SeqCounter,
    /// Frames waiting for their `Ack`/`Nack`/`ChunkAck` (heartbeats too,
    /// without a requester, for the round-trip time), with their command.
    pending: VecDeque<(u32, Instant, CommandKind, Waiter)>,
    /// The MCU's state as it has told it (shared with the client).
    tracked: TrackedState,
    newest_mcu_time_us: u64,
    acked_mcu_time_us: u64,
    epoch: Instant,
    tx_frames: u64,
    tx_bytes: u64,
    rtt_us: Option<u64>,
    /// When the MCU last answered one of our frames (its liveness).
    last_answer: Instant,
    /// Newest sample sequence number seen (reset detection).
    newest_sample_seq: Option<u32>,
    /// Answers to no frame of ours, or of the wrong kind.
    protocol_violations: u64,
    last_heartbeat: Option<Instant>,
    /// Longest time between two heartbeats sent, µs.
    heartbeat_worst_gap_us: u64,
    handshaken: bool,
}

impl<R, W: AsyncWrite + Unpin> Session<R, W> {
    fn new(reader: R, writer: W, tracked: TrackedState) -> Self {
        Self {
            reader,
            writer,
            unsent: VecDeque::new(),
            decoder: HostDecoder::new(),
            seq: SeqCounter::new(),
            pending: VecDeque::new(),
            tracked,
            newest_mcu_time_us: 0,
            acked_mcu_time_us: 0,
            epoch: Instant::now(),
            tx_frames: 0,
            tx_bytes: 0,
            rtt_us: None,
            last_answer: Instant::now(),
            newest_sample_seq: None,
            protocol_violations: 0,
            last_heartbeat: None,
            heartbeat_worst_gap_us: 0,
            handshaken: false,
        }
    }

    fn counters(&self) -> SessionCounters {
        SessionCounters {
            rx: *self.decoder.counters(),
            tx_frames: self.tx_frames,
            tx_bytes: self.tx_bytes,
            rtt_us: self.rtt_us,
            protocol_violations: self.protocol_violations,
            heartbeat_worst_gap_us: self.heartbeat_worst_gap_us,
        }
    }

    /// Look at a frame received in session: settle the command it answers,
    /// follow the MCU's clock and sample sequence. Returns why the session
    /// ends with it (the MCU reset, announced or not).
    fn on_frame(&mut self, msg: &McuToHost) -> Option<SessionError> {
        self.tracked.follow(msg);
        match msg {
            McuToHost::State(ankle_protocol::StateChange {
                reason: Reason::McuReset,
                ..
            }) => Some(SessionError::McuReset),
            McuToHost::Telemetry(t) => {
                let time_back = self.newest_mcu_time_us.saturating_sub(t.mcu_time_us);
                let seq_back = self
                    .newest_sample_seq
                    .map_or(0, |n| -(t.sample_seq.wrapping_sub(n) as i32).min(0));
                let reset = self.newest_sample_seq.is_some_and(|n| {
                    ankle_analysis::accounting::is_reset(
                        n,
                        self.newest_mcu_time_us,
                        t.sample_seq,
                        t.mcu_time_us,
                        RESET_SEQ_BACK as usize,
                    )
                });
                if time_back > RESET_TIME_BACK_US || reset {
                    return Some(SessionError::UnannouncedReset {
                        from_us: self.newest_mcu_time_us,
                        to_us: t.mcu_time_us,
                        from_seq: self.newest_sample_seq.unwrap_or(0),
                        to_seq: t.sample_seq,
                    });
                }
                self.newest_mcu_time_us = self.newest_mcu_time_us.max(t.mcu_time_us);
                if seq_back == 0 {
                    self.newest_sample_seq = Some(t.sample_seq);
                }
                None
            }
            _ => None,
        }
    }

    /// Encode one message and queue it for the port (the session's write
    /// arm sends it); returns its sequence number.
    fn write(&mut self, msg: HostToMcu) -> Result<u32, SessionError> {
        if self.unsent.len() > UNSENT_MAX {
            return Err(SessionError::WriteStalled {
                bytes: self.unsent.len(),
            });
        }
        let env = self.seq.envelope(msg);
        let mut buf = [0u8; ankle_protocol::MAX_FRAME_LEN];
        let frame = encode_frame(&env, &mut buf).map_err(SessionError::Encode)?;
        self.unsent.extend(frame.iter().copied());
        self.tx_frames += 1;
        self.tx_bytes += frame.len() as u64;
        Ok(env.seq)
    }

    fn heartbeat(&mut self) -> Result<(), SessionError> {
        let now = Instant::now();
        if let Some(last) = self.last_heartbeat {
            let gap = now.duration_since(last);
            let gap_us = gap.as_micros() as u64;
            // Logged when late and a new worst of the session (bounded).
            if gap >= HEARTBEAT_LATE_WARN && gap_us > self.heartbeat_worst_gap_us {
                tracing::warn!(
                    "heartbeat late: {:.1} ms since the previous one (period {HEARTBEAT_PERIOD:?})",
                    gap.as_secs_f64() * 1e3
                );
            }
            self.heartbeat_worst_gap_us = self.heartbeat_worst_gap_us.max(gap_us);
            crate::metrics::heartbeat_gap(gap);
        }
        self.last_heartbeat = Some(now);
        let ack = self.newest_mcu_time_us;
        let host_time_us = self.epoch.elapsed().as_micros() as u64;
        self.write(HostToMcu::Heartbeat {
            host_time_us,
            ack_mcu_time_us: ack,
        })
        .map(|seq| self.expect_answer(seq, CommandKind::Heartbeat, Waiter::Heartbeat))?;
        self.acked_mcu_time_us = ack;
        Ok(())
    }

    /// Remember that frame `seq` will be answered (at most 256 remembered).
    fn expect_answer(&mut self, seq: u32, command: CommandKind, waiter: Waiter) {
        self.pending
            .push_back((seq, Instant::now(), command, waiter));
        while self.pending.len() > 256 {
            self.pending.pop_front();
        }
    }

    fn command(&mut self, cmd: Command) -> Result<(), SessionError> {
        let kind = cmd.msg.kind();
        let seq = self.write(cmd.msg)?;
        self.expect_answer(seq, kind, cmd.waiter);
        Ok(())
    }

    /// Match an `Ack`/`Nack`/`ChunkAck` to the command it answers (the
    /// MCU's liveness and the round trip are taken now; the answer is
    /// handed to its waiter in delivery order).
    fn settle_reply(&mut self, msg: &McuToHost) -> Option<Delivery> {
        let (seq, answer) = match *msg {
            McuToHost::Ack { seq } => (seq, Answer::Ack),
            McuToHost::Nack { seq, code } => (seq, Answer::Nack(code)),
            McuToHost::ChunkAck {
                seq,
                next_offset,
                window,
            } => (
                seq,
                Answer::Chunk(ChunkWindow {
                    next_offset,
                    window,
                }),
            ),
            _ => return None,
        };
        match self.pending.iter().position(|(s, ..)| *s == seq) {
            Some(pos) => {
                if let Some((_, sent, command, waiter)) = self.pending.remove(pos) {
                    // The state the answer leads to, before anything
                    // later is read (and before the waiter hears of it).
                    self.tracked.answered(
                        command,
                        match answer {
                            Answer::Nack(code) => Err(code),
                            Answer::Ack | Answer::Chunk(_) => Ok(()),
                        },
                    );
                    self.last_answer = Instant::now();
                    self.rtt_us = Some(sent.elapsed().as_micros() as u64);
                    if matches!(
                        (&waiter, answer),
                        (Waiter::Ack(_), Answer::Chunk(_)) | (Waiter::Chunk(_), Answer::Ack)
                    ) {
                        self.protocol_violations += 1;
                    }
                    if matches!(waiter, Waiter::Heartbeat) {
                        return None;
                    }
                    return Some(Delivery::Answer(waiter, answer));
                }
                None
            }
            // An answer to no frame of ours (or one answered already).
            None => {
                self.protocol_violations += 1;
                None
            }
        }
    }
}

impl<R: AsyncRead + Unpin, W: AsyncWrite + Unpin> Session<R, W> {
    /// Write the queued bytes (the handshake's `Hello`) by `until`; what
    /// the port did not take by then stays queued.
    async fn send_unsent(&mut self, until: Instant) -> Result<(), SessionError> {
        while !self.unsent.is_empty() {
            let left = until.saturating_duration_since(Instant::now());
            let chunk = self.unsent.as_slices().0;
            match tokio::time::timeout(left, self.writer.write(chunk)).await {
                Err(_) => return Ok(()),
                Ok(Ok(0)) => return Err(SessionError::Closed(ClosedAt::Handshake)),
                Ok(Ok(n)) => {
                    self.unsent.drain(..n);
                }
                Ok(Err(e)) => return Err(SessionError::Write(e.to_string())),
            }
        }
        Ok(())
    }

    /// `Hello` until a `HelloReply` with our version and fingerprint
    /// arrives; `progress` sees the counters after every read (a wrong baud
    /// rate shows as bytes and bad frames, not as a dead wire).
    async fn handshake(
        &mut self,
        mut progress: impl FnMut(&SessionCounters),
    ) -> Result<HelloReply, SessionError> {
        let deadline = Instant::now() + HANDSHAKE_TIMEOUT;
        let mut buf = vec![0u8; 1024];
        while Instant::now() < deadline {
            let sent = Instant::now();
            let resend = sent + HELLO_RESEND;
            let hello_seq = self.write(HostToMcu::hello())?;
            self.send_unsent(resend.min(deadline)).await?;
            progress(&self.counters());
            while Instant::now() < resend.min(deadline) {
                let wait = resend
                    .min(deadline)
                    .saturating_duration_since(Instant::now());
                let n = match tokio::time::timeout(wait, self.reader.read(&mut buf)).await {
                    Err(_) => break,
                    Ok(Ok(0)) => return Err(SessionError::Closed(ClosedAt::Handshake)),
                    Ok(Ok(n)) => n,
                    Ok(Err(e)) => return Err(SessionError::Read(e.to_string())),
                };
                let mut frames = Vec::new();
                self.decoder.push(&buf[..n], |env| frames.push(env));
                progress(&self.counters());
                for env in frames {
                    match env.msg {
                        McuToHost::HelloReply(reply) => {
                            check_hello_reply(&reply).map_err(SessionError::Handshake)?;
                            self.rtt_us = Some(sent.elapsed().as_micros() as u64);
                            self.last_answer = Instant::now();
                            return Ok(reply);
                        }
                        McuToHost::Nack { seq, code } if seq == hello_seq => {
                            return Err(SessionError::HelloRefused(code));
                        }
                        // Anything else (telemetry of a previous session) is stale.
                        _ => {}
                    }
                }
            }
        }
        Err(SessionError::NoHelloReply(HANDSHAKE_TIMEOUT))
    }
}
