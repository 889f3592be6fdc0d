//! The firmware's step cost over a run: every period's instruction count
//! (reported by the firmware in `Actuate`), summarised as median, p99 and
//! maximum.

use ankle_protocol::plant_link::StepCost;

/// Instruction counts of one kind of period.
#[derive(Debug, Clone, Default)]
pub struct CostRecorder {
    counts: Vec<u32>,
}

impl CostRecorder {
    /// Forget what was recorded.
    pub fn clear(&mut self) {
        self.counts.clear();
    }

    /// Record one period.
    pub fn push(&mut self, instructions: u32) {
        self.counts.push(instructions);
    }

    /// Median (lower), 99th percentile (nearest rank) and maximum; zeros
    /// when nothing was recorded.
    pub fn summary(&self) -> StepCost {
        let mut sorted = self.counts.clone();
        sorted.sort_unstable();
        let n = sorted.len();
        if n == 0 {
            return StepCost::default();
        }
        // Nearest rank: the smallest value with at least p % of the values at or below it.
        let rank = |p: usize| sorted[(n * p).div_ceil(100).clamp(1, n) - 1];
        StepCost {
            periods: u32::try_from(n).unwrap_or(u32::MAX),
            median: rank(50),
            p99: rank(99),
            max: sorted[n - 1],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_summary() {
        let mut c = CostRecorder::default();
        assert_eq!(c.summary(), StepCost::default());
        for v in (1..=200).rev() {
            c.push(v);
        }
        let s = c.summary();
        assert_eq!((s.periods, s.median, s.p99, s.max), (200, 100, 198, 200));
        c.clear();
        c.push(7);
        let s = c.summary();
        assert_eq!((s.periods, s.median, s.p99, s.max), (1, 7, 7, 7));
    }
}
