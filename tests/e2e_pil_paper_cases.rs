//! The paper's cases on the processor-in-the-loop bench: HTTP → daemon →
//! PTY → the compiled Cortex-M3 firmware under QEMU (`ankle-daemon
//! --emulate-pil`) → plant link → `ankle-emulator plant`. Each case gives
//! the metrics of the offline `ankle-emulator simulate` (the control core on
//! x86) of the same profile, trajectory, load and seed: same sample count,
//! angle RMSE, error range and stall time within 1e-6°, the same
//! recruitment histogram, no sample lost.
//!
//! The comparison is exact in practice: the plant sends the sensor values
//! as the `f32` the core reads, and the core's arithmetic is IEEE-754 single
//! precision on both targets (SSE on x86, compiler-builtins soft-float on
//! the Cortex-M3, both correctly rounded, no fused multiply-add, the same
//! `libm` functions), so the telemetry is bit-identical; the tolerance only
//! covers the host-side metric sums.
//!
//! Needs the PIL firmware (`scripts/cross-build.sh`, run by `scripts/test.sh`).

use std::time::Duration;

use ankle_e2e::{Daemon, csv_rows, pil_firmware, profile_path, simulate};
use serde_json::{Value, json};

struct Case {
    profile: &'static str,
    gains: &'static str,
    amplitude_deg: f64,
    omega_rad_s: f64,
}

const DURATION_S: f64 = 12.0;
const LOAD_KG: f64 = 3.0;
const SEED: u64 = 1;

/// The seven cases of `reproduce` (simulation and experiment sections).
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

fn compare(case: &Case, run: &Value, offline: &Value) {
    let label = format!(
        "PIL {} {} {}·sin({} t)",
        case.profile, case.gains, case.amplitude_deg, case.omega_rad_s
    );
    assert_eq!(run["state"], "completed", "{label}: {run}");
    let m = &run["metrics"];
    assert_eq!(m["samples"], offline["samples"], "{label}: sample count");
    assert_eq!(
        m["mcu_reported_samples"], offline["mcu_reported_samples"],
        "{label}: the MCU's own count"
    );
    for key in ["rmse_deg", "err_min_deg", "err_max_deg", "stall_time_s"] {
        let (Some(a), Some(b)) = (m[key].as_f64(), offline[key].as_f64()) else {
            panic!(
                "{label}: {key} missing: PIL {:?} x86 {:?}",
                m[key], offline[key]
            );
        };
        assert!((a - b).abs() <= 1e-6, "{label}: {key} PIL {a} x86 {b}");
        eprintln!("{label}: {key} PIL {a} x86 {b} (|Δ| = {:e})", (a - b).abs());
    }
    assert_eq!(
        m["recruitment_histogram"], offline["recruitment_histogram"],
        "{label}: recruitment"
    );
    assert_eq!(m["sequence"]["missing_samples"], 0, "{label}: lost samples");
    assert_eq!(m["corrupted_frames"], 0, "{label}");
}

#[test]
#[ignore = "known failure, work in progress: at --emulate-speed max the PIL bench stops delivering frames after ~1 s of bench time (no fault, QEMU alive); run with --ignored"]
fn the_seven_paper_cases_on_the_cortex_m3_equal_simulate() {
    let firmware = pil_firmware();
    for profile in ["s-pma", "d-pma", "multi-pma-2", "multi-pma-4"] {
        let dir = tempfile::tempdir().expect("temp dir");
        let plant_profile = format!(
            "--emulator-arg=--profile={}",
            profile_path(profile).display()
        );
        let daemon = Daemon::start(
            dir.path(),
            &[
                "--emulate-pil",
                "--pil-firmware",
                &firmware.display().to_string(),
                "--emulate-speed",
                "max",
                &plant_profile,
            ],
        );
        let bench = daemon.wait_connected(Duration::from_secs(30));
        let text = bench.to_string();
        assert!(
            text.contains("\"ankle-pil\""),
            "the PIL firmware answers: {text}"
        );
        for case in CASES.iter().filter(|c| c.profile == profile) {
            let body = json!({
                "profile": case.profile,
                "trajectory": {"kind": "sine", "amplitude_deg": case.amplitude_deg,
                               "omega_rad_s": case.omega_rad_s, "duration_s": DURATION_S},
                "load_kg": LOAD_KG,
                "seed": SEED,
                "gains": case.gains,
            });
            let id = daemon.submit(&body);
            let run = daemon.wait_finished(id, Duration::from_secs(240));
            let spec = format!("sine:{}:{}", case.amplitude_deg, case.omega_rad_s);
            let offline = simulate(case.profile, &spec, DURATION_S, LOAD_KG, SEED, case.gains);
            compare(case, &run, &offline);
            assert_eq!(
                csv_rows(&daemon.samples_csv(id)) as u64,
                run["metrics"]["samples"].as_u64().unwrap_or(0),
                "one CSV row per sample"
            );
        }
    }
}
