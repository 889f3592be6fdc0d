//! The link to the bench MCU over a serial port (tokio-serial) or TCP.
//!
//! One task owns the connection: it opens the port, does the handshake
//! (`Hello` → `HelloReply`, accepted only with our protocol version and
//! schema fingerprint), then keeps the MCU's watchdog fed with a
//! [`HostToMcu::Heartbeat`] every [`HEARTBEAT_PERIOD`] — and sooner, every
//! [`ACK_STEP_US`] of newly received bench time, because the heartbeat's
//! `ack_mcu_time_us` is the flow control of an accelerated virtual MCU. Every
//! message received goes, in order, to the single consumer of
//! [`LinkEvent`]s (the run manager) through a bounded channel: when that
//! consumer falls behind, the link stops reading and stops acknowledging, so
//! an accelerated bench waits instead of losing samples.
//!
//! When the port fails (unplugged, emulator gone: EOF or I/O error) or the
//! MCU reports a reset, the session ends with [`LinkEvent::Disconnected`] and
//! the task reopens the port with exponential backoff
//! ([`BACKOFF_MIN`]..[`BACKOFF_MAX`]).

mod health;
mod transport;

use std::collections::VecDeque;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use ankle_protocol::{
    Envelope, ErrorCode, HelloReply, HostDecoder, HostToMcu, McuToHost, Reason, SeqCounter,
    check_hello_reply, encode_frame,
};
use tokio::io::{AsyncRead, AsyncReadExt, AsyncWrite, AsyncWriteExt};
use tokio::sync::{mpsc, oneshot};

pub use health::{FirmwareInfo, LinkHealth, LinkState, LinkTotals};
pub use transport::{LinkTarget, open_transport};

/// Heartbeat period (wall clock).
pub const HEARTBEAT_PERIOD: Duration = Duration::from_millis(10);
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
    /// The session ended (port error, EOF, MCU reset); a reconnect follows.
    Disconnected(String),
}

/// The MCU's answer to a command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reply {
    /// Accepted.
    Ack,
    /// Refused with this code.
    Nack(ErrorCode),
    /// Point-table flow control (answer to `BeginPoints` / `PointsChunk`).
    ChunkAck {
        /// Next point index the MCU expects.
        next_offset: u32,
        /// Points the host may send beyond `next_offset`.
        window: u16,
    },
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
    /// The frame could not be encoded (a bug: every message fits a frame).
    #[error("cannot encode the message: {0}")]
    Encode(String),
}

struct Command {
    msg: HostToMcu,
    reply: Option<oneshot::Sender<Reply>>,
}

/// Handle to the link task (cheap to clone).
#[derive(Debug, Clone)]
pub struct LinkHandle {
    commands: mpsc::Sender<Command>,
    health: Arc<Mutex<LinkHealth>>,
}

impl std::fmt::Debug for Command {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Command").field("msg", &self.msg).finish()
    }
}

impl LinkHandle {
    /// Send `msg` and wait for the MCU's `Ack`/`Nack` (or `ChunkAck`).
    pub async fn request(&self, msg: HostToMcu) -> Result<Reply, LinkError> {
        if !self.health().state.is_connected() {
            return Err(LinkError::NotConnected);
        }
        let (tx, rx) = oneshot::channel();
        self.commands
            .send(Command {
                msg,
                reply: Some(tx),
            })
            .await
            .map_err(|_| LinkError::NotConnected)?;
        match tokio::time::timeout(REPLY_TIMEOUT, rx).await {
            Ok(Ok(reply)) => Ok(reply),
            Ok(Err(_)) => Err(LinkError::Lost),
            Err(_) => Err(LinkError::Timeout(REPLY_TIMEOUT)),
        }
    }

    /// Send `msg` without waiting for an answer.
    pub async fn send(&self, msg: HostToMcu) -> Result<(), LinkError> {
        self.commands
            .send(Command { msg, reply: None })
            .await
            .map_err(|_| LinkError::NotConnected)
    }

    /// Snapshot of the link's state and counters.
    pub fn health(&self) -> LinkHealth {
        self.health
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }
}

/// Start the link task on `target`; its events go to `events`.
pub fn spawn_link(target: LinkTarget, events: mpsc::Sender<LinkEvent>) -> LinkHandle {
    let health = Arc::new(Mutex::new(LinkHealth::new(target.to_string())));
    let (commands, command_rx) = mpsc::channel(256);
    let task = LinkTask {
        target,
        events,
        commands: command_rx,
        health: health.clone(),
    };
    // The link runs on a thread of its own: whatever the rest of the daemon
    // does (SQLite, HTTP, CSV), the heartbeat keeps its period.
    let spawned = std::thread::Builder::new()
        .name("bench-link".into())
        .spawn(move || {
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
    LinkHandle { commands, health }
}

struct LinkTask {
    target: LinkTarget,
    events: mpsc::Sender<LinkEvent>,
    commands: mpsc::Receiver<Command>,
    health: Arc<Mutex<LinkHealth>>,
}

enum SessionEnd {
    /// The peer is gone or failed; reconnect after a backoff.
    Lost(String),
    /// The event consumer is gone: the daemon is stopping.
    Shutdown,
}

impl LinkTask {
    fn update(&self, f: impl FnOnce(&mut LinkHealth)) {
        f(&mut self.health.lock().unwrap_or_else(|e| e.into_inner()));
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
                Err(e) => format!("cannot open {}: {e}", self.target),
            };
            tracing::warn!(target = %self.target, %reason, "link down; retrying in {backoff:?}");
            self.update(|h| h.disconnected(&reason));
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
        let mut session = Session::new(reader, writer);
        let hello = match session.handshake().await {
            Ok(hello) => hello,
            Err(reason) => return SessionEnd::Lost(reason),
        };
        tracing::info!(
            firmware = %hello.firmware_name,
            version = %hello.firmware_version,
            "link connected"
        );
        self.update(|h| h.connected(&hello, session.rtt_us));
        if self.events.send(LinkEvent::Connected(hello)).await.is_err() {
            return SessionEnd::Shutdown;
        }
        let end = self.serve(&mut session).await;
        self.update(|h| h.end_session(session.decoder.counters()));
        if let SessionEnd::Lost(reason) = &end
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

    async fn serve<R: AsyncRead + Unpin, W: AsyncWrite + Unpin>(
        &mut self,
        s: &mut Session<R, W>,
    ) -> SessionEnd {
        let mut heartbeat = tokio::time::interval(HEARTBEAT_PERIOD);
        heartbeat.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        let mut buf = vec![0u8; 4096];
        loop {
            tokio::select! {
                read = s.reader.read(&mut buf) => {
                    let n = match read {
                        Ok(0) => return SessionEnd::Lost("link closed by the MCU side (EOF)".into()),
                        Ok(n) => n,
                        Err(e) => return SessionEnd::Lost(format!("link read failed: {e}")),
                    };
                    let received = Instant::now();
                    let mut frames = Vec::new();
                    s.decoder.push(&buf[..n], |env| frames.push(env));
                    for env in frames {
                        if let Some(end) = self.on_frame(s, env, received).await {
                            return end;
                        }
                    }
                    self.update(|h| h.live(s.decoder.counters(), s.tx_frames, s.tx_bytes, s.rtt_us));
                    if s.newest_mcu_time_us.saturating_sub(s.acked_mcu_time_us) >= ACK_STEP_US
                        && let Err(e) = s.heartbeat().await
                    {
                        return SessionEnd::Lost(e);
                    }
                }
                cmd = self.commands.recv() => {
                    let Some(cmd) = cmd else { return SessionEnd::Shutdown };
                    if let Err(e) = s.command(cmd).await {
                        return SessionEnd::Lost(e);
                    }
                }
                _ = heartbeat.tick() => {
                    if let Err(e) = s.heartbeat().await {
                        return SessionEnd::Lost(e);
                    }
                }
            }
        }
    }

    async fn on_frame<R, W: AsyncWrite + Unpin>(
        &mut self,
        s: &mut Session<R, W>,
        env: Envelope<McuToHost>,
        received: Instant,
    ) -> Option<SessionEnd> {
        s.settle_reply(&env.msg);
        let reset = matches!(
            env.msg,
            McuToHost::State(ankle_protocol::StateChange {
                reason: Reason::McuReset,
                ..
            })
        );
        if let McuToHost::Telemetry(t) = &env.msg {
            s.newest_mcu_time_us = s.newest_mcu_time_us.max(t.mcu_time_us);
        }
        if self
            .events
            .send(LinkEvent::Message(env.msg, received))
            .await
            .is_err()
        {
            return Some(SessionEnd::Shutdown);
        }
        reset.then(|| SessionEnd::Lost("MCU reset".into()))
    }
}

/// One connected session: the two halves, the decoder, the outgoing
/// sequence, and the commands waiting for an answer.
struct Session<R, W> {
    reader: R,
    writer: W,
    decoder: HostDecoder,
    seq: SeqCounter,
    /// Frames waiting for their `Ack`/`Nack`/`ChunkAck` (heartbeats too,
    /// without a requester, for the round-trip time).
    pending: VecDeque<(u32, Instant, Option<oneshot::Sender<Reply>>)>,
    newest_mcu_time_us: u64,
    acked_mcu_time_us: u64,
    epoch: Instant,
    tx_frames: u64,
    tx_bytes: u64,
    rtt_us: Option<u64>,
}

impl<R, W: AsyncWrite + Unpin> Session<R, W> {
    fn new(reader: R, writer: W) -> Self {
        Self {
            reader,
            writer,
            decoder: HostDecoder::new(),
            seq: SeqCounter::new(),
            pending: VecDeque::new(),
            newest_mcu_time_us: 0,
            acked_mcu_time_us: 0,
            epoch: Instant::now(),
            tx_frames: 0,
            tx_bytes: 0,
            rtt_us: None,
        }
    }

    /// Encode and write one message; returns its sequence number.
    async fn write(&mut self, msg: HostToMcu) -> Result<u32, String> {
        let env = self.seq.envelope(msg);
        let mut buf = [0u8; ankle_protocol::MAX_FRAME_LEN];
        let frame = encode_frame(&env, &mut buf).map_err(|e| format!("encode: {e}"))?;
        self.writer
            .write_all(frame)
            .await
            .map_err(|e| format!("link write failed: {e}"))?;
        self.writer
            .flush()
            .await
            .map_err(|e| format!("link write failed: {e}"))?;
        self.tx_frames += 1;
        self.tx_bytes += frame.len() as u64;
        Ok(env.seq)
    }

    async fn heartbeat(&mut self) -> Result<(), String> {
        let ack = self.newest_mcu_time_us;
        let host_time_us = self.epoch.elapsed().as_micros() as u64;
        self.write(HostToMcu::Heartbeat {
            host_time_us,
            ack_mcu_time_us: ack,
        })
        .await
        .map(|seq| self.expect_answer(seq, None))?;
        self.acked_mcu_time_us = ack;
        Ok(())
    }

    /// Remember that frame `seq` will be answered (at most 256 remembered).
    fn expect_answer(&mut self, seq: u32, reply: Option<oneshot::Sender<Reply>>) {
        self.pending.push_back((seq, Instant::now(), reply));
        while self.pending.len() > 256 {
            self.pending.pop_front();
        }
    }

    async fn command(&mut self, cmd: Command) -> Result<(), String> {
        let seq = self.write(cmd.msg).await?;
        self.expect_answer(seq, cmd.reply);
        Ok(())
    }

    /// Resolve the command an `Ack`/`Nack`/`ChunkAck` answers.
    fn settle_reply(&mut self, msg: &McuToHost) {
        let (seq, reply) = match *msg {
            McuToHost::Ack { seq } => (seq, Reply::Ack),
            McuToHost::Nack { seq, code } => (seq, Reply::Nack(code)),
            McuToHost::ChunkAck {
                seq,
                next_offset,
                window,
            } => (
                seq,
                Reply::ChunkAck {
                    next_offset,
                    window,
                },
            ),
            _ => return,
        };
        if let Some(pos) = self.pending.iter().position(|(s, ..)| *s == seq)
            && let Some((_, sent, tx)) = self.pending.remove(pos)
        {
            self.rtt_us = Some(sent.elapsed().as_micros() as u64);
            if let Some(tx) = tx {
                // The requester may have given up (timeout); nothing to do then.
                let _ = tx.send(reply);
            }
        }
    }
}

impl<R: AsyncRead + Unpin, W: AsyncWrite + Unpin> Session<R, W> {
    /// `Hello` until a `HelloReply` with our version and fingerprint arrives.
    async fn handshake(&mut self) -> Result<HelloReply, String> {
        let deadline = Instant::now() + HANDSHAKE_TIMEOUT;
        let mut buf = vec![0u8; 1024];
        while Instant::now() < deadline {
            let sent = Instant::now();
            let hello_seq = self.write(HostToMcu::hello()).await?;
            let resend = sent + Duration::from_millis(300);
            while Instant::now() < resend.min(deadline) {
                let wait = resend
                    .min(deadline)
                    .saturating_duration_since(Instant::now());
                let n = match tokio::time::timeout(wait, self.reader.read(&mut buf)).await {
                    Err(_) => break,
                    Ok(Ok(0)) => return Err("link closed during the handshake".into()),
                    Ok(Ok(n)) => n,
                    Ok(Err(e)) => return Err(format!("link read failed: {e}")),
                };
                let mut frames = Vec::new();
                self.decoder.push(&buf[..n], |env| frames.push(env));
                for env in frames {
                    match env.msg {
                        McuToHost::HelloReply(reply) => {
                            check_hello_reply(&reply).map_err(|e| e.to_string())?;
                            self.rtt_us = Some(sent.elapsed().as_micros() as u64);
                            return Ok(reply);
                        }
                        McuToHost::Nack { seq, code } if seq == hello_seq => {
                            return Err(format!("the MCU refused our Hello: {code:?}"));
                        }
                        // Anything else (telemetry of a previous session) is stale.
                        _ => {}
                    }
                }
            }
        }
        Err(format!("no HelloReply within {HANDSHAKE_TIMEOUT:?}"))
    }
}
