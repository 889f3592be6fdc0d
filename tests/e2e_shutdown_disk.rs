//! The daemon's own end and a full disk lose nothing: SIGTERM records the
//! queued runs and the running one `interrupted` (never `failed`), with the
//! running run's samples, within a bounded time; a disk that fills up
//! during a run fails it with "disk full", everything recorded before stays,
//! and the daemon keeps serving.

use std::time::{Duration, Instant};

use ankle_e2e::{Daemon, RELAXED_WATCHDOG, csv_rows, sine_run};

#[test]
fn sigterm_interrupts_the_queue_and_the_running_run_and_keeps_the_samples() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut daemon = Daemon::start(
        dir.path(),
        &["--emulate", RELAXED_WATCHDOG[0], RELAXED_WATCHDOG[1]],
    );
    daemon.wait_connected(Duration::from_secs(15));
    let running = daemon.submit(&sine_run("multi-pma-4", 20.0, 1.0, 30.0));
    let queued = [
        daemon.submit(&sine_run("multi-pma-4", 20.0, 1.0, 5.0)),
        daemon.submit(&sine_run("multi-pma-2", 20.0, 1.0, 5.0)),
    ];
    daemon.wait_progress(running, 1.0, Duration::from_secs(20));
    let t0 = Instant::now();
    let status = daemon.stop();
    let took = t0.elapsed();
    assert!(
        status.is_some_and(|s| s.success()),
        "clean exit: {status:?}"
    );
    assert!(took < Duration::from_secs(10), "shutdown took {took:?}");

    // A new daemon reads the records the old one left.
    let daemon = Daemon::start(dir.path(), &["--emulate"]);
    let run = daemon.run(running);
    assert_eq!(run["state"], "interrupted", "{run}");
    assert_eq!(
        run["reason"], "interrupted: the daemon shut down during the run",
        "recorded at shutdown, not at the next start: {run}"
    );
    let samples = run["metrics"]["samples"].as_u64().unwrap_or(0);
    assert!(samples > 500, "the samples until SIGTERM are kept: {run}");
    assert_eq!(csv_rows(&daemon.samples_csv(running)) as u64, samples);
    // In a lab (PostgreSQL) a run that names no bench is the lab's: this
    // daemon's shutdown leaves it queued for the next free bench (the
    // restarted daemon may already have taken it). On one bench it was
    // this daemon's own queue, and it ends with the daemon.
    let lab = daemon.is_lab();
    for id in queued {
        let run = daemon.run(id);
        if lab {
            assert_ne!(
                run["state"], "interrupted",
                "the lab's run stays the lab's: {run}"
            );
            assert_ne!(run["state"], "failed", "{run}");
            continue;
        }
        assert_eq!(run["state"], "interrupted", "{run}");
        assert_eq!(
            run["reason"], "interrupted: the daemon shut down before the run started",
            "{run}"
        );
    }
}

/// Megabytes free on the file system of `dir`.
fn free_mb(dir: &std::path::Path) -> u64 {
    let st = nix::sys::statvfs::statvfs(dir).expect("statvfs");
    #[allow(clippy::useless_conversion)]
    let bytes = u64::from(st.blocks_available()) * u64::from(st.fragment_size());
    bytes / (1024 * 1024)
}

#[test]
fn a_disk_that_fills_during_a_run_fails_it_and_keeps_what_was_recorded() {
    let dir = tempfile::tempdir().expect("temp dir");
    // The threshold sits 1 GB below today's free space (room for whatever
    // else writes to the disk meanwhile): the run starts, then a 3 GB file
    // allocated beside the records crosses it.
    let min_free_mb = free_mb(dir.path()).saturating_sub(1024).to_string();
    let daemon = Daemon::start(
        dir.path(),
        &[
            "--emulate",
            RELAXED_WATCHDOG[0],
            RELAXED_WATCHDOG[1],
            "--min-free-mb",
            &min_free_mb,
        ],
    );
    daemon.wait_connected(Duration::from_secs(15));
    let id = daemon.submit(&sine_run("multi-pma-4", 20.0, 1.0, 30.0));
    daemon.wait_progress(id, 1.0, Duration::from_secs(20));
    let filler = dir.path().join("filler.bin");
    let file = std::fs::File::create(&filler).expect("filler");
    nix::fcntl::fallocate(&file, nix::fcntl::FallocateFlags::empty(), 0, 3 << 30)
        .expect("fallocate 3 GB");
    let run = daemon.wait_finished(id, Duration::from_secs(20));
    assert_eq!(run["state"], "failed", "{run}");
    let reason = run["reason"].as_str().unwrap_or_default();
    assert!(reason.starts_with("disk full"), "{run}");
    let samples = run["metrics"]["samples"].as_u64().unwrap_or(0);
    assert!(samples > 500, "{run}");
    assert_eq!(csv_rows(&daemon.samples_csv(id)) as u64, samples);
    // Still serving; a new run is refused while the disk is full …
    assert_eq!(daemon.get("/api/v1/health").status, 200);
    let refused = daemon.post(
        "/api/v1/runs",
        &sine_run("multi-pma-4", 20.0, 1.0, 1.0).to_string(),
    );
    assert_eq!(refused.status, 507, "{}", refused.text);
    // … and accepted once it is freed.
    drop(file);
    std::fs::remove_file(&filler).expect("remove filler");
    let next = daemon.submit(&sine_run("multi-pma-4", 20.0, 1.0, 1.0));
    let run = daemon.wait_finished(next, Duration::from_secs(30));
    assert_eq!(run["state"], "completed", "{run}");
}
