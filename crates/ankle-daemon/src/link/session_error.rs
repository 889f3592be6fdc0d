//! Why a link session ended, or never began: one variant per cause, so the
//! run manager decides on the kind of the end (a loss of the MCU, a reset)
//! and not on the words of its message. The messages are what the API and
//! the run's events show (`GET /bench` `link.last_error`, a failed run's
//! `reason`).

use std::time::Duration;

use ankle_protocol::{ErrorCode, FrameError, HandshakeError};

/// Which way the port went quiet for good.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ClosedAt {
    /// The MCU side took no more bytes (a write of 0).
    Write,
    /// The MCU side sent end of file.
    Eof,
    /// Either, before the handshake was done.
    Handshake,
}

/// Why a session ended.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SessionError {
    /// The port could not be opened.
    #[error("cannot open {target}: {message}")]
    Open {
        /// The port, socket or address.
        target: String,
        /// The operating system's words.
        message: String,
    },
    /// The MCU side closed the port.
    #[error("link closed {}", match .0 {
        ClosedAt::Write => "by the MCU side (write)",
        ClosedAt::Eof => "by the MCU side (EOF)",
        ClosedAt::Handshake => "during the handshake",
    })]
    Closed(ClosedAt),
    /// Reading the port failed.
    #[error("link read failed: {0}")]
    Read(String),
    /// Writing the port failed.
    #[error("link write failed: {0}")]
    Write(String),
    /// The MCU side stopped taking bytes and the queue filled.
    #[error("link write stalled ({bytes} bytes the MCU side does not take)")]
    WriteStalled {
        /// Bytes queued.
        bytes: usize,
    },
    /// A message of ours could not be framed (a bug: every message fits).
    #[error("encode: {0}")]
    Encode(FrameError),
    /// The MCU speaks another protocol version or schema.
    #[error("handshake: {0}")]
    Handshake(HandshakeError),
    /// The MCU answered our `Hello` with a `Nack`.
    #[error("the MCU refused our Hello: {0:?}")]
    HelloRefused(ErrorCode),
    /// No `HelloReply` came in time.
    #[error("no HelloReply within {0:?}")]
    NoHelloReply(Duration),
    /// The MCU stopped answering heartbeats and commands (`LOST_AFTER`).
    #[error("link lost (no answer for {silent_ms} ms)")]
    Silent {
        /// How long it was silent, ms.
        silent_ms: u64,
    },
    /// The MCU announced its reset (`State` with reason `McuReset`).
    #[error("MCU reset")]
    McuReset,
    /// The MCU's clock or sample sequence went back: it restarted without
    /// saying so (SPEC §6.1).
    #[error(
        "MCU reset (unannounced: MCU time {from_us} µs → {to_us} µs, sample {from_seq} → {to_seq})"
    )]
    UnannouncedReset {
        /// Newest MCU time before, µs.
        from_us: u64,
        /// The MCU time that went back, µs.
        to_us: u64,
        /// Newest sample sequence before.
        from_seq: u32,
        /// The sample sequence that went back.
        to_seq: u32,
    },
}

impl SessionError {
    /// The MCU itself went away (silent or reset), rather than the port or
    /// the protocol failing: a run's reason says so as it is; any other
    /// end reads "link lost: …".
    pub fn is_mcu_gone(&self) -> bool {
        matches!(
            self,
            Self::Silent { .. } | Self::McuReset | Self::UnannouncedReset { .. }
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_messages_the_api_shows() {
        assert_eq!(
            SessionError::Closed(ClosedAt::Eof).to_string(),
            "link closed by the MCU side (EOF)"
        );
        assert_eq!(
            SessionError::Silent { silent_ms: 505 }.to_string(),
            "link lost (no answer for 505 ms)"
        );
        let reset = SessionError::UnannouncedReset {
            from_us: 9_000,
            to_us: 10,
            from_seq: 9,
            to_seq: 0,
        };
        assert!(reset.to_string().starts_with("MCU reset (unannounced"));
        assert!(reset.is_mcu_gone() && SessionError::McuReset.is_mcu_gone());
        assert!(!SessionError::Closed(ClosedAt::Write).is_mcu_gone());
    }
}
