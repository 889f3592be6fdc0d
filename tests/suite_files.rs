//! The suite files against their source of truth: `paper.toml` holds
//! exactly `ankle-emulator reproduce`'s seven paper cases, its limits follow
//! from reproduce's tolerances, `robustness.toml`'s model-controller limits
//! are reproduce's targets, and the offline `simulate` of every run (which
//! the daemon's pipeline reproduces to 1e-9, tests/e2e_paper_cases.rs)
//! passes its limits — so the suites pass on an emulated lab unless
//! something regressed.

use ankle_daemon::runs::model::{Controller, MeasurementLimit, RunRequest, TrajectoryRequest};
use ankle_daemon::suite_file::{self, SuiteRequest};
use ankle_e2e::{profile_path, profiles_dir};
use ankle_emulator::offline::reproduce::{
    AMPLITUDE_DEG, MODEL_TARGET_RMSE_DEG, RMSE_TOLERANCE, ROBUSTNESS_LOADS_KG, ROBUSTNESS_PROFILE,
    STALL_TOLERANCE_S, paper_cases,
};
use ankle_emulator::offline::simulate::{SimulateRequest, simulate};
use ankle_profile::{BenchProfile, GainSet, TrajectorySpec};

fn suite(name: &str) -> (SuiteRequest, Vec<RunRequest>) {
    let path = profiles_dir().join("suites").join(format!("{name}.toml"));
    let suite = suite_file::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let requests = suite.runs.iter().map(|r| r.request.clone()).collect();
    (suite, requests)
}

fn limit(r: &RunRequest, name: &str) -> MeasurementLimit {
    r.limits.get(name).copied().unwrap_or(MeasurementLimit {
        min: None,
        max: None,
    })
}

fn sine(r: &RunRequest) -> (f64, f64, f64) {
    match r.trajectory {
        TrajectoryRequest::Sine {
            amplitude_deg,
            omega_rad_s,
            offset_deg,
            duration_s,
        } => {
            assert_eq!(offset_deg, 0.0);
            (amplitude_deg, omega_rad_s, duration_s)
        }
        ref other => panic!("not a sine: {other:?}"),
    }
}

/// The offline simulate of `r` (its metrics by measurement name) within its limits.
fn check_simulate_passes(label: &str, r: &RunRequest) {
    let profile = BenchProfile::load(profile_path(&r.profile)).expect("profile");
    let (amplitude_deg, omega_rad_s, duration_s) = sine(r);
    let gains: GainSet = r.gains.unwrap_or(GainSet::Experiment);
    let mut request = SimulateRequest::new(
        &profile,
        TrajectorySpec::Sine {
            amplitude_deg,
            omega_rad_s,
            offset_deg: 0.0,
        },
        duration_s,
        gains,
        r.seed.unwrap_or(1),
    );
    request.load_kg = r.load_kg;
    request.controller = r.controller.map(|c| c.kind());
    let outcome = simulate(&request, |_| {}).expect("simulate");
    let m = &outcome.metrics;
    let values = [
        ("samples", Some(m.samples as f64)),
        ("rmse_deg", m.rmse_deg),
        ("err_min_deg", m.err_min_deg),
        ("err_max_deg", m.err_max_deg),
        ("stall_time_s", Some(m.stall_time_s)),
    ];
    for (name, value) in values {
        let l = limit(r, name);
        let Some(v) = value else { continue };
        assert!(
            l.min.is_none_or(|min| v >= min) && l.max.is_none_or(|max| v <= max),
            "{label}: simulate gives {name} = {v}, outside {l:?}"
        );
    }
}

#[test]
fn the_paper_suite_is_reproduces_seven_cases_within_its_tolerances() {
    let (suite, runs) = suite("paper");
    let cases = paper_cases();
    assert_eq!(runs.len(), cases.len(), "one run per paper case");
    assert_eq!(suite.runs.len(), 7);
    for ((entry, r), case) in suite.runs.iter().zip(&runs).zip(&cases) {
        let label = &entry.name;
        let (amplitude_deg, omega_rad_s, duration_s) = sine(r);
        assert_eq!(r.profile, case.profile, "{label}");
        assert_eq!(amplitude_deg, AMPLITUDE_DEG, "{label}");
        assert_eq!(omega_rad_s, case.omega_rad_s, "{label}");
        assert_eq!(duration_s, case.duration_s, "{label}");
        assert_eq!(r.gains, Some(case.gains), "{label}");
        assert_eq!(r.load_kg, Some(3.0), "{label}: the paper's 3 kg");
        assert_eq!(r.seed, Some(1), "{label}: reproduce's seed");
        // Every sample, none extra.
        let samples = (duration_s * 1000.0).round();
        let l = limit(r, "samples");
        assert_eq!((l.min, l.max), (Some(samples), Some(samples)), "{label}");
        // The paper's stall intervals, each end within STALL_TOLERANCE_S.
        if let Some(intervals) = &case.paper.stall_intervals_s {
            let total: f64 = intervals.iter().map(|[a, b]| b - a).sum();
            let slack = 2.0 * STALL_TOLERANCE_S * intervals.len() as f64;
            let l = limit(r, "stall_time_s");
            let expected_min = (!intervals.is_empty()).then_some(total - slack);
            let close = |a: Option<f64>, b: Option<f64>| match (a, b) {
                (Some(a), Some(b)) => (a - b).abs() < 1e-9,
                (a, b) => a == b,
            };
            assert!(
                close(l.min, expected_min),
                "{label}: {l:?} vs {expected_min:?}"
            );
            assert!(close(l.max, Some(total + slack)), "{label}: {l:?}");
        }
        // The case reproduce holds to Table 3: within RMSE_TOLERANCE of it.
        if case.profile == "multi-pma-2" && case.omega_rad_s == 1.0 {
            let table3 = case.paper.rmse_deg.expect("Table 3");
            let l = limit(r, "rmse_deg");
            let (lo, hi) = (l.min.expect("min"), l.max.expect("max"));
            assert!(
                lo >= table3 * (1.0 - RMSE_TOLERANCE) - 0.01,
                "{label}: {l:?}"
            );
            assert!(hi <= table3 * (1.0 + RMSE_TOLERANCE), "{label}: {l:?}");
        }
        assert!(limit(r, "rmse_deg").max.is_some(), "{label}: an RMSE bound");
        check_simulate_passes(label, r);
    }
}

#[test]
fn the_robustness_suite_holds_reproduces_targets_and_the_fault_bounds() {
    let (suite, runs) = suite("robustness");
    let mut model_cases = Vec::new();
    for (entry, r) in suite.runs.iter().zip(&runs) {
        if r.controller == Some(Controller::Model) {
            assert_eq!(r.profile, ROBUSTNESS_PROFILE, "{}", entry.name);
            let (_, omega, _) = sine(r);
            let target = MODEL_TARGET_RMSE_DEG
                .iter()
                .find(|(w, _)| *w == omega)
                .map(|(_, t)| *t)
                .expect("a target for this ω");
            assert_eq!(limit(r, "rmse_deg").max, Some(target), "{}", entry.name);
            model_cases.push((omega, r.load_kg.expect("load")));
            check_simulate_passes(&entry.name, r);
        } else {
            // The link-fault runs: their faults are what e2e_faults injects.
            assert!(!r.faults.is_empty(), "{}", entry.name);
        }
    }
    for (omega, _) in MODEL_TARGET_RMSE_DEG {
        for load in ROBUSTNESS_LOADS_KG {
            assert!(
                model_cases.contains(&(omega, load)),
                "robustness.toml lacks ω = {omega}, {load} kg"
            );
        }
    }
}
