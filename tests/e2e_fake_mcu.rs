//! The daemon against a misbehaving device: a scripted fake MCU
//! (`ankle_e2e::fake_mcu`) on a real PTY, the real daemon process. Each
//! case checks the exact verdict, counters, state and reason.

use std::time::{Duration, Instant};

use ankle_e2e::fake_mcu::{FakeBench, Script};
use ankle_e2e::{csv_rows, sine_run, wait_for};
use ankle_protocol::Reason;
use serde_json::Value;

/// A 1 s run (the fake runs `Script::run_s` whatever the trajectory).
fn one_run(b: &FakeBench) -> Value {
    let id = b.daemon.submit(&sine_run("multi-pma-4", 10.0, 1.0, 1.0));
    b.daemon.wait_finished(id, Duration::from_secs(30))
}

fn acc(run: &Value, name: &str) -> u64 {
    run["metrics"]["accounting"][name]
        .as_u64()
        .unwrap_or_else(|| panic!("no accounting.{name}: {run}"))
}

fn failed_measurements(run: &Value) -> Vec<String> {
    run["measurements"]
        .as_array()
        .into_iter()
        .flatten()
        .filter(|m| m["outcome"] == "fail")
        .filter_map(|m| m["name"].as_str().map(str::to_owned))
        .collect()
}

fn events(run: &Value) -> Vec<String> {
    run["events"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|e| e["text"].as_str().map(str::to_owned))
        .collect()
}

#[test]
fn a_clean_device_passes_with_every_sample() {
    let b = FakeBench::connected(Script::default());
    let run = one_run(&b);
    assert_eq!(run["state"], "completed", "{run}");
    assert_eq!(run["verdict"], "pass", "{run}");
    assert_eq!(run["metrics"]["samples"], 1000, "{run}");
    assert_eq!(acc(&run, "missing_samples"), 0);
    assert_eq!(acc(&run, "duplicate_samples"), 0);
    assert_eq!(acc(&run, "device_samples"), 1000);
    assert_eq!(csv_rows(&b.daemon.samples_csv(1)), 1000);
}

#[test]
fn a_lost_tail_is_missing_and_fails_the_verdict() {
    let b = FakeBench::connected(Script {
        tail_loss: 100,
        ..Script::default()
    });
    let run = one_run(&b);
    assert_eq!(run["state"], "completed", "{run}");
    assert_eq!(run["verdict"], "fail", "{run}");
    assert_eq!(run["metrics"]["samples"], 900);
    assert_eq!(acc(&run, "missing_samples"), 100);
    assert_eq!(run["metrics"]["sequence"]["missing_samples"], 100);
    assert_eq!(failed_measurements(&run), vec!["missing_samples"]);
    assert_eq!(run["reason"], "out of limits: missing_samples 100 > 0");
}

#[test]
fn a_relaxed_limit_lets_a_lossy_run_pass_and_says_so() {
    let b = FakeBench::connected(Script {
        tail_loss: 10,
        ..Script::default()
    });
    let mut body = sine_run("multi-pma-4", 10.0, 1.0, 1.0);
    body["limits"] = serde_json::json!({"missing_samples": {"max": 20}});
    let run = b
        .daemon
        .wait_finished(b.daemon.submit(&body), Duration::from_secs(30));
    assert_eq!(run["verdict"], "pass", "{run}");
    assert_eq!(acc(&run, "missing_samples"), 10);
    let m = run["measurements"]
        .as_array()
        .into_iter()
        .flatten()
        .find(|m| m["name"] == "missing_samples")
        .cloned()
        .unwrap_or_default();
    assert_eq!(m["value"], 10.0, "{m}");
    assert_eq!(m["max"], 20.0, "the relaxed limit is recorded: {m}");
}

#[test]
fn duplicates_are_dropped_and_counted() {
    let b = FakeBench::connected(Script {
        duplicate_every: Some(50),
        ..Script::default()
    });
    let run = one_run(&b);
    assert_eq!(run["verdict"], "pass", "{run}");
    assert_eq!(run["metrics"]["samples"], 1000);
    assert_eq!(acc(&run, "duplicate_samples"), 20);
    assert_eq!(acc(&run, "received_frames"), 1020);
    assert_eq!(acc(&run, "missing_samples"), 0);
    // A duplicate is not out of order, not reordered, not a reset.
    assert_eq!(acc(&run, "reordered_samples"), 0);
    assert_eq!(acc(&run, "mcu_resets"), 0);
    assert_eq!(
        run["metrics"]["sequence"]["out_of_order_samples"], 0,
        "{run}"
    );
    assert_eq!(run["metrics"]["sequence"]["duplicate_samples"], 20, "{run}");
    assert_eq!(csv_rows(&b.daemon.samples_csv(1)), 1000);
}

#[test]
fn swapped_pairs_are_reordered_not_missing() {
    let b = FakeBench::connected(Script {
        swap_every: Some(21),
        ..Script::default()
    });
    let run = one_run(&b);
    assert_eq!(run["verdict"], "pass", "{run}");
    assert_eq!(run["metrics"]["samples"], 1000);
    assert_eq!(acc(&run, "reordered_samples"), 47);
    assert_eq!(acc(&run, "missing_samples"), 0);
    assert_eq!(run["metrics"]["dropped_frames"], 0);
    // The CSV is in sequence order.
    let csv = b.daemon.samples_csv(1);
    let mut lines = ankle_e2e::csv_lines(&csv);
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let col = header
        .iter()
        .position(|h| *h == "sample_seq")
        .expect("column");
    let seqs: Vec<u64> = lines
        .filter_map(|l| l.split(',').nth(col)?.parse().ok())
        .collect();
    assert!(seqs.windows(2).all(|w| w[1] == w[0] + 1), "in order");
}

/// A link that reorders whole frames (envelope `seq` and `sample_seq`):
/// each swap is one reordered sample, no dropped frame, no missing sample.
#[test]
fn frames_swapped_on_the_link_are_reordered_not_dropped() {
    let b = FakeBench::connected(Script {
        swap_frames_every: Some(21),
        ..Script::default()
    });
    let run = one_run(&b);
    assert_eq!(run["verdict"], "pass", "{run}");
    assert_eq!(run["metrics"]["samples"], 1000);
    assert_eq!(acc(&run, "reordered_samples"), 47, "{run}");
    assert_eq!(acc(&run, "duplicate_samples"), 0);
    assert_eq!(acc(&run, "missing_samples"), 0);
    assert_eq!(run["metrics"]["dropped_frames"], 0, "{run}");
    assert_eq!(run["metrics"]["sequence"]["out_of_order_samples"], 47);
    let link = b.daemon.get("/api/v1/bench").json()["link"]["counters"].clone();
    assert_eq!(link["frames_missing"], 0, "{link}");
}

/// `sample_seq` going back 1000 while the clock goes on is the MCU reset
/// SPEC §6.1 describes, not a thousand duplicates.
#[test]
fn a_sample_sequence_jumping_back_is_an_mcu_reset_not_duplicates() {
    let b = FakeBench::connected(Script {
        sample_seq_back_at: Some((0.5, 1000)),
        ..Script::default()
    });
    let run = one_run(&b);
    assert_eq!(run["state"], "failed", "{run}");
    let reason = run["reason"].as_str().unwrap_or_default();
    assert!(reason.starts_with("MCU reset (unannounced"), "{run}");
    assert_eq!(acc(&run, "duplicate_samples"), 0, "{run}");
    assert_eq!(acc(&run, "late_samples"), 0, "{run}");
}

/// `Fault` then, as the very next frame, `State(SafeState)` (the SPEC's
/// order): the run fails with the fault in words, the log does not claim
/// the MCU stayed unsafe, and no `Abort` (which the safe MCU refuses) is sent.
#[test]
fn a_fault_followed_by_the_safe_state_is_not_aborted() {
    let b = FakeBench::connected(Script {
        fault_then_safe_at: Some((0.5, Reason::SensorFault, 1)),
        ..Script::default()
    });
    let run = one_run(&b);
    assert_eq!(run["state"], "failed", "{run}");
    assert_eq!(
        run["reason"], "sensor fault: force reading invalid",
        "{run}"
    );
    assert!(
        !events(&run)
            .iter()
            .any(|e| e.contains("without entering its safe state")),
        "{run}"
    );
    // The next run's set-up goes through (the bench is brought back with
    // `Stop`), and no `Abort` was ever sent.
    let next = one_run(&b);
    assert_eq!(next["state"], "completed", "{next}");
    let commands = b.fake.observed().commands;
    assert!(!commands.contains(&"Abort"), "{commands:?}");
}

#[test]
fn telemetry_ten_times_too_fast_is_a_protocol_violation() {
    let b = FakeBench::connected(Script {
        samples_per_period: 10,
        ..Script::default()
    });
    let run = one_run(&b);
    assert_eq!(run["verdict"], "fail", "{run}");
    assert_eq!(run["metrics"]["samples"], 10_000);
    assert_eq!(acc(&run, "rate_violations"), 9_999);
    assert_eq!(failed_measurements(&run), vec!["rate_violations"]);
    assert!(
        events(&run)
            .iter()
            .any(|e| e.starts_with("protocol violation: telemetry faster")),
        "{run}"
    );
}

#[test]
fn a_fault_without_a_safe_state_fails_the_run_in_words() {
    let b = FakeBench::connected(Script {
        fault_at: Some((0.5, Reason::SensorFault, 1)),
        ..Script::default()
    });
    let run = one_run(&b);
    assert_eq!(run["state"], "failed", "{run}");
    assert_eq!(run["verdict"], "fail");
    assert_eq!(run["reason"], "sensor fault: force reading invalid");
    assert!(
        b.fake.observed().commands.contains(&"Abort"),
        "the host aborts"
    );
}

#[test]
fn a_device_gone_quiet_is_stale_then_lost_and_fails_the_run_within_the_bound() {
    let b = FakeBench::connected(Script {
        run_s: 5.0,
        quiet_at: Some(0.5),
        ..Script::default()
    });
    let id = b.daemon.submit(&sine_run("multi-pma-4", 10.0, 1.0, 5.0));
    b.daemon.wait_progress(id, 0.3, Duration::from_secs(10));
    let t0 = Instant::now();
    let run = b.daemon.wait_finished(id, Duration::from_secs(10));
    let took = t0.elapsed();
    assert_eq!(run["state"], "failed", "{run}");
    let reason = run["reason"].as_str().unwrap_or_default();
    assert!(reason.starts_with("link lost (no answer for "), "{run}");
    // 0.2 s before the quiet, the 500 ms bound, a poll of 50 ms, slack.
    assert!(took < Duration::from_millis(1500), "failed after {took:?}");
    assert!(
        events(&run).iter().any(|e| e.starts_with("link stale")),
        "{run}"
    );
    let bench = b.daemon.get("/api/v1/bench").json();
    assert_ne!(bench["link"]["state"], "connected", "{bench}");
    assert_eq!(bench["runs"]["mcu_state"], Value::Null, "{bench}");
    assert_eq!(
        b.daemon.get("/api/v1/health").json()["bench_connected"],
        false
    );
}

#[test]
fn a_silent_device_is_counted_not_a_dead_wire() {
    let b = FakeBench::start(Script {
        silent: true,
        ..Script::default()
    });
    wait_for(Duration::from_secs(10), "two failed handshakes", || {
        b.daemon.get("/api/v1/bench").json()["link"]["handshake_failures"]
            .as_u64()
            .unwrap_or(0)
            >= 2
    });
    let link = b.daemon.get("/api/v1/bench").json()["link"].clone();
    assert_ne!(link["state"], "connected", "{link}");
    assert!(
        link["counters"]["tx_frames"].as_u64().unwrap_or(0) >= 2,
        "{link}"
    );
    assert!(
        link["last_error"]
            .as_str()
            .unwrap_or_default()
            .starts_with("no HelloReply"),
        "{link}"
    );
    assert!(b.fake.observed().hellos >= 2);
}

#[test]
fn a_wrong_fingerprint_is_refused_and_counted() {
    let b = FakeBench::start(Script {
        fingerprint: 0x0123_4567_89ab_cdef,
        ..Script::default()
    });
    wait_for(Duration::from_secs(10), "a failed handshake", || {
        b.daemon.get("/api/v1/bench").json()["link"]["handshake_failures"]
            .as_u64()
            .unwrap_or(0)
            >= 1
    });
    let link = b.daemon.get("/api/v1/bench").json()["link"].clone();
    assert_ne!(link["state"], "connected", "{link}");
    assert!(
        link["counters"]["rx_frames"].as_u64().unwrap_or(0) >= 1,
        "{link}"
    );
    assert!(
        link["last_error"]
            .as_str()
            .unwrap_or_default()
            .contains("fingerprint"),
        "{link}"
    );
    assert_eq!(link["connects"], 0);
}

#[test]
fn garbage_during_the_handshake_is_counted_from_the_first_byte() {
    let b = FakeBench::connected(Script {
        garbage_before_hello: 100_000,
        ..Script::default()
    });
    let link = b.daemon.get("/api/v1/bench").json()["link"].clone();
    assert!(
        link["counters"]["rx_bytes"].as_u64().unwrap_or(0) >= 100_000,
        "{link}"
    );
    assert!(
        link["counters"]["other_frame_errors"].as_u64().unwrap_or(0) >= 1,
        "{link}"
    );
    let run = one_run(&b);
    assert_eq!(run["verdict"], "pass", "{run}");
}

#[test]
fn corrupted_cut_and_glued_frames_are_counted_and_missing() {
    let b = FakeBench::connected(Script {
        corrupt_every: Some(100),
        cut_every: Some(150),
        glue_every: Some(250),
        ..Script::default()
    });
    let run = one_run(&b);
    assert_eq!(run["verdict"], "fail", "{run}");
    let missing = acc(&run, "missing_samples");
    let samples = run["metrics"]["samples"].as_u64().unwrap_or(0);
    assert_eq!(samples + missing, 1000, "{run}");
    let seen = b.fake.observed();
    assert!(seen.samples_damaged > 10, "{seen:?}");
    assert_eq!(
        (missing, run["metrics"]["corrupted_frames"].as_u64()),
        (seen.samples_damaged, Some(seen.frames_damaged)),
        "damaged {} samples in {} frames: {run}",
        seen.samples_damaged,
        seen.frames_damaged
    );
    let failed = failed_measurements(&run);
    assert!(failed.contains(&"missing_samples".to_owned()), "{failed:?}");
    assert!(
        failed.contains(&"corrupted_frames".to_owned()),
        "{failed:?}"
    );
}

#[test]
fn a_log_flood_does_not_starve_the_heartbeat() {
    let b = FakeBench::connected(Script {
        run_s: 3.0,
        logs_per_sample: 2,
        ..Script::default()
    });
    let t0 = Instant::now();
    let id = b.daemon.submit(&sine_run("multi-pma-4", 10.0, 1.0, 3.0));
    let run = b.daemon.wait_finished(id, Duration::from_secs(30));
    let gap = b.fake.observed().worst_heartbeat_gap(t0, Instant::now());
    assert_eq!(run["state"], "completed", "{run}");
    assert_eq!(run["verdict"], "pass", "{run}");
    assert_eq!(run["metrics"]["samples"], 3000);
    // The MCU watchdog's default is 90 ms; the heartbeat period 10 ms.
    assert!(
        gap < Duration::from_millis(90),
        "worst heartbeat gap {gap:?}"
    );
    // The record is bounded: 200 log lines kept, the other 5800 counted;
    // `GET /runs/{id}` stays small (a summary), the log is paged.
    let logs = events(&run)
        .iter()
        .filter(|e| e.starts_with("Info: sample"))
        .count();
    assert_eq!(logs, 200, "the first log lines are in the run's record");
    assert_eq!(
        run["event_summary"]["folded"], 5800,
        "{}",
        run["event_summary"]
    );
    assert_eq!(run["event_summary"]["by_kind"]["log"], 200);
    let body = b.daemon.get(&format!("/api/v1/runs/{id}")).text;
    assert!(
        body.len() < 20_000,
        "GET /runs/{id} is {} bytes",
        body.len()
    );
    let page = b
        .daemon
        .get(&format!("/api/v1/runs/{id}/events?per_page=50"))
        .json();
    assert_eq!(page["events"].as_array().map(Vec::len), Some(50));
    assert_eq!(page["folded"], 5800);
}

#[test]
fn an_unannounced_reset_is_detected_and_followed_by_a_handshake() {
    let b = FakeBench::connected(Script {
        run_s: 3.0,
        reset_at: Some(0.5),
        ..Script::default()
    });
    let run = b.daemon.wait_finished(
        b.daemon.submit(&sine_run("multi-pma-4", 10.0, 1.0, 3.0)),
        Duration::from_secs(30),
    );
    assert_eq!(run["state"], "failed", "{run}");
    let reason = run["reason"].as_str().unwrap_or_default();
    assert!(reason.starts_with("MCU reset (unannounced"), "{run}");
    let samples = run["metrics"]["samples"].as_u64().unwrap_or(0);
    assert!((400..=520).contains(&samples), "{run}");
    wait_for(Duration::from_secs(10), "a second handshake", || {
        b.daemon.get("/api/v1/bench").json()["link"]["connects"] == 2
    });
    assert!(b.fake.observed().hellos >= 2);
    let link = b.daemon.get("/api/v1/bench").json()["link"].clone();
    assert_eq!(
        link["last_error"],
        Value::Null,
        "cleared on recovery: {link}"
    );
    let history: Vec<String> = link["history"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|h| h["text"].as_str().map(str::to_owned))
        .collect();
    assert!(
        history
            .iter()
            .any(|h| h.starts_with("down: MCU reset (unannounced")),
        "{history:?}"
    );
}

#[test]
fn an_operator_estop_quickly_reset_is_recorded_as_the_estop() {
    let b = FakeBench::connected(Script {
        run_s: 5.0,
        lose_run_finished: true,
        ..Script::default()
    });
    let id = b.daemon.submit(&sine_run("multi-pma-4", 10.0, 1.0, 5.0));
    b.daemon.wait_progress(id, 0.3, Duration::from_secs(10));
    let stopped = b.daemon.post("/api/v1/estop", "");
    assert_eq!(stopped.status, 200, "{}", stopped.text);
    assert_eq!(stopped.json()["runs"]["mcu_state"], "EStopLatched");
    let reset = b.daemon.post("/api/v1/estop/reset", "");
    assert_eq!(reset.status, 200, "{}", reset.text);
    assert_eq!(
        reset.json()["runs"]["mcu_state"],
        "Disarmed",
        "{}",
        reset.text
    );
    assert_eq!(reset.json()["runs"]["estop_latched"], false);
    let run = b.daemon.wait_finished(id, Duration::from_secs(10));
    assert_eq!(run["state"], "failed", "{run}");
    assert_eq!(run["reason"], "e-stop (operator)", "{run}");
    let log = events(&run);
    assert!(
        log.iter()
            .any(|e| e == "no end-of-run report from the MCU; closed after its EStop"),
        "{log:?}"
    );
    assert!(
        !log.iter().any(|e| e.contains("trajectory's end")),
        "{log:?}"
    );
}

#[test]
fn a_bench_gone_quiet_mid_run_fails_it_and_is_brought_back_for_the_next_run() {
    // The device stops its telemetry 0.3 s into the first run but keeps
    // answering, and keeps that run going; it refuses what the protocol's
    // state machine refuses (Configure while running, Stop while stopping).
    let b = FakeBench::connected(Script {
        telemetry_quiet_at: Some(0.3),
        ..Script::default()
    });
    let id = b.daemon.submit(&sine_run("multi-pma-4", 10.0, 1.0, 1.0));
    b.daemon.wait_progress(id, 0.2, Duration::from_secs(10));
    let t0 = Instant::now();
    let run = b.daemon.wait_finished(id, Duration::from_secs(20));
    let took = t0.elapsed();
    assert_eq!(run["state"], "failed", "{run}");
    assert_eq!(
        run["reason"], "no telemetry from the bench for 5 s",
        "{run}"
    );
    // 5 s of silence, 0.5 s of confirmation with the link's deliveries
    // taken, a tick, slack for a loaded machine.
    assert!(
        took >= Duration::from_secs(4) && took < Duration::from_secs(8),
        "failed after {took:?}"
    );
    // The daemon brought the MCU back before anything else, and says so in
    // the failed run's log.
    let brought_back = |run: &Value| {
        events(run).iter().any(|e| {
            e.starts_with("bench brought back to a known state")
                && e.contains("Abort → SafeState, Stop → Disarmed")
        })
    };
    wait_for(Duration::from_secs(10), "the bench brought back", || {
        brought_back(&b.daemon.run(id))
    });
    // The next run on the same bench passes.
    let next = one_run(&b);
    assert_eq!(next["state"], "completed", "{next}");
    assert_eq!(next["verdict"], "pass", "{next}");
    assert_eq!(next["metrics"]["samples"], 1000, "{next}");
    let commands = b.fake.observed().commands;
    let first_start = commands
        .iter()
        .position(|c| *c == "Start")
        .expect("a Start");
    let after: Vec<&str> = commands[first_start + 1..].to_vec();
    assert_eq!(&after[..3], &["Abort", "Stop", "Configure"], "{commands:?}");
}
