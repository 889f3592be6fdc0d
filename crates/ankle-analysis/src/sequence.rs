//! Sample sequence accounting: samples the MCU produced that never arrived.

use serde::{Deserialize, Serialize};

use crate::accounting::{REORDER_WINDOW, reset_distance};

/// What the telemetry sequence numbers say about lost samples, each counter
/// one event, judged against the previous sample pushed (the metrics see the
/// samples in the order given; the daemon gives them after its
/// [`crate::SampleAccounting`], which undoes reordering and drops duplicates).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct SequenceStats {
    /// Samples missing: the numbers the sample sequence skipped and that
    /// never came later (the daemon: the accounting's `missing_samples`,
    /// which also counts the head and tail against the MCU's own count).
    pub missing_samples: u64,
    /// Forward steps of the sample sequence that skipped at least one number
    /// (a swapped pair makes one, though its skipped sample comes next).
    pub sequence_gaps: u64,
    /// Samples whose sequence number is behind the newest by at most twice
    /// the reorder window (128) and was not seen yet: arrived after a later
    /// sample. Not duplicates, not resets, not missing.
    pub out_of_order_samples: u64,
    /// Samples whose sequence number was already seen (sent twice).
    #[serde(default)]
    pub duplicate_samples: u64,
    /// MCU resets: a sequence number more than twice the reorder window
    /// (128) behind the newest (the sequence restarts there; SPEC §6.1).
    #[serde(default)]
    pub mcu_resets: u64,
}

/// Streaming sequence checker; sequence numbers are `u32` and wrap.
#[derive(Debug, Clone, Default)]
pub struct SequenceTracker {
    last_seq: Option<u32>,
    /// Bit i: sequence number `last_seq − i` was seen (i < 64).
    seen: u64,
    stats: SequenceStats,
}

impl SequenceTracker {
    /// Account for the next received sequence number.
    pub fn push(&mut self, seq: u32) {
        let Some(last) = self.last_seq else {
            self.last_seq = Some(seq);
            self.seen = 1;
            return;
        };
        let step = seq.wrapping_sub(last) as i32;
        if step > 0 {
            let step = step as u32;
            self.seen = if step >= 64 {
                1
            } else {
                (self.seen << step) | 1
            };
            if step > 1 {
                self.stats.sequence_gaps += 1;
                self.stats.missing_samples += u64::from(step - 1);
            }
            self.last_seq = Some(seq);
            return;
        }
        let back = i64::from(step).unsigned_abs();
        if back > reset_distance(REORDER_WINDOW) as u64 {
            self.stats.mcu_resets += 1;
            self.last_seq = Some(seq);
            self.seen = 1;
        } else if back < 64 && self.seen & (1 << back) != 0 {
            self.stats.duplicate_samples += 1;
        } else {
            // A sample skipped earlier arrives after all: out of order, not missing.
            self.stats.out_of_order_samples += 1;
            self.stats.missing_samples = self.stats.missing_samples.saturating_sub(1);
            if back < 64 {
                self.seen |= 1 << back;
            }
        }
    }

    /// The counts so far.
    pub fn stats(&self) -> SequenceStats {
        self.stats
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stats(seqs: &[u32]) -> SequenceStats {
        let mut t = SequenceTracker::default();
        seqs.iter().for_each(|&s| t.push(s));
        t.stats()
    }

    #[test]
    fn contiguous_sequence_has_no_loss() {
        assert_eq!(stats(&[5, 6, 7, 8]), SequenceStats::default());
    }

    #[test]
    fn gaps_count_missing_samples() {
        let s = stats(&[0, 1, 4, 5, 9]);
        assert_eq!(s.missing_samples, 5);
        assert_eq!(s.sequence_gaps, 2);
        assert_eq!(s.out_of_order_samples, 0);
    }

    #[test]
    fn wrap_around_is_contiguous_and_duplicates_are_not_out_of_order() {
        let s = stats(&[u32::MAX - 1, u32::MAX, 0, 0, 1]);
        assert_eq!(s.missing_samples, 0);
        assert_eq!(s.duplicate_samples, 1);
        assert_eq!(s.out_of_order_samples, 0);
    }

    #[test]
    fn a_swap_is_out_of_order_and_a_jump_back_is_one_reset() {
        let s = stats(&[0, 2, 1, 3, 4, 2]);
        assert_eq!((s.out_of_order_samples, s.missing_samples), (1, 0));
        assert_eq!(s.duplicate_samples, 1);
        let seqs: Vec<u32> = (0..2000).chain(1000..1010).collect();
        let s = stats(&seqs);
        assert_eq!(s.mcu_resets, 1);
        assert_eq!(
            s.duplicate_samples + s.out_of_order_samples + s.missing_samples,
            0
        );
    }
}
