//! 1 % of the MCU's frames corrupted on the wire: the daemon counts them,
//! does not crash, and the run's verdict reflects the lost samples.

use std::time::Duration;

use ankle_e2e::{Daemon, sine_run};
use serde_json::json;

#[test]
fn one_percent_corrupted_frames_are_counted_and_fail_the_verdict() {
    let dir = tempfile::tempdir().expect("temp dir");
    let daemon = Daemon::start(dir.path(), &["--emulate", "--emulate-speed", "max"]);
    daemon.wait_connected(Duration::from_secs(15));
    let mut body = sine_run("multi-pma-4", 20.0, 1.0, 12.0);
    body["faults"] =
        json!([{"at_s": 0, "fault": {"kind": "corrupt_frames", "per_million": 10000}}]);
    let id = daemon.submit(&body);
    let run = daemon.wait_finished(id, Duration::from_secs(60));
    assert_eq!(run["state"], "completed", "{run}");
    let m = &run["metrics"];
    let corrupted = m["corrupted_frames"].as_u64().unwrap_or(0);
    let missing = m["sequence"]["missing_samples"].as_u64().unwrap_or(0);
    let samples = m["samples"].as_u64().unwrap_or(0);
    // ~1 % of ~12 000 frames; the decisions are seeded, the bounds generous.
    assert!(
        (40..=300).contains(&corrupted),
        "corrupted frames {corrupted}: {run}"
    );
    assert!(
        missing > 0 && missing <= corrupted,
        "missing {missing}, corrupted {corrupted}"
    );
    // Every sample arrived or is counted missing (a loss at the very start
    // or end has no neighbour to show it).
    assert!(
        (11_995..=12_000).contains(&(samples + missing)),
        "{samples} + {missing}"
    );
    assert_eq!(run["verdict"], "fail", "data loss fails the verdict: {run}");
    let failed: Vec<&str> = run["measurements"]
        .as_array()
        .into_iter()
        .flatten()
        .filter(|m| m["outcome"] == "fail")
        .filter_map(|m| m["name"].as_str())
        .collect();
    assert!(
        failed.contains(&"missing_samples") && failed.contains(&"corrupted_frames"),
        "{failed:?}"
    );
    let bench = daemon.get("/api/v1/bench").json();
    let crc = bench["link"]["counters"]["crc_errors"]
        .as_u64()
        .unwrap_or(0)
        + bench["link"]["counters"]["cobs_errors"]
            .as_u64()
            .unwrap_or(0)
        + bench["link"]["counters"]["other_frame_errors"]
            .as_u64()
            .unwrap_or(0);
    assert!(crc >= corrupted, "link counters {bench}");
    // The daemon still serves, and the next run (faults cleared) is clean.
    assert_eq!(daemon.get("/api/v1/health").status, 200);
    let next = daemon.submit(&sine_run("multi-pma-4", 20.0, 1.0, 12.0));
    let next = daemon.wait_finished(next, Duration::from_secs(60));
    assert_eq!(next["state"], "completed", "{next}");
    assert_eq!(next["metrics"]["corrupted_frames"], 0, "{next}");
    assert_eq!(next["verdict"], "pass", "{next}");
}

#[test]
fn a_dropped_frame_rate_is_seen_as_missing_samples() {
    let dir = tempfile::tempdir().expect("temp dir");
    let daemon = Daemon::start(dir.path(), &["--emulate", "--emulate-speed", "max"]);
    daemon.wait_connected(Duration::from_secs(15));
    let mut body = sine_run("multi-pma-4", 20.0, 1.0, 6.0);
    body["faults"] = json!([{"at_s": 0, "fault": {"kind": "drop_frames", "per_million": 20000}}]);
    let run = daemon.wait_finished(daemon.submit(&body), Duration::from_secs(60));
    let m = &run["metrics"];
    let missing = m["sequence"]["missing_samples"].as_u64().unwrap_or(0);
    assert!(missing > 20, "{run}");
    assert!(
        m["dropped_frames"].as_u64().unwrap_or(0) >= missing,
        "{run}"
    );
    assert_eq!(m["corrupted_frames"], 0);
    assert_eq!(run["verdict"], "fail");
}

#[test]
fn an_mcu_reset_mid_run_fails_the_run_and_the_link_handshakes_again() {
    let dir = tempfile::tempdir().expect("temp dir");
    let daemon = Daemon::start(dir.path(), &["--emulate", "--emulate-speed", "max"]);
    daemon.wait_connected(Duration::from_secs(15));
    daemon.check_mcu_reset_mid_run(6.0);
}
