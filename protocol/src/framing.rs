//! Framing: `COBS(postcard(envelope) ‖ CRC-32/ISO-HDLC(payload) as u32 LE) ‖ 0x00`.
//!
//! Encoding runs postcard's `CrcModifier` flavour over its `Cobs` flavour over a
//! `Slice`: the CRC sees the postcard payload, the COBS encoder sees payload
//! and CRC, and the COBS flavour appends the 0x00 terminator. Decoding undoes
//! COBS with the `cobs` crate (the one postcard uses) and checks the CRC with
//! postcard's CRC deserialiser flavour.

use core::marker::PhantomData;

use crc::{CRC_32_ISO_HDLC, Crc};
use postcard::ser_flavors::{Cobs, Slice, crc::CrcModifier};
use serde::{Deserialize, Serialize, de::DeserializeOwned};

use crate::messages::{Envelope, HostToMcu, McuToHost};

/// Largest frame on the wire, terminator included, in bytes.
pub const MAX_FRAME_LEN: usize = 256;

/// Bytes of the CRC trailer inside the COBS body.
pub const CRC_LEN: usize = 4;

/// CRC-32/ISO-HDLC (poly 0x04C11DB7 reflected, init and xorout 0xFFFFFFFF):
/// the CRC zlib computes. Table-driven, table built at compile time.
pub static CRC32: Crc<u32> = Crc::<u32>::new(&CRC_32_ISO_HDLC);

/// Upper bound on a `HostToMcu` frame (delimiter included), from postcard's
/// maximum serialised size of the largest message plus CRC, COBS overhead and
/// the 0x00.
pub const HOST_TO_MCU_MAX_FRAME_LEN: usize = max_frame_len(
    <Envelope<HostToMcu> as postcard::experimental::max_size::MaxSize>::POSTCARD_MAX_SIZE,
);

/// Upper bound on a `McuToHost` frame (delimiter included), as above.
pub const MCU_TO_HOST_MAX_FRAME_LEN: usize = max_frame_len(
    <Envelope<McuToHost> as postcard::experimental::max_size::MaxSize>::POSTCARD_MAX_SIZE,
);

const fn max_frame_len(payload_max: usize) -> usize {
    cobs::max_encoding_length(payload_max + CRC_LEN) + 1
}

/// Compile-time proof that the largest message of either direction fits a frame.
const _: () = {
    assert!(HOST_TO_MCU_MAX_FRAME_LEN <= MAX_FRAME_LEN);
    assert!(MCU_TO_HOST_MAX_FRAME_LEN <= MAX_FRAME_LEN);
};

/// Why a frame could not be encoded or decoded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FrameError {
    /// The output buffer is too small for the frame.
    #[error("output buffer too small for the frame")]
    BufferFull,
    /// The encoded frame would exceed [`MAX_FRAME_LEN`].
    #[error("frame of {len} bytes exceeds MAX_FRAME_LEN")]
    TooLong {
        /// Length of the frame, bytes.
        len: usize,
    },
    /// Serialisation failed.
    #[error("postcard serialisation failed: {0}")]
    Encode(postcard::Error),
    /// More bytes than the decoder's buffer arrived before a 0x00.
    #[error("frame longer than the decoder buffer")]
    Oversize,
    /// The body is not valid COBS.
    #[error("invalid COBS encoding")]
    Cobs,
    /// The decoded body is shorter than a CRC trailer plus the smallest envelope.
    #[error("frame body of {len} bytes is too short")]
    Runt {
        /// Decoded length, bytes.
        len: usize,
    },
    /// The CRC trailer does not match the payload.
    #[error("CRC mismatch: trailer {received:#010x}, computed {computed:#010x}")]
    Crc {
        /// CRC in the trailer.
        received: u32,
        /// CRC of the payload.
        computed: u32,
    },
    /// CRC good but the payload is not a valid message (schema mismatch, trailing bytes).
    #[error("undecodable payload: {0}")]
    Decode(postcard::Error),
}

/// Smallest decoded body: seq (1) + message tag (1) + CRC (4).
pub const MIN_BODY_LEN: usize = 2 + CRC_LEN;

/// Encode `envelope` as one complete frame (terminator included) into `buf`,
/// returning the used prefix.
pub fn encode_frame<'a, M: Serialize>(
    envelope: &Envelope<M>,
    buf: &'a mut [u8],
) -> Result<&'a [u8], FrameError> {
    let cobs = Cobs::try_new(Slice::new(buf)).map_err(map_encode_error)?;
    let flavor = CrcModifier::new(cobs, CRC32.digest());
    let frame = postcard::serialize_with_flavor(envelope, flavor).map_err(map_encode_error)?;
    if frame.len() > MAX_FRAME_LEN {
        return Err(FrameError::TooLong { len: frame.len() });
    }
    Ok(frame)
}

fn map_encode_error(e: postcard::Error) -> FrameError {
    match e {
        postcard::Error::SerializeBufferFull => FrameError::BufferFull,
        other => FrameError::Encode(other),
    }
}

/// Encode into an owned buffer (no allocator needed: a `heapless::Vec` of
/// [`MAX_FRAME_LEN`] bytes; it derefs to `&[u8]`, `.to_vec()` gives a std `Vec`).
pub fn encode_frame_vec<M: Serialize>(
    envelope: &Envelope<M>,
) -> Result<heapless::Vec<u8, MAX_FRAME_LEN>, FrameError> {
    let mut buf = [0u8; MAX_FRAME_LEN];
    let frame = encode_frame(envelope, &mut buf)?;
    heapless::Vec::from_slice(frame).map_err(|_| FrameError::BufferFull)
}

/// Decode one frame in place. `frame` is the COBS body, with or without the
/// trailing 0x00; it is overwritten by the decoded bytes.
pub fn decode_frame<M: DeserializeOwned>(frame: &mut [u8]) -> Result<Envelope<M>, FrameError> {
    let body_len = match frame.last() {
        Some(0) => frame.len() - 1,
        _ => frame.len(),
    };
    let body = &mut frame[..body_len];
    let len = cobs::decode_in_place(body).map_err(|_| FrameError::Cobs)?;
    decode_payload_with_crc(&body[..len])
}

/// Decode a COBS-decoded body `payload ‖ crc32-LE`.
pub fn decode_payload_with_crc<M: DeserializeOwned>(
    body: &[u8],
) -> Result<Envelope<M>, FrameError> {
    if body.len() < MIN_BODY_LEN {
        return Err(FrameError::Runt { len: body.len() });
    }
    match postcard::take_from_bytes_crc32::<Envelope<M>>(body, CRC32.digest()) {
        Ok((envelope, [])) => Ok(envelope),
        Ok((_, _trailing)) => {
            Err(crc_error(body)
                .unwrap_or(FrameError::Decode(postcard::Error::DeserializeBadEncoding)))
        }
        Err(e) => Err(crc_error(body).unwrap_or(FrameError::Decode(e))),
    }
}

/// `Some(FrameError::Crc)` if the trailer of `body` does not match its payload.
fn crc_error(body: &[u8]) -> Option<FrameError> {
    let (payload, trailer) = body.split_at(body.len().checked_sub(CRC_LEN)?);
    let received = u32::from_le_bytes(trailer.try_into().ok()?);
    let computed = CRC32.checksum(payload);
    (received != computed).then_some(FrameError::Crc { received, computed })
}

/// Link-health counters of one receiving direction.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct LinkCounters {
    /// Bytes fed to the decoder.
    pub bytes: u64,
    /// Frames decoded successfully.
    pub frames_ok: u32,
    /// Frames whose CRC did not match.
    pub crc_errors: u32,
    /// Frames that were not valid COBS.
    pub cobs_errors: u32,
    /// Frames too short to hold an envelope and CRC.
    pub runts: u32,
    /// Frames longer than the decoder buffer (discarded up to the next 0x00).
    pub oversize: u32,
    /// Frames with a good CRC whose payload did not decode (schema mismatch).
    pub decode_errors: u32,
    /// Sequence discontinuities seen in good frames.
    pub seq_gaps: u32,
    /// Frames missing: numbers skipped by forward sequence jumps and not
    /// received later (a reordered frame is not missing).
    pub frames_missing: u64,
    /// Frames that arrived after a later one (their number had been
    /// skipped; they are no longer missing).
    #[serde(default)]
    pub frames_late: u32,
    /// Frames whose sequence number had been seen already.
    #[serde(default)]
    pub frames_duplicate: u32,
}

impl LinkCounters {
    /// Frames rejected for any reason.
    pub fn frames_bad(&self) -> u64 {
        [
            self.crc_errors,
            self.cobs_errors,
            self.runts,
            self.oversize,
            self.decode_errors,
        ]
        .iter()
        .map(|&n| u64::from(n))
        .sum()
    }

    fn count_error(&mut self, e: &FrameError) {
        let slot = match e {
            FrameError::Oversize => &mut self.oversize,
            FrameError::Cobs => &mut self.cobs_errors,
            FrameError::Runt { .. } => &mut self.runts,
            FrameError::Crc { .. } => &mut self.crc_errors,
            FrameError::Decode(_) => &mut self.decode_errors,
            FrameError::BufferFull | FrameError::TooLong { .. } | FrameError::Encode(_) => {
                return;
            }
        };
        *slot = slot.saturating_add(1);
    }
}

/// Outcome of [`SeqTracker::observe`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SeqEvent {
    /// First frame seen, or exactly the expected number.
    InOrder,
    /// Forward jump: this many frames are missing (so far).
    Gap {
        /// Missing frames.
        missing: u32,
    },
    /// A frame counted missing by an earlier [`SeqEvent::Gap`] arrived after
    /// all (reordered on the link): one frame less is missing.
    Late,
    /// A number already seen (a frame delivered twice).
    Duplicate,
    /// The number went back by more than [`SeqTracker::WINDOW`]: the peer
    /// restarted. The tracker follows from this number.
    Backwards,
}

/// Tracks one direction's envelope sequence numbers: the newest number
/// seen and which of the [`SeqTracker::WINDOW`] numbers before it arrived,
/// so that a reordered frame is not a loss and a duplicate not a restart.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SeqTracker {
    last: Option<u32>,
    /// Bit i: number `last − i` was seen.
    seen: u64,
    /// How many numbers, up to `last`, the window covers since the first
    /// frame (at most 64): an older number was never expected, so it is a
    /// restart, not a late frame.
    span: u32,
}

impl SeqTracker {
    /// How far behind the newest number a frame may arrive and still be
    /// taken as reordered or duplicated rather than a restart.
    pub const WINDOW: u32 = 63;

    /// Record `seq` and classify it against the numbers seen.
    pub fn observe(&mut self, seq: u32) -> SeqEvent {
        let Some(last) = self.last else {
            self.last = Some(seq);
            self.seen = 1;
            self.span = 1;
            return SeqEvent::InOrder;
        };
        let ahead = seq.wrapping_sub(last);
        // Jumps of less than half the range count as forward.
        if ahead != 0 && ahead < 1 << 31 {
            self.last = Some(seq);
            self.seen = if ahead >= 64 {
                1
            } else {
                (self.seen << ahead) | 1
            };
            self.span = self.span.saturating_add(ahead).min(64);
            return match ahead - 1 {
                0 => SeqEvent::InOrder,
                missing => SeqEvent::Gap { missing },
            };
        }
        let back = last.wrapping_sub(seq);
        if back > Self::WINDOW || back >= self.span {
            self.last = Some(seq);
            self.seen = 1;
            self.span = 1;
            return SeqEvent::Backwards;
        }
        let bit = 1u64 << back;
        if self.seen & bit != 0 {
            SeqEvent::Duplicate
        } else {
            self.seen |= bit;
            SeqEvent::Late
        }
    }

    /// Forget the history (e.g. after a handshake).
    pub fn reset(&mut self) {
        *self = Self::default();
    }
}

/// Assigns per-direction sequence numbers to outgoing messages.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SeqCounter {
    next: u32,
}

impl SeqCounter {
    /// Start at 0.
    pub const fn new() -> Self {
        Self { next: 0 }
    }

    /// Wrap `msg` in an envelope with the next sequence number.
    pub fn envelope<M>(&mut self, msg: M) -> Envelope<M> {
        let seq = self.next;
        self.next = self.next.wrapping_add(1);
        Envelope { seq, msg }
    }

    /// The number the next envelope will carry.
    pub const fn peek(&self) -> u32 {
        self.next
    }
}

/// Streaming frame reader for messages of type `M`.
///
/// Bytes go in one at a time ([`FrameDecoder::feed`]) or in slices
/// ([`FrameDecoder::push`]). A frame ends at 0x00; a body longer than `N − 1`
/// bytes is dropped up to the next 0x00 and counted as oversize. Every error
/// is counted in [`LinkCounters`]; reading resumes at the byte after the next
/// 0x00. A lone 0x00 (empty frame) is ignored, so a sender may prefix one to
/// flush a receiver's partial frame. No input makes it panic.
#[derive(Debug)]
pub struct FrameDecoder<M, const N: usize = MAX_FRAME_LEN> {
    buf: [u8; N],
    len: usize,
    overflowed: bool,
    counters: LinkCounters,
    seq: SeqTracker,
    _msg: PhantomData<fn() -> M>,
}

/// The host's decoder (receives [`McuToHost`]).
pub type HostDecoder = FrameDecoder<McuToHost>;

/// The MCU's decoder (receives [`HostToMcu`]).
pub type McuDecoder = FrameDecoder<HostToMcu>;

impl<M: DeserializeOwned, const N: usize> Default for FrameDecoder<M, N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<M: DeserializeOwned, const N: usize> FrameDecoder<M, N> {
    /// An empty decoder.
    pub const fn new() -> Self {
        Self {
            buf: [0; N],
            len: 0,
            overflowed: false,
            counters: LinkCounters {
                bytes: 0,
                frames_ok: 0,
                crc_errors: 0,
                cobs_errors: 0,
                runts: 0,
                oversize: 0,
                decode_errors: 0,
                seq_gaps: 0,
                frames_missing: 0,
                frames_late: 0,
                frames_duplicate: 0,
            },
            seq: SeqTracker {
                last: None,
                seen: 0,
                span: 0,
            },
            _msg: PhantomData,
        }
    }

    /// Feed one byte; at the end of a frame returns the decoded envelope or
    /// the reason the frame was rejected.
    pub fn feed(&mut self, byte: u8) -> Option<Result<Envelope<M>, FrameError>> {
        self.counters.bytes = self.counters.bytes.saturating_add(1);
        if byte != 0 {
            self.append(byte);
            return None;
        }
        let result = self.finish_frame()?;
        match &result {
            Ok(envelope) => self.count_good(envelope.seq),
            Err(e) => self.counters.count_error(e),
        }
        Some(result)
    }

    /// Feed a slice; `on_frame` gets every good envelope (errors are only counted).
    pub fn push(&mut self, bytes: &[u8], mut on_frame: impl FnMut(Envelope<M>)) {
        for &b in bytes {
            if let Some(Ok(envelope)) = self.feed(b) {
                on_frame(envelope);
            }
        }
    }

    /// The counters so far.
    pub fn counters(&self) -> &LinkCounters {
        &self.counters
    }

    /// Drop any partial frame and the sequence history (counters are kept).
    pub fn reset(&mut self) {
        self.len = 0;
        self.overflowed = false;
        self.seq.reset();
    }

    /// Bytes of the current partial frame.
    pub fn pending_len(&self) -> usize {
        self.len
    }

    fn append(&mut self, byte: u8) {
        if self.overflowed {
            return;
        }
        // Keep one byte of headroom so that a body is at most N − 1 bytes
        // (frame with terminator ≤ N).
        match self.buf.get_mut(self.len) {
            Some(slot) if self.len + 1 < N => {
                *slot = byte;
                self.len += 1;
            }
            _ => self.overflowed = true,
        }
    }

    fn finish_frame(&mut self) -> Option<Result<Envelope<M>, FrameError>> {
        let len = core::mem::take(&mut self.len);
        if core::mem::take(&mut self.overflowed) {
            return Some(Err(FrameError::Oversize));
        }
        if len == 0 {
            return None;
        }
        Some(decode_frame(&mut self.buf[..len]))
    }

    fn count_good(&mut self, seq: u32) {
        self.counters.frames_ok = self.counters.frames_ok.saturating_add(1);
        match self.seq.observe(seq) {
            SeqEvent::InOrder => {}
            SeqEvent::Gap { missing } => {
                self.counters.seq_gaps = self.counters.seq_gaps.saturating_add(1);
                self.counters.frames_missing = self
                    .counters
                    .frames_missing
                    .saturating_add(u64::from(missing));
            }
            SeqEvent::Late => {
                self.counters.frames_missing = self.counters.frames_missing.saturating_sub(1);
                self.counters.frames_late = self.counters.frames_late.saturating_add(1);
            }
            SeqEvent::Duplicate => {
                self.counters.frames_duplicate = self.counters.frames_duplicate.saturating_add(1);
            }
            SeqEvent::Backwards => {
                self.counters.seq_gaps = self.counters.seq_gaps.saturating_add(1);
            }
        }
    }
}
