//! The streaming decoder against random, truncated, corrupted, oversize and
//! concatenated streams: no panic, every good frame recovered, errors counted.

use ankle_protocol::samples::mcu_to_host_samples;
use ankle_protocol::*;
use proptest::prelude::*;

/// The sample MCU messages as (envelope, frame), with consecutive seq numbers from `first_seq`.
fn sample_frames(first_seq: u32) -> Vec<(Envelope<McuToHost>, Vec<u8>)> {
    mcu_to_host_samples()
        .into_iter()
        .enumerate()
        .map(|(i, (_, msg))| {
            let envelope = Envelope {
                seq: first_seq.wrapping_add(i as u32),
                msg,
            };
            let frame = encode_frame_bytes(&envelope);
            (envelope, frame)
        })
        .collect()
}

fn encode_frame_bytes<M: serde::Serialize>(envelope: &Envelope<M>) -> Vec<u8> {
    let mut buf = [0u8; MAX_FRAME_LEN];
    encode_frame(envelope, &mut buf)
        .expect("sample encodes")
        .to_vec()
}

fn decode_all(stream: &[u8]) -> (Vec<Envelope<McuToHost>>, LinkCounters) {
    let mut decoder = HostDecoder::new();
    let mut got = Vec::new();
    decoder.push(stream, |e| got.push(e));
    (got, *decoder.counters())
}

/// Non-empty zero-separated pieces that are terminated by a 0x00.
fn terminated_pieces(bytes: &[u8]) -> usize {
    let Some(last_zero) = bytes.iter().rposition(|&b| b == 0) else {
        return 0;
    };
    bytes[..=last_zero]
        .split(|&b| b == 0)
        .filter(|p| !p.is_empty())
        .count()
}

#[test]
fn concatenated_frames_are_all_recovered_in_order() {
    let frames = sample_frames(100);
    let stream: Vec<u8> = frames.iter().flat_map(|(_, f)| f.clone()).collect();
    let (got, counters) = decode_all(&stream);
    let expected: Vec<_> = frames.into_iter().map(|(e, _)| e).collect();
    assert_eq!(got, expected);
    assert_eq!(counters.frames_ok as usize, expected.len());
    assert_eq!(counters.frames_bad(), 0);
    assert_eq!(counters.seq_gaps, 0);
    assert_eq!(counters.bytes, stream.len() as u64);
}

#[test]
fn oversize_frame_is_dropped_and_counted() {
    let (good, frame) = sample_frames(0).swap_remove(1);
    let mut stream = vec![0x55u8; 1_000];
    stream.push(0);
    stream.extend_from_slice(&frame);
    let (got, counters) = decode_all(&stream);
    assert_eq!(got, vec![good]);
    assert_eq!(counters.oversize, 1);
    assert_eq!(counters.frames_bad(), 1);
}

#[test]
fn frame_of_exactly_max_len_is_accepted_and_one_more_byte_is_oversize() {
    // A body of N − 1 bytes is the most the default decoder holds.
    let mut decoder = HostDecoder::new();
    for _ in 0..MAX_FRAME_LEN - 1 {
        assert!(decoder.feed(0x01).is_none());
    }
    // 255 × 0x01 is valid COBS of 254 zero bytes: not an oversize, a runt/CRC/decode error.
    let end = decoder.feed(0).expect("frame ended");
    assert!(!matches!(end, Err(FrameError::Oversize)), "{end:?}");
    for _ in 0..MAX_FRAME_LEN {
        assert!(decoder.feed(0x01).is_none());
    }
    assert_eq!(decoder.feed(0), Some(Err(FrameError::Oversize)));
}

#[test]
fn truncated_frame_without_separator_swallows_the_next_one() {
    // COBS property, documented in SPEC.md: a frame cut short merges with the
    // next one; a sender that prefixes 0x00 after a reset avoids the loss.
    let frames = sample_frames(0);
    let (_, first) = &frames[1];
    let (second_env, second) = &frames[2];
    let cut = &first[..first.len() / 2];

    let merged: Vec<u8> = cut.iter().chain(second).copied().collect();
    let (got, counters) = decode_all(&merged);
    assert!(got.is_empty());
    assert_eq!(counters.frames_bad(), 1);

    let separated: Vec<u8> = cut.iter().chain(&[0]).chain(second).copied().collect();
    let (got, counters) = decode_all(&separated);
    assert_eq!(got, vec![second_env.clone()]);
    assert_eq!(counters.frames_bad(), 1);
}

#[test]
fn good_crc_with_unknown_variant_is_a_decode_error() {
    // Variant index 200 does not exist in McuToHost.
    let bogus = encode_frame_bytes(&Envelope { seq: 1, msg: 200u8 });
    // A valid message followed by a stray byte inside the CRC-protected payload.
    let trailing = encode_frame_bytes(&Envelope {
        seq: 2,
        msg: (McuToHost::Ack { seq: 1 }, 7u8),
    });
    let (got, counters) = decode_all(&[bogus, trailing].concat());
    assert!(got.is_empty());
    assert_eq!(counters.decode_errors, 2);
    assert_eq!(counters.crc_errors, 0);
}

#[test]
fn crc_error_is_classified_as_such() {
    let (_, frame) = sample_frames(0).swap_remove(1);
    let mut body = cobs::decode_vec(&frame[..frame.len() - 1]).expect("cobs");
    let i = body.len() / 2;
    body[i] ^= 0x40;
    let mut corrupted = cobs::encode_vec(&body);
    corrupted.push(0);
    let mut decoder = HostDecoder::new();
    let results: Vec<_> = corrupted.iter().filter_map(|&b| decoder.feed(b)).collect();
    assert!(
        matches!(results.as_slice(), [Err(FrameError::Crc { .. })]),
        "{results:?}"
    );
    assert_eq!(decoder.counters().crc_errors, 1);
}

fn ack_stream(seqs: &[u32]) -> Vec<u8> {
    let mut stream = Vec::new();
    for &seq in seqs {
        stream.extend(encode_frame_bytes(&Envelope {
            seq,
            msg: McuToHost::Ack { seq },
        }));
    }
    stream
}

#[test]
fn sequence_gaps_and_restarts_are_counted() {
    let (got, counters) = decode_all(&ack_stream(&[0u32, 1, 2, 5, 6, 0, 1, u32::MAX, 0]));
    assert_eq!(got.len(), 9);
    // 2 → 5: a gap of 2 missing; 6 → 0 and 1: numbers seen already, within
    // the window (duplicates, not a restart); 1 → MAX: older than the first
    // frame, so never expected (a restart); MAX → 0 is in order (wrap).
    assert_eq!(counters.seq_gaps, 2);
    assert_eq!(counters.frames_missing, 2);
    assert_eq!(counters.frames_duplicate, 2);
    assert_eq!(counters.frames_late, 0);
}

#[test]
fn a_reordered_frame_is_late_not_missing_and_a_long_jump_back_is_a_restart() {
    // 3 and 4 swapped: 4 opens a gap of one, 3 closes it.
    let (_, counters) = decode_all(&ack_stream(&[0, 1, 2, 4, 3, 5]));
    assert_eq!(
        (
            counters.seq_gaps,
            counters.frames_missing,
            counters.frames_late,
            counters.frames_duplicate
        ),
        (1, 0, 1, 0)
    );
    // 100 frames, then the peer starts again from 0 (back by 99 > the window).
    let seqs: Vec<u32> = (0..100).chain(0..10).collect();
    let (_, counters) = decode_all(&ack_stream(&seqs));
    assert_eq!(
        (
            counters.seq_gaps,
            counters.frames_missing,
            counters.frames_duplicate
        ),
        (1, 0, 0)
    );
}

#[test]
fn lone_zero_bytes_are_ignored() {
    let (good, frame) = sample_frames(0).swap_remove(0);
    let stream: Vec<u8> = [&[0u8, 0, 0][..], &frame, &[0, 0]].concat();
    let (got, counters) = decode_all(&stream);
    assert_eq!(got, vec![good]);
    assert_eq!(counters.frames_bad(), 0);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1_000))]

    /// Arbitrary bytes: never a panic, every byte counted, every terminated
    /// piece is either a good frame or a counted error.
    #[test]
    fn random_bytes_never_panic_and_are_all_accounted(bytes in prop::collection::vec(any::<u8>(), 0..4_096)) {
        let (got, counters) = decode_all(&bytes);
        prop_assert_eq!(counters.bytes, bytes.len() as u64);
        prop_assert_eq!(got.len() as u64 + counters.frames_bad(), terminated_pieces(&bytes) as u64);
    }

    /// Garbage (possibly containing 0x00), then a 0x00, then a good frame, many
    /// times: every good frame comes out in order and every garbage piece is
    /// counted as an error.
    #[test]
    fn good_frames_survive_between_garbage(
        garbage in prop::collection::vec(prop::collection::vec(any::<u8>(), 0..300), 1..12),
        first_seq in any::<u32>(),
    ) {
        let frames = sample_frames(first_seq);
        let mut stream = Vec::new();
        let mut expected = Vec::new();
        let mut bad_pieces = 0;
        for (junk, (env, frame)) in garbage.iter().zip(frames.iter().cycle()) {
            stream.extend_from_slice(junk);
            stream.push(0);
            bad_pieces += terminated_pieces(&[junk.as_slice(), &[0]].concat());
            stream.extend_from_slice(frame);
            expected.push(env.clone());
        }
        let (got, counters) = decode_all(&stream);
        prop_assert_eq!(got, expected);
        prop_assert_eq!(counters.frames_bad(), bad_pieces as u64);
    }

    /// One bit flipped anywhere but the terminator of the middle frame: the
    /// neighbours come through and the damaged frame never yields a message.
    #[test]
    fn a_corrupted_frame_is_rejected_and_its_neighbours_kept(pick in 0usize..14, bit in any::<prop::sample::Index>()) {
        let frames = sample_frames(0);
        let (a, fa) = &frames[pick % frames.len()];
        let (_, fb) = &frames[(pick + 1) % frames.len()];
        let (c, fc) = &frames[(pick + 2) % frames.len()];
        let mut damaged = fb.clone();
        let body_bits = (damaged.len() - 1) * 8;
        let k = bit.index(body_bits);
        damaged[k / 8] ^= 1 << (k % 8);
        let stream: Vec<u8> = [fa.as_slice(), &damaged, fc].concat();
        let (got, counters) = decode_all(&stream);
        prop_assert_eq!(got, vec![a.clone(), c.clone()]);
        prop_assert!(counters.frames_bad() >= 1);
    }

    /// Frames cut at a random point and followed by 0x00: the rest survives.
    #[test]
    fn truncated_frames_followed_by_a_separator_lose_only_themselves(cut in any::<prop::sample::Index>(), pick in 0usize..14) {
        let frames = sample_frames(0);
        let (_, victim) = &frames[pick % frames.len()];
        let (next, fnext) = &frames[(pick + 1) % frames.len()];
        let k = cut.index(victim.len() - 1); // drop at least the terminator
        let stream: Vec<u8> = [&victim[..k], &[0], fnext.as_slice()].concat();
        let (got, counters) = decode_all(&stream);
        prop_assert_eq!(got, vec![next.clone()]);
        prop_assert_eq!(counters.frames_bad(), u64::from(k > 0));
    }

    /// Byte-wise feeding and slices of any split give the same result.
    #[test]
    fn chunking_does_not_matter(splits in prop::collection::vec(any::<prop::sample::Index>(), 0..20)) {
        let frames = sample_frames(7);
        let stream: Vec<u8> = frames.iter().flat_map(|(_, f)| f.clone()).collect();
        let mut cuts: Vec<usize> = splits.iter().map(|i| i.index(stream.len() + 1)).collect();
        cuts.sort_unstable();
        let mut decoder = HostDecoder::new();
        let mut got = Vec::new();
        let mut start = 0;
        for &end in cuts.iter().chain(std::iter::once(&stream.len())) {
            decoder.push(&stream[start..end], |e| got.push(e));
            start = end;
        }
        prop_assert_eq!(got.len(), frames.len());
        prop_assert_eq!(*decoder.counters(), decode_all(&stream).1);
    }
}
