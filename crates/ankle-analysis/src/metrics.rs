//! The run metrics and their streaming accumulator.

use serde::{Deserialize, Serialize};

use crate::recruitment::{RecruitmentHistogram, RecruitmentSegment, RecruitmentTracker};
use crate::row::SampleRow;
use crate::sequence::{SequenceStats, SequenceTracker};
use crate::stall::{StallCriteria, StallDetector};

/// Metrics of one run, computed from its telemetry samples in arrival order.
///
/// Error e = θd − θ (desired minus measured), degrees. Times are relative to
/// the first sample's MCU time. The error statistics are `None` for a run
/// without samples.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct RunMetrics {
    /// Samples received.
    pub samples: u64,
    /// MCU time from the first to the last sample, s.
    pub duration_s: f64,
    /// Root mean square of the angle error, degrees (the paper's Table 3).
    pub rmse_deg: Option<f64>,
    /// Smallest (most negative) angle error, degrees (Fig. 15 ranges).
    pub err_min_deg: Option<f64>,
    /// Largest angle error, degrees.
    pub err_max_deg: Option<f64>,
    /// Stall intervals `[start_s, end_s]` (see [`crate::stall`]).
    pub stall_intervals_s: Vec<[f64; 2]>,
    /// Total time in stalls, s.
    pub stall_time_s: f64,
    /// The thresholds the stalls were found with.
    pub stall_criteria: StallCriteria,
    /// Samples per recruited PMA count, per side.
    pub recruitment_histogram: RecruitmentHistogram,
    /// Intervals of constant (n_A, n_B).
    pub recruitment_timeline: Vec<RecruitmentSegment>,
    /// Lost, duplicated and reordered samples by sequence number.
    pub sequence: SequenceStats,
    /// Air drawn from the supply over the run, g (emulator only: from its
    /// plant report; `None` when not known).
    pub air_g: Option<f64>,
    /// Valve switchings (each valve open↔closed counts one) over the run
    /// (emulator only: from its plant report; `None` when not known).
    pub valve_switchings: Option<u64>,
    /// `valve_switchings` per second of run (`duration_s`), 1/s.
    pub valve_switchings_per_s: Option<f64>,
}

/// Streaming accumulator of [`RunMetrics`]: `push` every sample in the order
/// received, then `finish`. All sums are in f64 in sample order, so the same
/// samples give bit-identical metrics wherever they are computed.
#[derive(Debug, Clone)]
pub struct MetricsAccumulator {
    first_time_us: Option<u64>,
    last_t_s: f64,
    samples: u64,
    sum_sq_error: f64,
    err_min_deg: f64,
    err_max_deg: f64,
    stalls: StallDetector,
    recruitment: RecruitmentTracker,
    sequence: SequenceTracker,
    air_g: Option<f64>,
    valve_switchings: Option<u64>,
}

impl Default for MetricsAccumulator {
    fn default() -> Self {
        Self::new(StallCriteria::default())
    }
}

impl MetricsAccumulator {
    /// An empty accumulator finding stalls with `stall_criteria`.
    pub fn new(stall_criteria: StallCriteria) -> Self {
        Self {
            first_time_us: None,
            last_t_s: 0.0,
            samples: 0,
            sum_sq_error: 0.0,
            err_min_deg: f64::INFINITY,
            err_max_deg: f64::NEG_INFINITY,
            stalls: StallDetector::new(stall_criteria),
            recruitment: RecruitmentTracker::default(),
            sequence: SequenceTracker::default(),
            air_g: None,
            valve_switchings: None,
        }
    }

    /// Add one telemetry sample (as its [`SampleRow::from_telemetry`]).
    pub fn push(&mut self, telemetry: &ankle_protocol::Telemetry) {
        self.push_row(&SampleRow::from_telemetry(telemetry));
    }

    /// Add one sample row (the row of the samples CSV and the live event).
    pub fn push_row(&mut self, sample: &SampleRow) {
        let t_s = self.relative_time_s(sample.mcu_time_us);
        let error_deg = sample.error_deg;
        self.samples += 1;
        self.sum_sq_error += error_deg * error_deg;
        self.err_min_deg = self.err_min_deg.min(error_deg);
        self.err_max_deg = self.err_max_deg.max(error_deg);
        self.stalls.push(t_s, sample.angle_deg, error_deg);
        self.recruitment
            .push(t_s, sample.recruited_a, sample.recruited_b);
        self.sequence.push(sample.sample_seq);
    }

    /// Record the air drawn from the supply over the run, g.
    pub fn set_air_g(&mut self, air_g: f64) {
        self.air_g = Some(air_g);
    }

    /// Record the valve switchings over the run.
    pub fn set_valve_switchings(&mut self, valve_switchings: u64) {
        self.valve_switchings = Some(valve_switchings);
    }

    /// Record a virtual MCU's `PlantReport`: air (mg → g) and valve switchings.
    pub fn set_plant_report(&mut self, report: &ankle_protocol::PlantReport) {
        self.set_air_g(f64::from(report.air_used_mg) / 1e3);
        self.set_valve_switchings(u64::from(report.valve_switchings));
    }

    /// Samples pushed so far.
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// Time of a sample relative to the first one, s. Kept non-decreasing: a
    /// sample whose MCU time goes back (an MCU reset) is placed at the
    /// previous sample's time.
    fn relative_time_s(&mut self, mcu_time_us: u64) -> f64 {
        let first = *self.first_time_us.get_or_insert(mcu_time_us);
        let t_s = mcu_time_us.saturating_sub(first) as f64 * 1e-6;
        self.last_t_s = self.last_t_s.max(t_s);
        self.last_t_s
    }

    /// The metrics of all samples pushed.
    pub fn finish(self) -> RunMetrics {
        let stall_criteria = *self.stalls.criteria();
        let stall_intervals_s = self.stalls.finish();
        let stall_time_s = stall_intervals_s.iter().map(|[a, b]| b - a).sum();
        let (recruitment_histogram, recruitment_timeline) = self.recruitment.finish();
        let any = self.samples > 0;
        RunMetrics {
            samples: self.samples,
            duration_s: self.last_t_s,
            rmse_deg: any.then(|| (self.sum_sq_error / self.samples as f64).sqrt()),
            err_min_deg: any.then_some(self.err_min_deg),
            err_max_deg: any.then_some(self.err_max_deg),
            stall_intervals_s,
            stall_time_s,
            stall_criteria,
            recruitment_histogram,
            recruitment_timeline,
            sequence: self.sequence.stats(),
            air_g: self.air_g,
            valve_switchings: self.valve_switchings,
            valve_switchings_per_s: self
                .valve_switchings
                .filter(|_| self.last_t_s > 0.0)
                .map(|n| n as f64 / self.last_t_s),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(i: u32, desired_deg: f64, actual_deg: f64) -> SampleRow {
        let mut row = SampleRow::from_telemetry(&ankle_protocol::Telemetry {
            mcu_time_us: 1_000_000 + u64::from(i) * 1000,
            sample_seq: i,
            recruited_a: 1,
            recruited_b: 1,
            ..Default::default()
        });
        row.desired_deg = desired_deg;
        row.angle_deg = actual_deg;
        row.error_deg = desired_deg - actual_deg;
        row
    }

    #[test]
    fn rmse_and_range_by_hand() {
        // errors 1, −2, 2 → RMSE √(9/3) = √3; range [−2, 2]
        let mut acc = MetricsAccumulator::default();
        for (i, (d, a)) in [(1.0, 0.0), (0.0, 2.0), (5.0, 3.0)].into_iter().enumerate() {
            acc.push_row(&sample(i as u32, d, a));
        }
        let m = acc.finish();
        assert_eq!(m.samples, 3);
        assert!((m.rmse_deg.unwrap() - 3f64.sqrt()).abs() < 1e-15);
        assert_eq!(m.err_min_deg, Some(-2.0));
        assert_eq!(m.err_max_deg, Some(2.0));
        assert!((m.duration_s - 0.002).abs() < 1e-12);
    }

    /// 1.234 g and 240 switchings over the 2 s between the first and last
    /// sample: 120 switchings per second.
    #[test]
    fn plant_report_gives_air_and_switchings_per_second() {
        let mut acc = MetricsAccumulator::default();
        for i in 0..=2000 {
            acc.push_row(&sample(i, 0.0, 0.0));
        }
        acc.set_plant_report(&ankle_protocol::PlantReport {
            air_used_mg: 1234,
            valve_switchings: 240,
        });
        let m = acc.finish();
        assert_eq!(m.air_g, Some(1.234));
        assert_eq!(m.valve_switchings, Some(240));
        assert_eq!(m.valve_switchings_per_s, Some(120.0));
        let m = MetricsAccumulator::default().finish();
        assert_eq!((m.air_g, m.valve_switchings_per_s), (None, None));
    }

    #[test]
    fn empty_run_has_no_error_statistics() {
        let m = MetricsAccumulator::default().finish();
        assert_eq!(m.samples, 0);
        assert_eq!(m.rmse_deg, None);
        assert!(m.stall_intervals_s.is_empty());
    }

    #[test]
    fn stall_time_is_the_sum_of_the_intervals() {
        // desired 5°, ankle at 0 for 0.5 s → one stall of 0.5 s
        let mut acc = MetricsAccumulator::default();
        (0..=500).for_each(|i| acc.push_row(&sample(i, 5.0, 0.0)));
        let m = acc.finish();
        assert_eq!(m.stall_intervals_s.len(), 1);
        assert!((m.stall_time_s - 0.5).abs() < 1e-9);
    }
}
