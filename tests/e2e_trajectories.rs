//! Every trajectory kind the protocol has, through the whole pipeline:
//! parametric (sine, step, ramp, chirp) and point tables, including one
//! larger than the MCU's table, streamed while the run goes.

use std::time::Duration;

use ankle_e2e::Daemon;
use serde_json::{Value, json};

fn run(daemon: &Daemon, trajectory: Value) -> Value {
    let id = daemon.submit(&json!({"profile": "multi-pma-4", "trajectory": trajectory}));
    daemon.wait_finished(id, Duration::from_secs(60))
}

fn assert_complete(run: &Value, duration_s: f64) {
    assert_eq!(run["state"], "completed", "{run}");
    assert_eq!(run["verdict"], "pass", "{run}");
    let samples = run["metrics"]["samples"].as_u64().unwrap_or(0);
    assert_eq!(samples, (duration_s * 1000.0) as u64, "{run}");
}

fn points(n: usize, dt_s: f64) -> Vec<Value> {
    (0..n)
        .map(|i| {
            let t = i as f64 * dt_s;
            json!({"t_s": (t * 1000.0).round() / 1000.0, "angle_deg": 15.0 * t.sin()})
        })
        .collect()
}

#[test]
fn every_trajectory_kind_runs_to_its_end() {
    let dir = tempfile::tempdir().expect("temp dir");
    let daemon = Daemon::start(dir.path(), &["--emulate", "--emulate-speed", "max"]);
    daemon.wait_connected(Duration::from_secs(15));
    let kinds = [
        json!({"kind": "step", "from_deg": 0, "to_deg": 10, "at_s": 0.5, "duration_s": 2}),
        json!({"kind": "ramp", "from_deg": -5, "to_deg": 15, "rate_deg_s": 20, "duration_s": 2}),
        json!({"kind": "chirp", "amplitude_deg": 10, "f0_hz": 0.1, "f1_hz": 1, "duration_s": 2}),
        json!({"kind": "sine", "amplitude_deg": 10, "omega_rad_s": 2, "offset_deg": 5, "duration_s": 2}),
    ];
    for kind in kinds {
        assert_complete(&run(&daemon, kind), 2.0);
    }
}

#[test]
fn point_tables_small_and_streamed() {
    let dir = tempfile::tempdir().expect("temp dir");
    let daemon = Daemon::start(dir.path(), &["--emulate", "--emulate-speed", "max"]);
    let bench = daemon.wait_connected(Duration::from_secs(15));
    let capacity = bench["link"]["firmware"]["max_trajectory_points"]
        .as_u64()
        .unwrap_or(0) as usize;
    assert!(capacity > 16, "{bench}");
    // Fits the MCU's table.
    let small = points(capacity / 2, 0.04);
    assert_complete(
        &run(
            &daemon,
            json!({"kind": "points", "points": small, "duration_s": 6}),
        ),
        6.0,
    );
    // Several times the table: the rest is streamed during the run.
    let large = points(capacity * 4, 0.01);
    let duration_s = (capacity * 4) as f64 * 0.01;
    let duration_s = duration_s.ceil();
    assert_complete(
        &run(
            &daemon,
            json!({"kind": "points", "points": large, "duration_s": duration_s}),
        ),
        duration_s,
    );
}

/// A 50 000-point table at 1 ms spacing (200 times the MCU's buffer) at max
/// speed: the accelerated bench waits for the streamed chunks as it waits
/// for heartbeat acknowledgements, so every sample arrives and the table
/// never underruns.
#[test]
fn a_dense_50000_point_table_streams_at_max_speed() {
    let dir = tempfile::tempdir().expect("temp dir");
    let daemon = Daemon::start(dir.path(), &["--emulate", "--emulate-speed", "max"]);
    daemon.wait_connected(Duration::from_secs(15));
    let table = points(50_000, 0.001);
    let id = daemon.submit(&json!({
        "profile": "multi-pma-4",
        "trajectory": {"kind": "points", "points": table, "duration_s": 50},
    }));
    let run = daemon.wait_finished(id, Duration::from_secs(240));
    assert_complete(&run, 50.0);
    let accounting = &run["metrics"]["accounting"];
    assert_eq!(
        run["metrics"]["mcu_reported_samples"], 50_000,
        "{accounting}"
    );
}
