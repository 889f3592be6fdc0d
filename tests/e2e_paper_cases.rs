//! The paper's cases over the whole pipeline (HTTP → daemon → PTY →
//! `ankle-emulator serve --speed max`) give exactly the metrics of the
//! offline `ankle-emulator simulate` of the same profile, trajectory, load
//! and seed: same sample count, RMSE equal to 1e-9, same error range — no
//! sample lost or reordered on the way.

use std::time::Duration;

use ankle_e2e::{Daemon, csv_rows, profile_path, simulate};
use serde_json::{Value, json};

struct Case {
    profile: &'static str,
    gains: &'static str,
    amplitude_deg: f64,
    omega_rad_s: f64,
}

const DURATION_S: f64 = 12.0;
const LOAD_KG: f64 = 3.0;

fn check_profile(profile: &'static str, cases: &[Case], seed: u64) {
    let dir = tempfile::tempdir().expect("temp dir");
    let emulator_profile = format!(
        "--emulator-arg=--profile={}",
        profile_path(profile).display()
    );
    let daemon = Daemon::start(
        dir.path(),
        &["--emulate", "--emulate-speed", "max", &emulator_profile],
    );
    daemon.wait_connected(Duration::from_secs(15));
    for case in cases.iter().filter(|c| c.profile == profile) {
        let body = json!({
            "profile": case.profile,
            "trajectory": {"kind": "sine", "amplitude_deg": case.amplitude_deg,
                           "omega_rad_s": case.omega_rad_s, "duration_s": DURATION_S},
            "load_kg": LOAD_KG,
            "seed": seed,
            "gains": case.gains,
        });
        let id = daemon.submit(&body);
        let run = daemon.wait_finished(id, Duration::from_secs(120));
        let spec = format!("sine:{}:{}", case.amplitude_deg, case.omega_rad_s);
        let offline = simulate(case.profile, &spec, DURATION_S, LOAD_KG, seed, case.gains);
        compare(case, &run, &offline);
        let csv = daemon.samples_csv(id);
        assert_eq!(
            csv_rows(&csv) as u64,
            run["metrics"]["samples"].as_u64().unwrap_or(0),
            "one CSV row per sample"
        );
    }
}

fn compare(case: &Case, run: &Value, offline: &Value) {
    let label = format!(
        "{} {} {}·sin({} t)",
        case.profile, case.gains, case.amplitude_deg, case.omega_rad_s
    );
    assert_eq!(run["state"], "completed", "{label}: {run}");
    assert_eq!(run["verdict"], "pass", "{label}: {run}");
    let m = &run["metrics"];
    assert_eq!(m["samples"], offline["samples"], "{label}: sample count");
    assert_eq!(
        m["mcu_reported_samples"], offline["mcu_reported_samples"],
        "{label}: the MCU's own count"
    );
    for key in ["rmse_deg", "err_min_deg", "err_max_deg", "stall_time_s"] {
        let (a, b) = (m[key].as_f64(), offline[key].as_f64());
        let (Some(a), Some(b)) = (a, b) else {
            panic!(
                "{label}: {key} missing: daemon {:?} offline {:?}",
                m[key], offline[key]
            );
        };
        assert!(
            (a - b).abs() <= 1e-9,
            "{label}: {key} daemon {a} offline {b}"
        );
    }
    assert_eq!(
        m["recruitment_histogram"], offline["recruitment_histogram"],
        "{label}"
    );
    assert_eq!(m["sequence"]["missing_samples"], 0, "{label}: lost samples");
    assert_eq!(
        m["sequence"]["out_of_order_samples"], 0,
        "{label}: reordered samples"
    );
    assert_eq!(m["corrupted_frames"], 0, "{label}");
}

/// Simulation section (Kp = 50 %/deg, Kd = 5 %/(deg/s)) and experiment
/// section (Kp = 1000 %/rad, Kd = 50 %/(rad/s)) of the paper.
const CASES: &[Case] = &[
    Case {
        profile: "s-pma",
        gains: "simulation",
        amplitude_deg: 20.0,
        omega_rad_s: 1.0,
    },
    Case {
        profile: "d-pma",
        gains: "simulation",
        amplitude_deg: 20.0,
        omega_rad_s: 1.0,
    },
    Case {
        profile: "multi-pma-4",
        gains: "simulation",
        amplitude_deg: 20.0,
        omega_rad_s: 1.0,
    },
    Case {
        profile: "multi-pma-2",
        gains: "experiment",
        amplitude_deg: 20.0,
        omega_rad_s: 1.0,
    },
    Case {
        profile: "multi-pma-2",
        gains: "experiment",
        amplitude_deg: 20.0,
        omega_rad_s: 2.0,
    },
    Case {
        profile: "multi-pma-4",
        gains: "experiment",
        amplitude_deg: 20.0,
        omega_rad_s: 1.0,
    },
    Case {
        profile: "multi-pma-4",
        gains: "experiment",
        amplitude_deg: 20.0,
        omega_rad_s: 2.0,
    },
];

#[test]
fn single_and_dual_pma_cases_match_simulate() {
    check_profile("s-pma", CASES, 1);
    check_profile("d-pma", CASES, 1);
}

#[test]
fn multi_pma_2_cases_match_simulate() {
    check_profile("multi-pma-2", CASES, 1);
}

#[test]
fn multi_pma_4_cases_match_simulate_with_another_seed() {
    check_profile("multi-pma-4", CASES, 7);
}
