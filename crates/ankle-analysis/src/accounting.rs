//! Sample accounting by sequence number: what a run's samples are, whatever
//! the link did to them.
//!
//! A run's samples are the distinct `sample_seq` values received, in
//! sequence order. [`SampleAccounting`] takes the frames as they arrive and
//! hands on each sample once, in order:
//! * a sample whose sequence number was already taken is a **duplicate**:
//!   dropped and counted;
//! * a sample that arrives after a later one is **reordered**: held back in
//!   a window of at most [`SampleAccounting::window`] samples and put back
//!   in order (counted, not missing);
//! * a gap that is still open when the window is full is **missing** — the
//!   samples in it are given up, and one of them arriving later is **late**
//!   (dropped, counted, still missing);
//! * a sample whose sequence number is more than [`reset_distance`] (twice
//!   the window: beyond where a late sample can be) behind the newest, or whose MCU time is before the newest sample's while its
//!   sequence number is after it, is an **MCU reset** (protocol/SPEC.md
//!   §6.1: clock and `sample_seq` restart at 0): counted once, everything
//!   held is handed on and the sequence starts again at that sample (see
//!   [`is_reset`]) — never a run of duplicates;
//! * at the end, [`SampleAccounting::finish`] checks the count against the
//!   device's own (`RunFinished.samples`): a shortfall anywhere — head,
//!   middle or tail — is missing, a surplus is counted too.
//!
//! Sequence numbers are `u32` and wrap; they are extended to `u64` relative
//! to the newest one seen (a step of more than half the range backwards is
//! read as going back, not as a wrap).
//!
//! Rate: with [`SampleAccounting::with_period_us`], a sample handed on whose
//! MCU time is less than half the sample period after the previous one is a
//! **rate violation** — telemetry faster than configured.

use std::collections::{BTreeMap, BTreeSet};

use serde::{Deserialize, Serialize};

/// Default reorder window, samples.
pub const REORDER_WINDOW: usize = 64;

/// The accounting of a run's samples.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct AccountingStats {
    /// Telemetry frames of the run that reached the accounting (decoded,
    /// flagged `RUNNING`), before any was dropped.
    pub received_frames: u64,
    /// Distinct samples handed on to the record (metrics, CSV, live
    /// stream), each once, in `sample_seq` order.
    pub samples: u64,
    /// Frames dropped because their `sample_seq` had been taken already (a
    /// sample sent or delivered twice). A duplicate is never counted as
    /// reordered, late or missing.
    pub duplicate_samples: u64,
    /// Samples that arrived after a sample with a later `sample_seq` and
    /// were put back in order (a swapped pair counts one). Not missing, not
    /// dropped.
    pub reordered_samples: u64,
    /// Frames that arrived after their gap had been given up as missing
    /// (more than the reorder window, 64 samples, late); dropped, and their
    /// sample stays counted in `missing_samples`.
    pub late_samples: u64,
    /// Samples never handed on: `sample_seq` numbers skipped within the
    /// run, or the shortfall against the MCU's own count
    /// (`RunFinished.samples`) when that is larger (it also sees the head
    /// and the tail).
    pub missing_samples: u64,
    /// Samples handed on beyond the MCU's own count.
    pub surplus_samples: u64,
    /// Samples handed on less than half a telemetry period (MCU time) after
    /// the previous one: telemetry faster than configured.
    pub rate_violations: u64,
    /// MCU resets seen in the samples: a `sample_seq` more than twice the
    /// reorder window (128 samples) behind the newest, or an MCU time before
    /// the newest sample's on a later `sample_seq` (each reset counts one,
    /// however far back; the sequence starts again there).
    #[serde(default)]
    pub mcu_resets: u64,
    /// The MCU's own count of the run's samples (`RunFinished.samples`),
    /// when it came.
    pub device_samples: Option<u64>,
}

/// How far behind the newest sample a `sample_seq` is an MCU reset rather
/// than a reordered, late or duplicated sample, for a reorder window of
/// `window` samples: twice the window (a gap is given up once the window is
/// full, and a sample of it may still come for as long again).
pub const fn reset_distance(window: usize) -> usize {
    2 * window
}

/// Whether a sample (`seq`, `mcu_time_us`) after the newest one seen
/// (`newest_seq`, `newest_time_us`) says the MCU restarted (SPEC §6.1): its
/// sequence number is more than `distance` behind ([`reset_distance`]), or
/// it is after the newest and its MCU time is before the newest's. Sequence numbers wrap (a step
/// of less than half the range is forward). The daemon's link applies the
/// same rule to end its session.
pub fn is_reset(
    newest_seq: u32,
    newest_time_us: u64,
    seq: u32,
    mcu_time_us: u64,
    distance: usize,
) -> bool {
    let step = seq.wrapping_sub(newest_seq) as i32;
    let back = i64::from(step).unsigned_abs();
    if step < 0 {
        back > distance as u64
    } else {
        step > 0 && mcu_time_us < newest_time_us
    }
}

/// Streaming sample accounting with a bounded reorder window (see the
/// module documentation). `T` is the sample (e.g. a `Telemetry`).
#[derive(Debug, Clone)]
pub struct SampleAccounting<T> {
    window: usize,
    period_us: Option<u64>,
    /// Newest extended sequence number seen.
    newest: Option<u64>,
    /// MCU time of the newest sample seen.
    newest_time_us: u64,
    /// Next sequence number to hand on (`None` until the first is decided).
    next: Option<u64>,
    pending: BTreeMap<u64, (u64, T)>,
    /// Recently given-up sequence numbers (at most `window`), to tell late from duplicate.
    given_up: BTreeSet<u64>,
    last_time_us: Option<u64>,
    stats: AccountingStats,
}

impl<T> Default for SampleAccounting<T> {
    fn default() -> Self {
        Self::new(REORDER_WINDOW)
    }
}

/// What happened to one frame pushed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Arrival {
    /// Taken (handed on now or held for reordering).
    Taken,
    /// Dropped: its sample was already taken.
    Duplicate,
    /// Dropped: its gap had been given up already.
    Late,
}

impl<T> SampleAccounting<T> {
    /// Accounting with a reorder window of `window` samples (at least 1).
    pub fn new(window: usize) -> Self {
        Self {
            window: window.max(1),
            period_us: None,
            newest: None,
            newest_time_us: 0,
            next: None,
            pending: BTreeMap::new(),
            given_up: BTreeSet::new(),
            last_time_us: None,
            stats: AccountingStats::default(),
        }
    }

    /// Check the rate against a sample period of `period_us` (MCU time).
    pub fn with_period_us(mut self, period_us: u64) -> Self {
        self.period_us = (period_us > 0).then_some(period_us);
        self
    }

    /// The reorder window, samples.
    pub fn window(&self) -> usize {
        self.window
    }

    /// The counts so far.
    pub fn stats(&self) -> AccountingStats {
        self.stats
    }

    /// Samples held back waiting for an earlier one.
    pub fn held(&self) -> usize {
        self.pending.len()
    }

    fn extend(&self, seq: u32) -> u64 {
        match self.newest {
            None => u64::from(seq) + (1 << 32),
            Some(newest) => {
                let step = seq.wrapping_sub(newest as u32) as i32;
                newest.saturating_add_signed(i64::from(step))
            }
        }
    }

    /// Take one frame: sequence number `seq`, MCU time `mcu_time_us`, the
    /// sample `item`; every sample that is now in order goes to `out`.
    pub fn push(&mut self, seq: u32, mcu_time_us: u64, item: T, mut out: impl FnMut(T)) -> Arrival {
        self.stats.received_frames += 1;
        if let Some(newest) = self.newest
            && is_reset(
                newest as u32,
                self.newest_time_us,
                seq,
                mcu_time_us,
                reset_distance(self.window),
            )
        {
            self.restart(&mut out);
        }
        let ext = self.extend(seq);
        if self.next.is_some_and(|next| ext < next) {
            return if self.given_up.contains(&ext) {
                self.stats.late_samples += 1;
                Arrival::Late
            } else {
                self.stats.duplicate_samples += 1;
                Arrival::Duplicate
            };
        }
        if self.pending.contains_key(&ext) {
            self.stats.duplicate_samples += 1;
            return Arrival::Duplicate;
        }
        if self.newest.is_some_and(|n| ext < n) {
            self.stats.reordered_samples += 1;
        }
        if self.newest.is_none_or(|n| ext > n) {
            self.newest_time_us = mcu_time_us;
        }
        self.newest = Some(self.newest.map_or(ext, |n| n.max(ext)));
        self.pending.insert(ext, (mcu_time_us, item));
        self.release(false, &mut out);
        Arrival::Taken
    }

    /// An MCU reset: hand on what is held (its gaps are missing) and start
    /// the sequence again with the next frame.
    fn restart(&mut self, out: &mut impl FnMut(T)) {
        self.stats.mcu_resets += 1;
        self.release(true, out);
        self.newest = None;
        self.newest_time_us = 0;
        self.next = None;
        self.given_up.clear();
        self.last_time_us = None;
    }

    /// Hand on what is in order; with a full window (or `all`), give up the
    /// oldest gap.
    fn release(&mut self, all: bool, out: &mut impl FnMut(T)) {
        if self.next.is_none() {
            // The first sample is decided once the window has filled (an
            // early sample arriving second is then still put in order).
            if self.pending.len() < self.window && !all {
                return;
            }
            self.next = self.pending.keys().next().copied();
        }
        while let Some(next) = self.next {
            if let Some((mcu_time_us, item)) = self.pending.remove(&next) {
                self.hand_on(mcu_time_us, item, out);
                self.next = Some(next + 1);
                continue;
            }
            if self.pending.is_empty() || (self.pending.len() < self.window && !all) {
                return;
            }
            // Give up the gap [next, first held).
            let Some(&first) = self.pending.keys().next() else {
                return;
            };
            self.stats.missing_samples += first - next;
            for s in next.max(first.saturating_sub(self.window as u64))..first {
                self.given_up.insert(s);
            }
            while self.given_up.len() > self.window {
                self.given_up.pop_first();
            }
            self.next = Some(first);
        }
    }

    fn hand_on(&mut self, mcu_time_us: u64, item: T, out: &mut impl FnMut(T)) {
        if let (Some(period), Some(last)) = (self.period_us, self.last_time_us)
            && mcu_time_us < last.saturating_add(period / 2)
        {
            self.stats.rate_violations += 1;
        }
        self.last_time_us = Some(mcu_time_us);
        self.stats.samples += 1;
        out(item);
    }

    /// Hand on everything held (gaps in it are missing) and close the
    /// accounting against the device's own count `device_samples`.
    pub fn finish(
        &mut self,
        device_samples: Option<u64>,
        mut out: impl FnMut(T),
    ) -> AccountingStats {
        self.release(true, &mut out);
        self.stats.device_samples = device_samples;
        if let Some(n) = device_samples {
            // The device's count covers head and tail: what the gaps did
            // not see is missing too.
            self.stats.missing_samples = self
                .stats
                .missing_samples
                .max(n.saturating_sub(self.stats.samples));
            self.stats.surplus_samples = self.stats.samples.saturating_sub(n);
        }
        self.stats
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(seqs: &[u32], device: Option<u64>) -> (Vec<u32>, AccountingStats) {
        let mut acc = SampleAccounting::new(8);
        let mut got = Vec::new();
        for &s in seqs {
            acc.push(s, 0, s, |x| got.push(x));
        }
        let stats = acc.finish(device, |x| got.push(x));
        (got, stats)
    }

    #[test]
    fn in_order_samples_pass_through() {
        let (got, s) = run(&[5, 6, 7, 8], Some(4));
        assert_eq!(got, vec![5, 6, 7, 8]);
        assert_eq!(s.samples, 4);
        assert_eq!(s.missing_samples, 0);
        assert_eq!(s.duplicate_samples + s.reordered_samples, 0);
    }

    #[test]
    fn duplicates_are_dropped_and_counted() {
        let (got, s) = run(&[0, 1, 1, 2, 3, 3, 3, 4], Some(5));
        assert_eq!(got, vec![0, 1, 2, 3, 4]);
        assert_eq!(s.duplicate_samples, 3);
        assert_eq!(s.missing_samples, 0);
        // A duplicate after the sample was handed on too.
        let seqs: Vec<u32> = (0..40).chain([35]).collect();
        let (got, s) = run(&seqs, Some(40));
        assert_eq!(got.len(), 40);
        assert_eq!(s.duplicate_samples, 1);
    }

    #[test]
    fn swapped_pairs_are_put_back_in_order_not_missing() {
        let mut seqs: Vec<u32> = (0..100).collect();
        for i in (10..90).step_by(10) {
            seqs.swap(i, i + 1);
        }
        let (got, s) = run(&seqs, Some(100));
        assert_eq!(got, (0..100).collect::<Vec<_>>());
        assert_eq!(s.reordered_samples, 8);
        assert_eq!(s.missing_samples, 0);
        assert_eq!(s.duplicate_samples, 0);
    }

    #[test]
    fn tail_head_and_middle_losses_are_missing() {
        // Tail: the device says 100, 90 came.
        let seqs: Vec<u32> = (0..90).collect();
        assert_eq!(run(&seqs, Some(100)).1.missing_samples, 10);
        // Head: the first 5 never came.
        let seqs: Vec<u32> = (5..100).collect();
        assert_eq!(run(&seqs, Some(100)).1.missing_samples, 5);
        // Middle, beyond the window: given up, and a late one is dropped.
        let mut seqs: Vec<u32> = (0..20).chain(30..40).collect();
        seqs.push(25);
        seqs.extend(40..60);
        let (got, s) = run(&seqs, Some(60));
        assert_eq!(s.missing_samples, 10);
        assert_eq!(s.late_samples, 1);
        assert_eq!(s.mcu_resets, 0);
        assert_eq!(got.len(), 50);
    }

    /// A `sample_seq` that jumps back 1000 (or to 0) is one MCU reset, not
    /// a thousand duplicates; so is an MCU time going back on a later
    /// sequence number. A duplicate is never out of order, a swap never missing.
    #[test]
    fn backwards_jumps_are_resets_not_duplicates() {
        let seqs: Vec<u32> = (0..2000).chain(1000..1500).collect();
        let (got, s) = run(&seqs, None);
        assert_eq!(s.mcu_resets, 1);
        assert_eq!(s.duplicate_samples, 0);
        assert_eq!(s.missing_samples, 0);
        assert_eq!(got.len(), 2500);
        // MCU time back on a later sequence number.
        let mut acc = SampleAccounting::<u32>::new(8);
        for (seq, t) in [(0, 1000), (1, 2000), (2, 3000), (3, 10), (4, 1010)] {
            acc.push(seq, t, seq, |_| {});
        }
        let s = acc.finish(None, |_| {});
        assert_eq!(
            (s.mcu_resets, s.duplicate_samples, s.reordered_samples),
            (1, 0, 0)
        );
        // A reordered sample has an earlier time and sequence number: no reset.
        let mut acc = SampleAccounting::<u32>::new(8);
        for (seq, t) in [(0, 1000), (2, 3000), (1, 2000), (3, 4000)] {
            acc.push(seq, t, seq, |_| {});
        }
        let s = acc.finish(Some(4), |_| {});
        assert_eq!(
            (s.mcu_resets, s.reordered_samples, s.missing_samples),
            (0, 1, 0)
        );
        assert!(is_reset(5000, 5_000_000, 4000, 4_000_000, 128));
        assert!(!is_reset(5000, 5_000_000, 4900, 4_900_000, 128));
        assert!(is_reset(5000, 5_000_000, 5001, 1_000, 128));
        assert!(!is_reset(u32::MAX, 5_000_000, 0, 5_001_000, 128));
    }

    #[test]
    fn wrap_around_is_contiguous() {
        let (got, s) = run(&[u32::MAX - 1, u32::MAX, 0, 1], Some(4));
        assert_eq!(got, vec![u32::MAX - 1, u32::MAX, 0, 1]);
        assert_eq!(s.missing_samples, 0);
    }

    #[test]
    fn surplus_and_rate_are_counted() {
        let (_, s) = run(&[0, 1, 2, 3], Some(2));
        assert_eq!(s.surplus_samples, 2);
        let mut acc = SampleAccounting::<u32>::new(4).with_period_us(1000);
        for (seq, t) in [0, 1000, 1100, 1200, 2200].into_iter().enumerate() {
            acc.push(seq as u32, t, 0, |_| {});
        }
        assert_eq!(acc.finish(None, |_| {}).rate_violations, 2);
    }
}
