//! Abort and e-stop in the middle of a run (realtime bench): the MCU
//! reports the safe state, the run ends `aborted` / `failed` with its
//! reason, the samples received so far are kept, and the bench serves the
//! next run.

use std::time::Duration;

use ankle_e2e::{Daemon, RELAXED_WATCHDOG, csv_rows, sine_run};
use serde_json::Value;

fn event_texts(run: &Value) -> Vec<String> {
    run["events"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|e| e["text"].as_str().map(str::to_owned))
                .collect()
        })
        .unwrap_or_default()
}

fn kept_samples(daemon: &Daemon, id: i64, run: &Value) -> u64 {
    let samples = run["metrics"]["samples"].as_u64().unwrap_or(0);
    assert!(samples > 500, "about a second of samples kept: {run}");
    assert_eq!(csv_rows(&daemon.samples_csv(id)) as u64, samples);
    samples
}

#[test]
fn abort_mid_run_reaches_the_safe_state_and_keeps_the_samples() {
    let dir = tempfile::tempdir().expect("temp dir");
    let daemon = Daemon::start(
        dir.path(),
        &["--emulate", RELAXED_WATCHDOG[0], RELAXED_WATCHDOG[1]],
    );
    daemon.wait_connected(Duration::from_secs(15));
    let id = daemon.submit(&sine_run("multi-pma-4", 20.0, 1.0, 8.0));
    daemon.wait_progress(id, 1.0, Duration::from_secs(20));
    let a = daemon.post(&format!("/api/v1/runs/{id}/abort"), "");
    assert_eq!(a.status, 202, "{}", a.text);
    let run = daemon.wait_finished(id, Duration::from_secs(10));
    assert_eq!(run["state"], "aborted", "{run}");
    assert_eq!(run["verdict"], "fail");
    assert!(
        run["reason"]
            .as_str()
            .unwrap_or_default()
            .contains("aborted by the operator"),
        "{run}"
    );
    let events = event_texts(&run);
    assert!(
        events
            .iter()
            .any(|e| e == "MCU state SafeState (HostAbort)"),
        "the MCU reports the safe state: {events:?}"
    );
    let samples = kept_samples(&daemon, id, &run);
    assert!(samples < 8000, "the run stopped early: {samples}");
    // Aborting it again conflicts with its state.
    assert_eq!(
        daemon.post(&format!("/api/v1/runs/{id}/abort"), "").status,
        409
    );
    // The bench takes the next run (from the safe state).
    let next = daemon.submit(&sine_run("multi-pma-4", 10.0, 2.0, 0.5));
    let next = daemon.wait_finished(next, Duration::from_secs(20));
    assert_eq!(next["state"], "completed", "{next}");
}

#[test]
fn estop_mid_run_fails_the_run_and_latches_until_reset() {
    let dir = tempfile::tempdir().expect("temp dir");
    let daemon = Daemon::start(
        dir.path(),
        &["--emulate", RELAXED_WATCHDOG[0], RELAXED_WATCHDOG[1]],
    );
    daemon.wait_connected(Duration::from_secs(15));
    let id = daemon.submit(&sine_run("multi-pma-4", 20.0, 1.0, 8.0));
    daemon.wait_progress(id, 1.0, Duration::from_secs(20));
    let a = daemon.post("/api/v1/estop", "");
    assert_eq!(a.status, 200, "{}", a.text);
    assert_eq!(a.json()["runs"]["estop_latched"], true);
    let run = daemon.wait_finished(id, Duration::from_secs(10));
    assert_eq!(run["state"], "failed", "{run}");
    assert!(
        run["reason"]
            .as_str()
            .unwrap_or_default()
            .contains("e-stop"),
        "{run}"
    );
    let events = event_texts(&run);
    assert!(
        events.iter().any(|e| e == "MCU state EStopLatched (EStop)"),
        "the MCU reports the latched e-stop: {events:?}"
    );
    kept_samples(&daemon, id, &run);
    // While latched, a new run conflicts with the bench state.
    let refused = daemon.post(
        "/api/v1/runs",
        &daemon
            .for_this_bench(sine_run("multi-pma-4", 10.0, 1.0, 1.0))
            .to_string(),
    );
    assert_eq!(refused.status, 409, "{}", refused.text);
    assert_eq!(refused.json()["error"], "conflict");
    let reset = daemon.post("/api/v1/estop/reset", "");
    assert_eq!(reset.status, 200, "{}", reset.text);
    assert_eq!(reset.json()["runs"]["estop_latched"], false);
    let next = daemon.submit(&sine_run("multi-pma-4", 10.0, 2.0, 0.5));
    let next = daemon.wait_finished(next, Duration::from_secs(20));
    assert_eq!(next["state"], "completed", "{next}");
}
