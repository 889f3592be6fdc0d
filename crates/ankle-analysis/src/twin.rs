//! A run held against its twin (docs/model.md §5): the bench's telemetry
//! samples beside the model's samples for the same inputs, matched by time
//! since the run's first sample, and what the differences say.

use ankle_protocol::Telemetry;
use serde::{Deserialize, Serialize};

/// RMSE of the side pressures, kPa.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SidePressureRmse {
    /// Side A, kPa.
    pub a: f64,
    /// Side B, kPa.
    pub b: f64,
}

/// How far a run's samples are from its twin's.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct TwinComparison {
    /// Samples of the bench's run.
    pub bench_samples: u64,
    /// Samples of the twin's run.
    pub twin_samples: u64,
    /// Samples present in both at the same time since the first sample,
    /// over which every figure below is taken.
    pub samples_compared: u64,
    /// RMSE of the measured angle, bench − twin, degrees.
    pub angle_rmse_deg: f64,
    /// Largest |bench − twin| of the measured angle, degrees.
    pub angle_max_abs_deg: f64,
    /// RMSE of the side pressures, bench − twin, kPa.
    pub pressure_rmse_kpa: SidePressureRmse,
    /// Fraction of the compared samples with the same valve mask, 0..=1.
    pub valve_agreement: f64,
    /// Fraction of the compared samples with the same recruited counts on
    /// both sides, 0..=1.
    pub recruitment_agreement: f64,
    /// Time since the first sample of the largest angle divergence, s
    /// (the first one, if several are equal).
    pub largest_divergence_s: f64,
}

/// One matched pair of samples, for the twin CSV.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TwinRow {
    /// Time since the run's first sample, s.
    pub time_s: f64,
    /// Desired angle, degrees.
    pub desired_deg: f64,
    /// Bench's measured angle, degrees.
    pub bench_angle_deg: f64,
    /// Twin's measured angle, degrees.
    pub twin_angle_deg: f64,
    /// Bench's side A pressure, kPa gauge.
    pub bench_pressure_a_kpa: u16,
    /// Twin's side A pressure, kPa gauge.
    pub twin_pressure_a_kpa: u16,
    /// Bench's side B pressure, kPa gauge.
    pub bench_pressure_b_kpa: u16,
    /// Twin's side B pressure, kPa gauge.
    pub twin_pressure_b_kpa: u16,
    /// Bench's valve mask.
    pub bench_valve_mask: u8,
    /// Twin's valve mask.
    pub twin_valve_mask: u8,
    /// Bench's recruited PMAs, side A.
    pub bench_recruited_a: u8,
    /// Twin's recruited PMAs, side A.
    pub twin_recruited_a: u8,
    /// Bench's recruited PMAs, side B.
    pub bench_recruited_b: u8,
    /// Twin's recruited PMAs, side B.
    pub twin_recruited_b: u8,
    /// The bench sample's MCU time, µs (the recording's `bench_time`).
    pub bench_mcu_time_us: u64,
}

/// Matches `bench` and `twin` (each in time order) by MCU time since each
/// one's first sample and compares them; `on_row` gets every matched pair.
pub fn compare(
    bench: &[Telemetry],
    twin: &[Telemetry],
    mut on_row: impl FnMut(&TwinRow),
) -> TwinComparison {
    let mut out = TwinComparison {
        bench_samples: bench.len() as u64,
        twin_samples: twin.len() as u64,
        ..TwinComparison::default()
    };
    let (Some(b0), Some(t0)) = (bench.first(), twin.first()) else {
        return out;
    };
    let (b0, t0) = (b0.mcu_time_us, t0.mcu_time_us);
    let (mut i, mut j) = (0, 0);
    let (mut angle_sq, mut pa_sq, mut pb_sq) = (0.0, 0.0, 0.0);
    let (mut valves_same, mut recruit_same) = (0u64, 0u64);
    while i < bench.len() && j < twin.len() {
        let (b, t) = (&bench[i], &twin[j]);
        let (tb, tt) = (
            b.mcu_time_us.saturating_sub(b0),
            t.mcu_time_us.saturating_sub(t0),
        );
        if tb < tt {
            i += 1;
            continue;
        }
        if tt < tb {
            j += 1;
            continue;
        }
        let time_s = tb as f64 * 1e-6;
        let diff = b.angle_deg() - t.angle_deg();
        angle_sq += diff * diff;
        if diff.abs() > out.angle_max_abs_deg {
            out.angle_max_abs_deg = diff.abs();
            out.largest_divergence_s = time_s;
        }
        let dpa = f64::from(b.pressure_a_kpa) - f64::from(t.pressure_a_kpa);
        let dpb = f64::from(b.pressure_b_kpa) - f64::from(t.pressure_b_kpa);
        pa_sq += dpa * dpa;
        pb_sq += dpb * dpb;
        valves_same += u64::from(b.valve_mask == t.valve_mask);
        recruit_same += u64::from(b.recruited_a == t.recruited_a && b.recruited_b == t.recruited_b);
        out.samples_compared += 1;
        on_row(&TwinRow {
            time_s,
            desired_deg: b.desired_deg(),
            bench_angle_deg: b.angle_deg(),
            twin_angle_deg: t.angle_deg(),
            bench_pressure_a_kpa: b.pressure_a_kpa,
            twin_pressure_a_kpa: t.pressure_a_kpa,
            bench_pressure_b_kpa: b.pressure_b_kpa,
            twin_pressure_b_kpa: t.pressure_b_kpa,
            bench_valve_mask: b.valve_mask,
            twin_valve_mask: t.valve_mask,
            bench_recruited_a: b.recruited_a,
            twin_recruited_a: t.recruited_a,
            bench_recruited_b: b.recruited_b,
            twin_recruited_b: t.recruited_b,
            bench_mcu_time_us: b.mcu_time_us,
        });
        i += 1;
        j += 1;
    }
    let n = out.samples_compared as f64;
    if out.samples_compared > 0 {
        out.angle_rmse_deg = (angle_sq / n).sqrt();
        out.pressure_rmse_kpa = SidePressureRmse {
            a: (pa_sq / n).sqrt(),
            b: (pb_sq / n).sqrt(),
        };
        out.valve_agreement = valves_same as f64 / n;
        out.recruitment_agreement = recruit_same as f64 / n;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(time_us: u64, counts: i32, valve_mask: u8) -> Telemetry {
        Telemetry {
            mcu_time_us: time_us,
            sample_seq: (time_us / 1000) as u32,
            encoder_counts: counts,
            desired_angle_mdeg: 0,
            force_cn: 0,
            pressure_a_kpa: 100,
            pressure_b_kpa: 0,
            valve_mask,
            recruited_a: 1,
            recruited_b: 1,
            duty_a_permille: 0,
            duty_b_permille: 0,
            flags: 0,
        }
    }

    #[test]
    fn identical_runs_agree_exactly_whatever_their_clock_offset() {
        let bench: Vec<_> = (0..100)
            .map(|k| sample(5_000 + k * 1000, k as i32, 1))
            .collect();
        let twin: Vec<_> = (0..100)
            .map(|k| sample(9_000 + k * 1000, k as i32, 1))
            .collect();
        let mut rows = 0;
        let c = compare(&bench, &twin, |_| rows += 1);
        assert_eq!((c.samples_compared, rows), (100, 100));
        assert_eq!(c.angle_rmse_deg, 0.0);
        assert_eq!(c.valve_agreement, 1.0);
        assert_eq!(c.recruitment_agreement, 1.0);
    }

    #[test]
    fn a_divergence_is_measured_where_it_happens_and_lost_samples_are_skipped() {
        let bench: Vec<_> = (0..100)
            .filter(|k| k % 10 != 3)
            .map(|k| sample(k * 1000, if k == 50 { 100 } else { 0 }, u8::from(k < 50)))
            .collect();
        let twin: Vec<_> = (0..100).map(|k| sample(k * 1000, 0, 1)).collect();
        let c = compare(&bench, &twin, |_| {});
        assert_eq!(c.samples_compared, 90);
        assert!((c.largest_divergence_s - 0.05).abs() < 1e-12);
        assert!(
            (c.angle_max_abs_deg - 3.6).abs() < 1e-9,
            "{}",
            c.angle_max_abs_deg
        );
        assert!(c.angle_rmse_deg > 0.0);
        assert!((c.valve_agreement - 45.0 / 90.0).abs() < 1e-12);
    }
}
