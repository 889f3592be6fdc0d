//! Process failures on either side of the serial link.
//!
//! * The emulator killed mid-run: the run fails with "link lost", the
//!   daemon keeps serving, and it reconnects when a new emulator appears on
//!   the same path.
//! * The daemon killed mid-run: the emulator, no longer fed heartbeats,
//!   reaches the safe state within 100 ms of bench time (its watchdog works
//!   in bench time, also when the bench ran accelerated); a restarted daemon
//!   shows the run `interrupted`, with the history intact.

use std::time::Duration;

use ankle_e2e::{Daemon, Emulator, RELAXED_WATCHDOG, csv_rows, sine_run, wait_for};

#[test]
fn emulator_killed_mid_run_fails_the_run_and_the_daemon_reconnects() {
    let dir = tempfile::tempdir().expect("temp dir");
    let link = dir.path().join("bench.pty");
    let link_arg = link.display().to_string();
    let mut emulator = Emulator::start(&link, &["--speed", "realtime"]);
    let daemon = Daemon::start(
        &dir.path().join("data"),
        &[
            "--serial",
            &link_arg,
            RELAXED_WATCHDOG[0],
            RELAXED_WATCHDOG[1],
        ],
    );
    daemon.wait_connected(Duration::from_secs(15));
    let id = daemon.submit(&sine_run("multi-pma-4", 20.0, 1.0, 8.0));
    daemon.wait_progress(id, 1.0, Duration::from_secs(20));
    emulator.kill();
    let run = daemon.wait_finished(id, Duration::from_secs(10));
    assert_eq!(run["state"], "failed", "{run}");
    assert!(
        run["reason"]
            .as_str()
            .unwrap_or_default()
            .starts_with("link lost"),
        "{run}"
    );
    let samples = run["metrics"]["samples"].as_u64().unwrap_or(0);
    assert!(samples > 500, "{run}");
    assert_eq!(csv_rows(&daemon.samples_csv(id)) as u64, samples);
    // Still serving, without a bench.
    assert_eq!(daemon.get("/api/v1/health").status, 200);
    wait_for(Duration::from_secs(5), "the link to go down", || {
        daemon.get("/api/v1/bench").json()["link"]["state"] != "connected"
    });
    // A new emulator on the same path: the daemon reconnects and runs again.
    let _emulator = Emulator::start(&link, &["--speed", "max"]);
    let bench = daemon.wait_connected(Duration::from_secs(15));
    assert!(
        bench["link"]["connects"].as_u64().unwrap_or(0) >= 2,
        "{bench}"
    );
    let next = daemon.submit(&sine_run("multi-pma-4", 20.0, 1.0, 2.0));
    let next = daemon.wait_finished(next, Duration::from_secs(30));
    assert_eq!(next["state"], "completed", "{next}");
    assert_eq!(next["verdict"], "pass", "{next}");
}

/// Kill the daemon during an accelerated run; check the emulator's watchdog
/// and the records a restarted daemon shows.
#[test]
fn daemon_killed_mid_run_leaves_a_safe_bench_and_an_interrupted_record() {
    let dir = tempfile::tempdir().expect("temp dir");
    let data = dir.path().join("data");
    let link = dir.path().join("bench.pty");
    let link_arg = link.display().to_string();
    let emulator = Emulator::start(&link, &["--speed", "max"]);
    let mut daemon = Daemon::start(&data, &["--serial", &link_arg]);
    daemon.wait_connected(Duration::from_secs(15));
    // History before the crash.
    let done = daemon.submit(&sine_run("multi-pma-4", 20.0, 1.0, 2.0));
    let done_before = daemon.wait_finished(done, Duration::from_secs(30));
    assert_eq!(done_before["state"], "completed", "{done_before}");
    // A long accelerated run, killed after a few seconds of bench time.
    let id = daemon.submit(&sine_run("multi-pma-4", 20.0, 1.0, 600.0));
    daemon.wait_progress(id, 3.0, Duration::from_secs(30));
    daemon.kill();

    wait_for(Duration::from_secs(10), "the emulator's watchdog", || {
        !emulator.events("fault").is_empty()
    });
    let fault = &emulator.events("fault")[0];
    assert_eq!(fault["reason"], "HeartbeatLost", "{fault}");
    let at = fault["bench_time_us"].as_u64().unwrap_or(u64::MAX);
    let last_heartbeat = fault["last_heartbeat_bench_us"].as_u64().unwrap_or(0);
    assert!(
        at - last_heartbeat <= 100_000,
        "safe state {} µs of bench time after the last heartbeat",
        at - last_heartbeat
    );
    // The `State` trace comes after the `Fault` one (its own event).
    wait_for(Duration::from_secs(15), "the safe state's event", || {
        emulator
            .events("state")
            .iter()
            .any(|e| e["state"] == "SafeState")
    });
    let safe = emulator
        .events("state")
        .into_iter()
        .find(|e| e["state"] == "SafeState")
        .unwrap_or_else(|| panic!("no safe state: {:?}", emulator.stderr.snapshot()));
    assert_eq!(safe["reason"], "HeartbeatLost");
    assert!(safe["bench_time_us"].as_u64().unwrap_or(u64::MAX) - last_heartbeat <= 100_000);
    // The bench is no longer paced by the dead host.
    assert!(
        emulator
            .events("pacing")
            .iter()
            .any(|e| e["mode"] == "wall")
    );

    let daemon = Daemon::start(&data, &["--serial", &link_arg]);
    let run = daemon.run(id);
    assert_eq!(run["state"], "interrupted", "{run}");
    assert_eq!(run["verdict"], "fail");
    let samples = run["metrics"]["samples"].as_u64().unwrap_or(0);
    assert!(
        samples >= 2_000,
        "the samples recorded before the crash: {run}"
    );
    assert_eq!(csv_rows(&daemon.samples_csv(id)) as u64, samples);
    let done_after = daemon.run(done);
    assert_eq!(done_after["state"], "completed");
    assert_eq!(
        done_after["metrics"], done_before["metrics"],
        "history intact"
    );
    let page = daemon.get("/api/v1/runs").json();
    assert_eq!(page["total"], 2, "{page}");
    // And the restarted daemon drives the bench again.
    daemon.wait_connected(Duration::from_secs(15));
    let next = daemon.submit(&sine_run("multi-pma-4", 20.0, 1.0, 1.0));
    assert_eq!(
        daemon.wait_finished(next, Duration::from_secs(30))["state"],
        "completed"
    );
}
