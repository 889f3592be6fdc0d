//! Safety on the processor-in-the-loop bench (the compiled Cortex-M3
//! firmware under QEMU): abort, e-stop and a dead host each reach the safe
//! state, and the dead host's watchdog fires within 100 ms of bench time of
//! the last heartbeat — the firmware's watchdog counts the plant's bench
//! time, as it counts its crystal on hardware. A real MCU reset (the Cortex-M3
//! restarts) fails its run, and the firmware, back, opens the plant link again.

use std::time::Duration;

use ankle_e2e::{Daemon, PilBench, pil_firmware, sine_run, wait_for};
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

#[test]
fn abort_and_estop_on_the_pil_bench_reach_the_safe_state() {
    let dir = tempfile::tempdir().expect("temp dir");
    let firmware = pil_firmware().display().to_string();
    let daemon = Daemon::start(dir.path(), &["--emulate-pil", "--pil-firmware", &firmware]);
    daemon.wait_connected(Duration::from_secs(30));

    // Abort.
    let id = daemon.submit(&sine_run("multi-pma-4", 20.0, 1.0, 8.0));
    daemon.wait_progress(id, 1.0, Duration::from_secs(30));
    let a = daemon.post(&format!("/api/v1/runs/{id}/abort"), "");
    assert_eq!(a.status, 202, "{}", a.text);
    let run = daemon.wait_finished(id, Duration::from_secs(15));
    assert_eq!(run["state"], "aborted", "{run}");
    let events = event_texts(&run);
    assert!(
        events
            .iter()
            .any(|e| e == "MCU state SafeState (HostAbort)"),
        "the firmware reports the safe state: {events:?}"
    );
    let samples = run["metrics"]["samples"].as_u64().unwrap_or(0);
    assert!(samples > 500 && samples < 8000, "{run}");

    // E-stop, latched until reset.
    let id = daemon.submit(&sine_run("multi-pma-4", 20.0, 1.0, 8.0));
    daemon.wait_progress(id, 1.0, Duration::from_secs(30));
    let e = daemon.post("/api/v1/estop", "");
    assert_eq!(e.status, 200, "{}", e.text);
    let run = daemon.wait_finished(id, Duration::from_secs(15));
    assert_eq!(run["state"], "failed", "{run}");
    let events = event_texts(&run);
    assert!(
        events.iter().any(|e| e == "MCU state EStopLatched (EStop)"),
        "the firmware reports the latched e-stop: {events:?}"
    );
    assert_eq!(daemon.post("/api/v1/estop/reset", "").status, 200);
    let next = daemon.submit(&sine_run("multi-pma-4", 10.0, 2.0, 0.5));
    let next = daemon.wait_finished(next, Duration::from_secs(30));
    assert_eq!(next["state"], "completed", "{next}");
}

#[test]
fn an_mcu_reset_on_the_pil_bench_fails_the_run_and_the_firmware_comes_back() {
    let dir = tempfile::tempdir().expect("temp dir");
    let daemon = Daemon::start_pil_max_speed(dir.path(), &[]);
    daemon.wait_connected(Duration::from_secs(30));
    daemon.check_mcu_reset_mid_run(4.0);
}

#[test]
fn a_dead_host_leaves_the_pil_bench_safe_within_100_ms_of_bench_time() {
    let dir = tempfile::tempdir().expect("temp dir");
    let link = dir.path().join("pil.pty");
    let bench = PilBench::start(&link, &["--speed", "max"]);
    let mut daemon = Daemon::start(
        &dir.path().join("data"),
        &["--serial", &link.display().to_string()],
    );
    daemon.wait_connected(Duration::from_secs(30));
    let id = daemon.submit(&sine_run("multi-pma-4", 20.0, 1.0, 600.0));
    daemon.wait_progress(id, 2.0, Duration::from_secs(60));
    daemon.kill();

    wait_for(Duration::from_secs(15), "the firmware's watchdog", || {
        !bench.events("fault").is_empty()
    });
    let fault = &bench.events("fault")[0];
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
        bench
            .events("state")
            .iter()
            .any(|e| e["state"] == "SafeState")
    });
    let safe = bench
        .events("state")
        .into_iter()
        .find(|e| e["state"] == "SafeState")
        .unwrap_or_else(|| panic!("no safe state: {:?}", bench.stderr.snapshot()));
    assert_eq!(safe["reason"], "HeartbeatLost");
    assert!(safe["bench_time_us"].as_u64().unwrap_or(u64::MAX) - last_heartbeat <= 100_000);
    // No longer paced by the dead host.
    let pacing = bench.events("pacing");
    assert_eq!(
        pacing.last().map(|e| e["mode"].clone()),
        Some(Value::from("wall")),
        "{pacing:?}"
    );
}
