//! Link state and health counters, as `GET /api/v1/bench` shows them.

use std::collections::VecDeque;

use ankle_protocol::{HelloReply, SCHEMA_FINGERPRINT};
use serde::Serialize;
use utoipa::ToSchema;

use super::SessionCounters;
use crate::store::now_rfc3339;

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
