//! Link state and health counters, as `GET /api/v1/bench` shows them, and
//! how the link publishes them.
//!
//! The link thread is the only writer ([`HealthWriter`]); readers (the HTTP
//! handlers of `/bench` and `/health`, SSE, the run manager) hold a
//! [`HealthReader`]. Publishing is lock-free (`arc-swap`): the writer swaps
//! in a new immutable snapshot and never waits for a reader, however many
//! there are and however long they hold an old snapshot (a preempted HTTP
//! worker cannot delay the heartbeat, as one holding a mutex could). The
//! slow-changing part (state, firmware, history) is re-published only when
//! it changes; the session's counters, after every read, are a small `Copy`
//! value next to it, so both are always seen together.

use std::collections::VecDeque;
use std::sync::Arc;

use ankle_protocol::{HelloReply, SCHEMA_FINGERPRINT};
use arc_swap::ArcSwap;
use serde::Serialize;
use utoipa::ToSchema;

use super::SessionCounters;
use super::priority::Scheduling;
use crate::clock::now_rfc3339;

/// Entries kept in [`LinkHealth::history`].
pub const HISTORY_LEN: usize = 32;

/// Connection state of the link.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum LinkState {
    /// Not connected; waiting to retry.
    Disconnected,
    /// Opening the port or handshaking.
    Connecting,
    /// Handshake done; the MCU answers our heartbeats.
    Connected,
    /// Handshake done, but the MCU has not answered for
    /// [`super::STALE_AFTER`]; at [`super::LOST_AFTER`] the link is lost.
    Stale,
}

impl LinkState {
    /// Whether an MCU is connected and answering.
    pub fn is_connected(self) -> bool {
        self == Self::Connected
    }

    /// Whether a session is up (connected or stale): commands may be sent.
    pub fn is_up(self) -> bool {
        matches!(self, Self::Connected | Self::Stale)
    }
}

/// One entry of the link's event history.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, ToSchema)]
pub struct LinkHistoryEntry {
    /// Host time, RFC 3339.
    pub at: String,
    /// What happened (connected, stale, lost and why, handshake failed …).
    pub text: String,
}

/// What the MCU said about itself in its `HelloReply`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, ToSchema)]
pub struct FirmwareInfo {
    /// Firmware name.
    pub name: String,
    /// Firmware version.
    pub version: String,
    /// Protocol version.
    pub protocol_version: u16,
    /// Schema fingerprint, hex.
    pub schema_fingerprint: String,
    /// Most PMAs per side.
    pub pmas_per_side_max: u8,
    /// Encoder counts per revolution.
    pub encoder_counts_per_rev: u32,
    /// Control period, µs.
    pub control_period_us: u32,
    /// Highest telemetry rate, Hz.
    pub max_telemetry_hz: u32,
    /// Most points of a point table.
    pub max_trajectory_points: u32,
    /// `true` for the virtual MCU (accepts emulator commands).
    pub is_virtual: bool,
}

impl From<&HelloReply> for FirmwareInfo {
    fn from(h: &HelloReply) -> Self {
        let c = &h.capabilities;
        Self {
            name: h.firmware_name.to_string(),
            version: h.firmware_version.to_string(),
            protocol_version: h.protocol_version,
            schema_fingerprint: format!("{:#018x}", h.schema_fingerprint),
            pmas_per_side_max: c.pmas_per_side_max,
            encoder_counts_per_rev: c.encoder_counts_per_rev,
            control_period_us: c.control_period_us,
            max_telemetry_hz: c.max_telemetry_hz,
            max_trajectory_points: c.max_trajectory_points,
            is_virtual: c.is_virtual,
        }
    }
}

/// Counters of the link since the daemon started (all sessions).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, ToSchema)]
pub struct LinkTotals {
    /// Bytes received.
    pub rx_bytes: u64,
    /// Good frames received.
    pub rx_frames: u64,
    /// Frames sent.
    pub tx_frames: u64,
    /// Bytes sent.
    pub tx_bytes: u64,
    /// Frames with a CRC mismatch.
    pub crc_errors: u64,
    /// Frames with invalid COBS.
    pub cobs_errors: u64,
    /// Frames too short, too long, or undecodable.
    pub other_frame_errors: u64,
    /// Places where the MCU's envelope sequence skipped.
    pub seq_gaps: u64,
    /// Frames missing according to the envelope sequence.
    pub frames_missing: u64,
    /// Answers to no command of ours, or of another kind than the command gets.
    pub protocol_violations: u64,
}

impl LinkTotals {
    /// Frames that failed to decode (CRC, COBS, runt, oversize, payload).
    pub fn corrupted_frames(&self) -> u64 {
        self.crc_errors + self.cobs_errors + self.other_frame_errors
    }

    fn add(&self, s: &SessionCounters) -> Self {
        let c = &s.rx;
        Self {
            rx_bytes: self.rx_bytes + c.bytes,
            rx_frames: self.rx_frames + u64::from(c.frames_ok),
            tx_frames: self.tx_frames + s.tx_frames,
            tx_bytes: self.tx_bytes + s.tx_bytes,
            protocol_violations: self.protocol_violations + s.protocol_violations,
            crc_errors: self.crc_errors + u64::from(c.crc_errors),
            cobs_errors: self.cobs_errors + u64::from(c.cobs_errors),
            other_frame_errors: self.other_frame_errors
                + u64::from(c.runts)
                + u64::from(c.oversize)
                + u64::from(c.decode_errors),
            seq_gaps: self.seq_gaps + u64::from(c.seq_gaps),
            frames_missing: self.frames_missing + c.frames_missing,
        }
    }
}

/// State and health of the link.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, ToSchema)]
pub struct LinkHealth {
    /// Where the link goes (serial path or TCP address).
    pub target: String,
    /// Connection state.
    pub state: LinkState,
    /// The connected MCU (last one, when disconnected).
    pub firmware: Option<FirmwareInfo>,
    /// Our schema fingerprint, hex.
    pub host_schema_fingerprint: String,
    /// Counters over all sessions.
    pub counters: LinkTotals,
    /// Last round-trip time (command → Ack), µs.
    pub rtt_us: Option<u64>,
    /// Successful handshakes so far.
    pub connects: u64,
    /// Since when the current session is up, RFC 3339.
    pub connected_since: Option<String>,
    /// Why the link last went down; cleared by the next successful
    /// handshake (it stays in `history`).
    pub last_error: Option<String>,
    /// Handshakes that failed (no answer, wrong version or fingerprint, refused).
    pub handshake_failures: u64,
    /// How long the MCU has not answered, ms, while `stale`.
    pub silent_ms: Option<u64>,
    /// Longest time between two heartbeats the host sent in the current (or
    /// last) session, µs — the host's side of the MCU watchdog.
    pub heartbeat_worst_gap_us: u64,
    /// How the host's link thread (which sends the heartbeat) is scheduled:
    /// `fifo` (real-time priority) or `normal` with the reason the real-time
    /// policy was refused — then the heartbeat may come late under heavy load.
    pub scheduling: Scheduling,
    /// The link's last events, oldest first (at most [`HISTORY_LEN`]).
    #[schema(value_type = Vec<LinkHistoryEntry>)]
    pub history: VecDeque<LinkHistoryEntry>,
    #[serde(skip)]
    closed: LinkTotals,
}

impl LinkHealth {
    /// A link to `target` that has not connected yet.
    pub fn new(target: String) -> Self {
        Self {
            target,
            state: LinkState::Disconnected,
            firmware: None,
            host_schema_fingerprint: format!("{SCHEMA_FINGERPRINT:#018x}"),
            counters: LinkTotals::default(),
            rtt_us: None,
            connects: 0,
            connected_since: None,
            last_error: None,
            handshake_failures: 0,
            silent_ms: None,
            heartbeat_worst_gap_us: 0,
            scheduling: Scheduling::default(),
            history: VecDeque::new(),
            closed: LinkTotals::default(),
        }
    }

    fn note(&mut self, text: String) {
        // A retry failing the same way again updates its entry.
        if let Some(last) = self.history.back_mut()
            && last.text == text
        {
            last.at = now_rfc3339();
            return;
        }
        self.history.push_back(LinkHistoryEntry {
            at: now_rfc3339(),
            text,
        });
        while self.history.len() > HISTORY_LEN {
            self.history.pop_front();
        }
    }

    pub(crate) fn connected(&mut self, hello: &HelloReply, rtt_us: Option<u64>) {
        self.state = LinkState::Connected;
        self.firmware = Some(hello.into());
        self.connects += 1;
        self.connected_since = Some(now_rfc3339());
        self.rtt_us = rtt_us;
        self.silent_ms = None;
        self.last_error = None;
        self.note(format!(
            "connected: {} {}",
            hello.firmware_name, hello.firmware_version
        ));
    }

    pub(crate) fn liveness(&mut self, state: LinkState, silent_ms: u64) {
        self.state = state;
        if state == LinkState::Stale {
            self.silent_ms = Some(silent_ms);
            self.note(format!("stale: no answer for {silent_ms} ms"));
        } else {
            self.silent_ms = None;
            self.note(format!("answering again after {silent_ms} ms"));
        }
    }

    pub(crate) fn live(&mut self, s: &SessionCounters) {
        self.counters = self.closed.add(s);
        self.heartbeat_worst_gap_us = s.heartbeat_worst_gap_us;
        if s.rtt_us.is_some() {
            self.rtt_us = s.rtt_us;
        }
    }

    /// Freeze the session's counters (`live` folded them in last).
    pub(crate) fn end_session(&mut self) {
        self.closed = self.counters;
    }

    pub(crate) fn handshake_failed(&mut self) {
        self.handshake_failures += 1;
    }

    pub(crate) fn disconnected(&mut self, reason: &str) {
        self.state = LinkState::Disconnected;
        self.connected_since = None;
        self.silent_ms = None;
        // A stale round-trip time would read as a live one.
        self.rtt_us = None;
        self.last_error = Some(reason.to_owned());
        self.note(format!("down: {reason}"));
    }
}

/// One published state of the link: the slow-changing part and, while a
/// session is up, its counters.
#[derive(Debug)]
struct Published {
    status: Arc<LinkHealth>,
    live: Option<SessionCounters>,
}

/// The link's side: the only writer of the link's health.
#[derive(Debug)]
pub(crate) struct HealthWriter {
    /// The writer's own copy, changed in place.
    master: LinkHealth,
    /// The last published copy of `master`.
    status: Arc<LinkHealth>,
    /// The current session's counters, folded into `master` at its end.
    live: Option<SessionCounters>,
    shared: Arc<ArcSwap<Published>>,
}

/// A reader of the link's health (cheap to clone; never blocks the link).
#[derive(Debug, Clone)]
pub(crate) struct HealthReader(Arc<ArcSwap<Published>>);

impl HealthWriter {
    /// The health of a link to `target` that has not connected yet, and its reader.
    pub(crate) fn new(target: String) -> (Self, HealthReader) {
        let status = Arc::new(LinkHealth::new(target));
        let shared = Arc::new(ArcSwap::from_pointee(Published {
            status: status.clone(),
            live: None,
        }));
        let writer = Self {
            master: (*status).clone(),
            status,
            live: None,
            shared: shared.clone(),
        };
        (writer, HealthReader(shared))
    }

    /// Change the slow-changing part (state, history …) and publish it.
    pub(crate) fn update(&mut self, f: impl FnOnce(&mut LinkHealth)) {
        f(&mut self.master);
        self.status = Arc::new(self.master.clone());
        self.publish();
    }

    /// Publish the session's counters (after every read and heartbeat).
    pub(crate) fn live(&mut self, counters: &SessionCounters) {
        self.live = Some(*counters);
        self.publish();
    }

    /// The session ended with these counters: freeze them into the totals.
    pub(crate) fn end_session(&mut self, counters: &SessionCounters) {
        self.live = None;
        self.update(|h| {
            h.live(counters);
            h.end_session();
        });
    }

    fn publish(&self) {
        self.shared.store(Arc::new(Published {
            status: self.status.clone(),
            live: self.live,
        }));
    }
}

impl HealthReader {
    /// The whole state and counters, as one consistent snapshot.
    pub(crate) fn snapshot(&self) -> LinkHealth {
        let p = self.0.load();
        let mut h = (*p.status).clone();
        if let Some(c) = &p.live {
            h.live(c);
        }
        h
    }

    /// Just the connection state (no copy of the rest).
    pub(crate) fn state(&self) -> LinkState {
        self.0.load().status.state
    }
}

#[cfg(test)]
mod tests {
    use std::sync::mpsc;
    use std::time::Duration;

    use super::*;

    fn counters(rx_bytes: u64) -> SessionCounters {
        let mut c = SessionCounters::default();
        c.rx.bytes = rx_bytes;
        c
    }

    /// The property the heartbeat depends on: with every reader holding a
    /// snapshot (parked, as a preempted HTTP worker would be), the link's
    /// publishing goes on — a writer that waited for a reader (a mutex)
    /// would never get through, and this test would fail at the bound
    /// below, which only tells a hang from progress (it is no speed target).
    #[test]
    fn publishing_never_waits_for_readers_holding_snapshots() {
        let (mut writer, reader) = HealthWriter::new("test".into());
        writer.live(&counters(1));
        let (release_tx, release_rx) = mpsc::channel::<()>();
        let release_rx = Arc::new(std::sync::Mutex::new(release_rx));
        let (held_tx, held_rx) = mpsc::channel();
        let readers: Vec<_> = (0..8)
            .map(|_| {
                let reader = reader.clone();
                let held_tx = held_tx.clone();
                let release_rx = release_rx.clone();
                std::thread::spawn(move || {
                    // Guards (arc-swap's fast, borrowed reads) beyond its
                    // per-thread slots, and owned snapshots.
                    let guards: Vec<_> = (0..32).map(|_| reader.0.load()).collect();
                    let owned = reader.0.load_full();
                    let seen = reader.snapshot().counters.rx_bytes;
                    held_tx.send(()).expect("test alive");
                    let _ = release_rx.lock().expect("not poisoned").recv();
                    // What a reader holds does not change under it.
                    assert!(guards.iter().all(|g| g.live.map(|c| c.rx.bytes) == Some(1)));
                    assert_eq!(owned.live.map(|c| c.rx.bytes), Some(1));
                    seen
                })
            })
            .collect();
        for _ in 0..8 {
            held_rx.recv().expect("reader started");
        }
        let (done_tx, done_rx) = mpsc::channel();
        let publisher = std::thread::spawn(move || {
            for i in 2..=10_000 {
                writer.live(&counters(i));
                if i % 1000 == 0 {
                    writer.update(|h| h.liveness(LinkState::Stale, i));
                }
            }
            done_tx.send(()).expect("test alive");
            writer
        });
        let published = done_rx.recv_timeout(Duration::from_secs(60));
        drop(release_tx);
        assert!(
            published.is_ok(),
            "the link's publish waited for readers holding snapshots"
        );
        let writer = publisher.join().expect("publisher");
        for r in readers {
            assert_eq!(r.join().expect("reader"), 1);
        }
        let now = reader.snapshot();
        assert_eq!(now.counters.rx_bytes, 10_000);
        assert_eq!(now.state, LinkState::Stale);
        assert_eq!(reader.state(), LinkState::Stale);
        drop(writer);
    }

    #[test]
    fn a_session_end_freezes_its_counters_into_the_totals() {
        let (mut writer, reader) = HealthWriter::new("test".into());
        writer.live(&counters(100));
        assert_eq!(reader.snapshot().counters.rx_bytes, 100);
        writer.end_session(&counters(150));
        writer.update(|h| h.disconnected("gone"));
        let h = reader.snapshot();
        assert_eq!(h.counters.rx_bytes, 150);
        assert_eq!(h.state, LinkState::Disconnected);
        // The next session counts on from the totals.
        writer.live(&counters(7));
        assert_eq!(reader.snapshot().counters.rx_bytes, 157);
    }
}
