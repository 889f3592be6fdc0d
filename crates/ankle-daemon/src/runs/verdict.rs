//! OpenHTF-style measurements: each named value is checked against its
//! limits; the verdict passes only when the run completed and every
//! measurement is within its limits.

use std::collections::BTreeMap;

use crate::record::{Measurement, MeasurementLimit, RunMetricsView, RunState, Verdict};

/// Limits the daemon applies unless the profile or the request says otherwise:
/// a run that lost samples on the way cannot pass (its record is
/// incomplete), nor one whose device sent more samples than it counts or
/// faster than configured (a protocol violation). Duplicates dropped and
/// reordering undone are recorded without a limit.
pub fn default_limits() -> BTreeMap<String, MeasurementLimit> {
    let zero_max = MeasurementLimit {
        min: None,
        max: Some(0.0),
    };
    BTreeMap::from([
        ("missing_samples".to_owned(), zero_max),
        ("corrupted_frames".to_owned(), zero_max),
        ("rate_violations".to_owned(), zero_max),
        ("surplus_samples".to_owned(), zero_max),
        (
            "samples".to_owned(),
            MeasurementLimit {
                min: Some(1.0),
                max: None,
            },
        ),
    ])
}

/// Values of every measurement, by name.
pub fn measurement_values(metrics: &RunMetricsView) -> BTreeMap<&'static str, Option<f64>> {
    let a = &metrics.analysis;
    BTreeMap::from([
        ("samples", Some(a.samples as f64)),
        ("rmse_deg", a.rmse_deg),
        ("err_min_deg", a.err_min_deg),
        ("err_max_deg", a.err_max_deg),
        ("stall_time_s", Some(a.stall_time_s)),
        (
            "missing_samples",
            Some(metrics.accounting.missing_samples as f64),
        ),
        (
            "duplicate_samples",
            Some(metrics.accounting.duplicate_samples as f64),
        ),
        (
            "reordered_samples",
            Some(metrics.accounting.reordered_samples as f64),
        ),
        (
            "surplus_samples",
            Some(metrics.accounting.surplus_samples as f64),
        ),
        (
            "rate_violations",
            Some(metrics.accounting.rate_violations as f64),
        ),
        ("corrupted_frames", Some(metrics.corrupted_frames as f64)),
        ("dropped_frames", Some(metrics.dropped_frames as f64)),
    ])
}

/// Check every measurement against `limits` (a measurement without limits
/// is recorded and passes).
pub fn evaluate(
    metrics: &RunMetricsView,
    limits: &BTreeMap<String, MeasurementLimit>,
) -> Vec<Measurement> {
    measurement_values(metrics)
        .into_iter()
        .map(|(name, value)| {
            let limit = limits.get(name).copied().unwrap_or(MeasurementLimit {
                min: None,
                max: None,
            });
            Measurement {
                name: name.to_owned(),
                value,
                min: limit.min,
                max: limit.max,
                outcome: outcome(value, limit),
            }
        })
        .collect()
}

fn outcome(value: Option<f64>, limit: MeasurementLimit) -> Verdict {
    let constrained = limit.min.is_some() || limit.max.is_some();
    let within = match value {
        Some(v) => limit.min.is_none_or(|lo| v >= lo) && limit.max.is_none_or(|hi| v <= hi),
        None => !constrained,
    };
    if within { Verdict::Pass } else { Verdict::Fail }
}

/// The verdict: `pass` only for a completed run whose measurements all pass.
pub fn verdict(state: RunState, measurements: &[Measurement]) -> Verdict {
    let all_pass = measurements.iter().all(|m| m.outcome == Verdict::Pass);
    if state == RunState::Completed && all_pass {
        Verdict::Pass
    } else {
        Verdict::Fail
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ankle_analysis::MetricsAccumulator;

    fn metrics(missing: u64) -> RunMetricsView {
        let mut analysis = MetricsAccumulator::default().finish();
        analysis.samples = 100;
        analysis.rmse_deg = Some(1.5);
        analysis.sequence.missing_samples = missing;
        RunMetricsView {
            analysis,
            corrupted_frames: 0,
            dropped_frames: missing,
            mcu_reported_samples: None,
            accounting: ankle_analysis::AccountingStats {
                missing_samples: missing,
                ..Default::default()
            },
        }
    }

    #[test]
    fn lost_samples_fail_the_default_limits() {
        let ok = evaluate(&metrics(0), &default_limits());
        assert_eq!(verdict(RunState::Completed, &ok), Verdict::Pass);
        let lossy = evaluate(&metrics(3), &default_limits());
        assert_eq!(verdict(RunState::Completed, &lossy), Verdict::Fail);
    }

    #[test]
    fn a_limit_on_rmse_is_applied_and_an_aborted_run_fails() {
        let mut limits = default_limits();
        limits.insert(
            "rmse_deg".into(),
            MeasurementLimit {
                min: None,
                max: Some(1.0),
            },
        );
        let m = evaluate(&metrics(0), &limits);
        let rmse = m.iter().find(|m| m.name == "rmse_deg").map(|m| m.outcome);
        assert_eq!(rmse, Some(Verdict::Fail));
        let relaxed = evaluate(&metrics(0), &default_limits());
        assert_eq!(verdict(RunState::Aborted, &relaxed), Verdict::Fail);
    }

    #[test]
    fn a_missing_value_fails_only_a_constrained_measurement() {
        let none = MeasurementLimit {
            min: None,
            max: None,
        };
        let max = MeasurementLimit {
            min: None,
            max: Some(1.0),
        };
        assert_eq!(outcome(None, none), Verdict::Pass);
        assert_eq!(outcome(None, max), Verdict::Fail);
    }
}
