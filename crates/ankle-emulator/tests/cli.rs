//! The `simulate` command line: JSON summary and CSV.

use std::process::Command;

#[test]
fn simulate_prints_the_summary_and_writes_one_csv_row_per_sample() {
    let dir = std::env::temp_dir().join(format!("ankle-emulator-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let csv = dir.join("run.csv");
    let profile = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../bench-configs/multi-pma-4.toml"
    );
    let out = Command::new(env!("CARGO_BIN_EXE_ankle-emulator"))
        .args([
            "simulate",
            "--profile",
            profile,
            "--trajectory",
            "sine:20:1",
        ])
        .args([
            "--duration",
            "2",
            "--load-kg",
            "3",
            "--gains",
            "simulation",
            "--seed",
            "4",
        ])
        .arg("--csv")
        .arg(&csv)
        .output()
        .expect("binary runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(summary["samples"], 2000);
    assert_eq!(summary["finish_reason"], "TrajectoryDone");
    for key in ["rmse_deg", "err_min_deg", "err_max_deg"] {
        assert!(summary[key].is_f64(), "{key}: {}", summary[key]);
    }
    assert!(summary["stall_intervals_s"].is_array());
    assert!(
        !summary["recruitment_summary"]
            .as_array()
            .expect("array")
            .is_empty()
    );
    let text = std::fs::read_to_string(&csv).expect("CSV written");
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("# ankle-hil samples v2"));
    let run = lines.next().expect("run line");
    assert!(
        run.starts_with("# run: {\"profile\":\"multi-pma-4\""),
        "{run}"
    );
    let header = lines.next().expect("header");
    assert!(
        header.starts_with("host_rx_us,mcu_time_us,sample_seq,desired_deg,angle_deg,error_deg,force_n,pressure_a_kpa"),
        "{header}"
    );
    assert_eq!(lines.count(), 2000);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn an_unknown_gain_set_is_refused() {
    let profile = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../bench-configs/multi-pma-4.toml"
    );
    let out = Command::new(env!("CARGO_BIN_EXE_ankle-emulator"))
        .args([
            "simulate",
            "--profile",
            profile,
            "--trajectory",
            "sine:20:1",
        ])
        .args(["--duration", "1", "--gains", "fast"])
        .output()
        .expect("binary runs");
    assert!(!out.status.success());
}

#[test]
fn reproduce_json_lists_the_cases_with_the_papers_figures_and_both_controllers() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../bench-configs");
    let out = Command::new(env!("CARGO_BIN_EXE_ankle-emulator"))
        .args(["reproduce", "--json", "--profiles-dir", dir])
        .output()
        .expect("binary runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let cases = report["cases"].as_array().expect("cases");
    // 3 simulation (paper), 4 experiment × 2 controllers, 2 ω × 5 robustness variants × 2.
    assert_eq!(cases.len(), 3 + 8 + 20);
    let count = |section: &str, controller: &str| {
        cases
            .iter()
            .filter(|c| c["section"] == section && c["controller"] == controller)
            .count()
    };
    assert_eq!(count("simulation", "paper"), 3);
    assert_eq!(count("simulation", "model"), 0);
    assert_eq!(count("experiment", "paper"), 4);
    assert_eq!(count("experiment", "model"), 4);
    assert_eq!(count("robustness", "paper"), 10);
    assert_eq!(count("robustness", "model"), 10);
    for c in cases {
        assert!(c["air_g"].as_f64().is_some_and(|g| g > 0.0), "{c}");
        assert!(c["valve_switchings_per_s"].is_f64(), "{c}");
        for key in [
            "profile",
            "omega_rad_s",
            "rmse_deg",
            "err_min_deg",
            "err_max_deg",
        ] {
            assert!(!c[key].is_null(), "{key} missing in {c}");
        }
        assert!(c["stall_intervals_s"].is_array());
        match c["section"].as_str() {
            Some("experiment") => assert!(c["paper_rmse_deg"].is_f64(), "{c}"),
            Some("simulation") => assert!(c["paper_stall_intervals_s"].is_array(), "{c}"),
            _ => assert!(c["variant"].is_string(), "{c}"),
        }
    }
    let n2 = cases
        .iter()
        .find(|c| {
            c["profile"] == "multi-pma-2" && c["omega_rad_s"] == 1.0 && c["controller"] == "paper"
        })
        .expect("N = 2, 20 sin t");
    assert_eq!(n2["paper_rmse_deg"], 2.0056);
    assert!(!report["checks"].as_array().expect("checks").is_empty());
}
