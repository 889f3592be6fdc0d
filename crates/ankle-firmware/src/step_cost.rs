//! What each control step costs on the MCU, summarised on the MCU: the
//! STM32F103 board times every `Mcu::step` with the DWT cycle counter and
//! reports median / p99 / max per kind of period at the end of a run, in the
//! same `Info` `Log` line as the PIL firmware (whose plant sums up its
//! instruction counts instead) — [`end_of_run_line`].
//!
//! No heap and no sample buffer: a histogram of [`BINS`] bins of
//! [`BIN_WIDTH`] counts per kind (2 KiB each); the median and the p99 are
//! the upper edge of their bin (so within [`BIN_WIDTH`] above the true
//! value: 256 cycles, 0.36 % of a 1 ms period at 72 MHz), the maximum is
//! exact. Counts from the last bin's edge up (≥ 131 072 cycles, 1.8 ms) all
//! fall into the last bin.

use ankle_protocol::LOG_TEXT_LEN;
use ankle_protocol::plant_link::{PeriodKind, StepCost};

/// Width of a histogram bin, counts (cycles or instructions).
pub const BIN_WIDTH: u32 = 256;
/// Bins per kind of period.
pub const BINS: usize = 512;

/// The costs of one kind of period.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StepHistogram {
    bins: [u32; BINS],
    periods: u32,
    max: u32,
}

impl Default for StepHistogram {
    fn default() -> Self {
        Self::new()
    }
}

impl StepHistogram {
    /// Empty.
    pub const fn new() -> Self {
        Self {
            bins: [0; BINS],
            periods: 0,
            max: 0,
        }
    }

    /// Forget what was recorded.
    pub fn clear(&mut self) {
        *self = Self::new();
    }

    /// Record one step of `cost` counts.
    pub fn record(&mut self, cost: u32) {
        let bin = ((cost / BIN_WIDTH) as usize).min(BINS - 1);
        self.bins[bin] = self.bins[bin].saturating_add(1);
        self.periods = self.periods.saturating_add(1);
        self.max = self.max.max(cost);
    }

    /// Median and p99 (nearest rank, the upper edge of the bin holding
    /// them, at most the maximum) and the maximum; zeros when empty.
    pub fn summary(&self) -> StepCost {
        if self.periods == 0 {
            return StepCost::default();
        }
        let n = u64::from(self.periods);
        let rank = |p: u64| (n * p).div_ceil(100).clamp(1, n);
        let at_rank = |rank: u64| {
            let mut seen = 0u64;
            for (i, &count) in self.bins.iter().enumerate() {
                seen += u64::from(count);
                if seen >= rank {
                    return ((i as u32 + 1) * BIN_WIDTH).min(self.max);
                }
            }
            self.max
        };
        StepCost {
            periods: self.periods,
            median: at_rank(rank(50)),
            p99: at_rank(rank(99)),
            max: self.max,
        }
    }
}

/// The costs of a run's control and recruitment periods.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct RunStepCosts {
    /// Running periods without a recruitment decision.
    pub control: StepHistogram,
    /// Periods that start a PWM period (the recruitment decision).
    pub recruitment: StepHistogram,
}

impl RunStepCosts {
    /// Empty.
    pub const fn new() -> Self {
        Self {
            control: StepHistogram::new(),
            recruitment: StepHistogram::new(),
        }
    }

    /// Forget the last run (at the start of a run).
    pub fn clear(&mut self) {
        self.control.clear();
        self.recruitment.clear();
    }

    /// Record one step of `kind` (idle periods are not recorded).
    pub fn record(&mut self, kind: PeriodKind, cost: u32) {
        match kind {
            PeriodKind::Control => self.control.record(cost),
            PeriodKind::Recruitment => self.recruitment.record(cost),
            PeriodKind::Idle => {}
        }
    }
}

/// The kind of the running period `run_period` (0 at `Start`) with
/// `pwm_ratio` control periods per PWM period, as the PIL firmware and the
/// board classify them: the first of every PWM period decides recruitment.
pub fn period_kind(running: bool, run_period: u32, pwm_ratio: u32) -> PeriodKind {
    if !running {
        PeriodKind::Idle
    } else if run_period.is_multiple_of(pwm_ratio.max(1)) {
        PeriodKind::Recruitment
    } else {
        PeriodKind::Control
    }
}

/// The end-of-run line, e.g.
/// `step cycles ctl 8195/9820/9895 rec 11465/13100/13135` (`unit`:
/// `cycles` on the board, `instructions` under QEMU): median / p99 / max of
/// the control periods, then of the recruitment periods.
pub fn end_of_run_line(
    unit: &str,
    control: &StepCost,
    recruitment: &StepCost,
) -> heapless::String<LOG_TEXT_LEN> {
    use core::fmt::Write as _;
    let (c, k) = (control, recruitment);
    let mut text = heapless::String::new();
    // A line longer than the Log's capacity is cut (six-digit counts).
    let _ = write!(
        text,
        "step {unit} ctl {}/{}/{} rec {}/{}/{}",
        c.median, c.p99, c.max, k.median, k.p99, k.max
    );
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 1..=200 (bins of 256: all in the first) → upper edges clipped to the
    /// max; spread values land within a bin width above the exact rank.
    #[test]
    fn histogram_summary_is_within_a_bin_of_the_nearest_rank() {
        let mut h = StepHistogram::new();
        assert_eq!(h.summary(), StepCost::default());
        for v in 1..=200 {
            h.record(v);
        }
        let s = h.summary();
        assert_eq!((s.periods, s.median, s.p99, s.max), (200, 200, 200, 200));
        h.clear();
        for v in 0..10_000u32 {
            h.record(8_000 + v * 3);
        }
        let s = h.summary();
        // Exact nearest ranks: 8 000 + 3 · 4 999 = 22 997 and 8 000 + 3 · 9 899 = 37 697.
        assert!(s.median >= 22_997 && s.median < 22_997 + BIN_WIDTH, "{s:?}");
        assert!(s.p99 >= 37_697 && s.p99 < 37_697 + BIN_WIDTH, "{s:?}");
        assert_eq!(s.max, 8_000 + 3 * 9_999);
        h.record(500_000);
        assert_eq!(h.summary().max, 500_000);
    }

    #[test]
    fn kinds_and_the_line() {
        assert_eq!(period_kind(false, 0, 50), PeriodKind::Idle);
        assert_eq!(period_kind(true, 0, 50), PeriodKind::Recruitment);
        assert_eq!(period_kind(true, 49, 50), PeriodKind::Control);
        assert_eq!(period_kind(true, 100, 50), PeriodKind::Recruitment);
        let mut costs = RunStepCosts::new();
        costs.record(PeriodKind::Control, 9_000);
        costs.record(PeriodKind::Recruitment, 12_000);
        costs.record(PeriodKind::Idle, 99_999);
        let line = end_of_run_line(
            "cycles",
            &costs.control.summary(),
            &costs.recruitment.summary(),
        );
        assert_eq!(
            line.as_str(),
            "step cycles ctl 9000/9000/9000 rec 12000/12000/12000"
        );
    }
}
