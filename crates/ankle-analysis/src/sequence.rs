//! Sample sequence accounting: samples the MCU produced that never arrived.

use serde::{Deserialize, Serialize};

/// What the telemetry sequence numbers say about lost samples.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct SequenceStats {
    /// Samples missing between received ones (sum of the gaps' sizes).
    pub missing_samples: u64,
    /// Places where at least one sample was missing.
    pub sequence_gaps: u64,
    /// Samples whose sequence number was not after the previous one
    /// (duplicate or reordered); they are still counted in the metrics.
    pub out_of_order_samples: u64,
}

/// Streaming sequence checker; sequence numbers are `u32` and wrap.
#[derive(Debug, Clone, Default)]
pub struct SequenceTracker {
    last_seq: Option<u32>,
    stats: SequenceStats,
}

impl SequenceTracker {
    /// Account for the next received sequence number.
    pub fn push(&mut self, seq: u32) {
        if let Some(last) = self.last_seq {
            let step = seq.wrapping_sub(last);
            // A forward step of more than half the range is read as going back.
            if step == 0 || step > u32::MAX / 2 {
                self.stats.out_of_order_samples += 1;
                return;
            }
            if step > 1 {
                self.stats.sequence_gaps += 1;
                self.stats.missing_samples += u64::from(step - 1);
            }
        }
        self.last_seq = Some(seq);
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
    fn wrap_around_is_contiguous_and_duplicates_are_flagged() {
        let s = stats(&[u32::MAX - 1, u32::MAX, 0, 0, 1]);
        assert_eq!(s.missing_samples, 0);
        assert_eq!(s.out_of_order_samples, 1);
    }
}
