//! The twin through the daemon (docs/model.md §5): an emulated bench whose
//! true plant differs from its profile (`--emulate-plant`, four parameters
//! including a dead time and a force scale) shows the divergence in every
//! run's twin; a calibration job from three recorded runs recovers the
//! plant, becomes the bench's version 1 and brings a later run's twin
//! close; bad calibration requests are refused naming the item, with
//! nothing stored.

use std::time::{Duration, Instant};

use ankle_e2e::{Daemon, profile_path};
use serde_json::{Value, json};

const TRUE_PLANT: &str = "\
[pma]
force_scale = 0.9
[valve]
dead_time_ms = 8.0
discharge_coefficient = 0.55
[ankle]
damping_nms_per_rad = 2.5
";

const RUN_S: f64 = 4.0;

fn sine(profile: &str, amplitude_deg: f64, omega_rad_s: f64, offset_deg: f64) -> Value {
    json!({
        "profile": profile,
        "gains": "experiment",
        "trajectory": {"kind": "sine", "amplitude_deg": amplitude_deg,
            "omega_rad_s": omega_rad_s, "offset_deg": offset_deg, "duration_s": RUN_S},
    })
}

fn step() -> Value {
    json!({
        "profile": "multi-pma-4",
        "gains": "experiment",
        "trajectory": {"kind": "step", "from_deg": 0.0, "to_deg": 15.0, "at_s": 0.5,
            "duration_s": RUN_S},
    })
}

fn run_with_twin(daemon: &Daemon, request: &Value) -> (i64, Value) {
    let id = daemon.submit(&daemon.for_this_bench(request.clone()));
    let run = daemon.wait_finished(id, Duration::from_secs(120));
    assert_eq!(run["state"], "completed", "{run}");
    let twin = daemon.wait_twin(id, Duration::from_secs(120));
    assert_eq!(twin["state"], "done", "{twin}");
    (id, twin)
}

fn calibrate(daemon: &Daemon, bench: &str, body: &Value) -> (u16, Value) {
    let a = daemon.post(
        &format!("/api/v1/benches/{bench}/calibrations"),
        &body.to_string(),
    );
    (a.status, a.json())
}

#[test]
fn a_perturbed_bench_diverges_from_its_twin_until_calibrated() {
    let dir = tempfile::tempdir().expect("temp dir");
    let plant = dir.path().join("true-plant.toml");
    std::fs::write(&plant, TRUE_PLANT).expect("plant file");
    let emulator_profile = format!(
        "--emulator-arg=--profile={}",
        profile_path("multi-pma-4").display()
    );
    let data = dir.path().join("data");
    let plant_arg = plant.display().to_string();
    let daemon = Daemon::start(
        &data,
        &[
            "--emulate",
            "--emulate-speed",
            "max",
            "--emulate-plant",
            &plant_arg,
            &emulator_profile,
        ],
    );
    daemon.wait_connected(Duration::from_secs(15));
    let bench = daemon.own_bench_id();

    let (a, twin_a) = run_with_twin(&daemon, &sine("multi-pma-4", 20.0, 1.0, 0.0));
    let (b, _) = run_with_twin(&daemon, &sine("multi-pma-4", 20.0, 2.0, 0.0));
    let (c, _) = run_with_twin(&daemon, &step());
    let (held_out, twin_before) = run_with_twin(&daemon, &sine("multi-pma-4", 15.0, 3.0, 5.0));
    for twin in [&twin_a, &twin_before] {
        assert_eq!(twin["params_version"], 0);
        assert!(
            twin["angle_rmse_deg"].as_f64().unwrap_or(0.0) > 0.05,
            "the twin sees the bench's other plant: {twin}"
        );
        assert!(
            twin["valve_agreement"].as_f64().unwrap_or(1.0) < 1.0,
            "{twin}"
        );
    }
    let csv = daemon.get(&format!("/api/v1/runs/{a}/twin.csv"));
    assert_eq!(csv.status, 200, "{}", csv.text);
    assert!(
        csv.text
            .starts_with("time_s,desired_deg,bench_angle_deg,twin_angle_deg")
    );

    // Bad requests: refused naming the item, nothing stored.
    let params = json!([
        "pma.force_scale",
        "valve.dead_time_ms",
        "valve.discharge_coefficient",
        "ankle.damping_nms_per_rad"
    ]);
    let (other, _) = {
        let id = daemon.submit(&daemon.for_this_bench(sine("multi-pma-2", 10.0, 1.0, 0.0)));
        let run = daemon.wait_finished(id, Duration::from_secs(120));
        (id, run)
    };
    for (body, field, words) in [
        (
            json!({"runs": [a], "params": ["valve.dead_time"]}),
            "params[0]",
            "unknown parameter",
        ),
        (
            json!({"runs": [a], "params": ["valve.dead_time_ms=-5:10"]}),
            "params[0]",
            "physical range",
        ),
        (
            json!({"runs": [a, other], "params": params}),
            "runs[1]",
            "profile",
        ),
        (
            json!({"runs": [a, 999_999], "params": params}),
            "runs[1]",
            "no run",
        ),
        (json!({"runs": [], "params": params}), "runs", "run ids"),
    ] {
        let (status, answer) = calibrate(&daemon, &bench, &body);
        assert_eq!(status, 422, "{body} → {answer}");
        assert_eq!(answer["field"], field, "{body} → {answer}");
        assert!(
            answer["message"].as_str().unwrap_or("").contains(words),
            "{body} → {answer}"
        );
    }
    let detail = daemon.get(&format!("/api/v1/benches/{bench}"));
    assert_eq!(detail.status, 200, "{}", detail.text);
    assert!(
        detail.json()["calibration"].is_null(),
        "nothing stored: {}",
        detail.text
    );

    // The calibration job.
    let (status, job) = calibrate(
        &daemon,
        &bench,
        &json!({"runs": [a, b, c], "params": params, "held_out": held_out}),
    );
    assert_eq!(status, 202, "{job}");
    let job_id = job["id"].as_i64().expect("job id");
    let deadline = Instant::now() + Duration::from_secs(600);
    let job = loop {
        let a = daemon.get(&format!("/api/v1/benches/{bench}/calibrations/{job_id}"));
        assert_eq!(a.status, 200, "{}", a.text);
        let job = a.json();
        if job["state"] != "running" {
            break job;
        }
        assert!(
            Instant::now() < deadline,
            "calibration still running: {job}"
        );
        std::thread::sleep(Duration::from_millis(200));
    };
    assert_eq!(job["state"], "done", "{job}");
    assert_eq!(job["version"], 1, "{job}");
    let fitted = |key: &str| {
        job["report"]["params"]
            .as_array()
            .into_iter()
            .flatten()
            .find(|p| p["key"] == key)
            .and_then(|p| p["value"].as_f64())
            .unwrap_or_else(|| panic!("{key} in {job}"))
    };
    for (key, truth) in [
        ("pma.force_scale", 0.9),
        ("valve.discharge_coefficient", 0.55),
        ("ankle.damping_nms_per_rad", 2.5),
    ] {
        let v = fitted(key);
        assert!(
            (v - truth).abs() <= 0.05 * truth,
            "{key}: {v} vs {truth}\n{job}"
        );
    }
    assert!((fitted("valve.dead_time_ms") - 8.0).abs() <= 1.0, "{job}");
    let detail = daemon.get(&format!("/api/v1/benches/{bench}")).json();
    assert_eq!(detail["calibration"]["version"], 1, "{detail}");

    // A later run's twin uses version 1 and agrees far better.
    let (_, twin_after) = run_with_twin(&daemon, &sine("multi-pma-4", 15.0, 3.0, 5.0));
    assert_eq!(twin_after["params_version"], 1, "{twin_after}");
    let (before, after) = (
        twin_before["angle_rmse_deg"].as_f64().unwrap_or(0.0),
        twin_after["angle_rmse_deg"]
            .as_f64()
            .unwrap_or(f64::INFINITY),
    );
    assert!(
        after <= 0.1 * before,
        "twin RMSE {after}° after vs {before}° before"
    );
}
