//! Records served and kept as a lab needs them: downloads streamed from
//! disk (constant memory, decompressed as sent; HTTP Range on plain files), retention that deletes files and
//! rows together, a free-space check, a maximum run length per profile.

use std::io::Read;
use std::time::Duration;

use ankle_e2e::{Daemon, RELAXED_WATCHDOG, sine_run, wait_for};

/// Peak resident memory of process `pid`, kB (VmHWM).
fn peak_rss_kb(pid: u32) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).expect("proc status");
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .expect("VmHWM")
}

#[test]
fn downloads_stream_from_disk_with_range_and_constant_memory() {
    let dir = tempfile::tempdir().expect("temp dir");
    let daemon = Daemon::start(
        dir.path(),
        &[
            "--emulate",
            "--emulate-speed",
            "max",
            RELAXED_WATCHDOG[0],
            RELAXED_WATCHDOG[1],
        ],
    );
    daemon.wait_connected(Duration::from_secs(20));
    let id = daemon.submit(&sine_run("multi-pma-4", 10.0, 1.0, 0.5));
    let run = daemon.wait_finished(id, Duration::from_secs(60));
    assert_eq!(run["state"], "completed", "{run}");
    // The twin check rewrites the recording when it ends (the twin's
    // entities added): the big file below goes in after it.
    let twin = daemon.wait_twin(id, Duration::from_secs(120));
    assert_eq!(twin["state"], "done", "{twin}");
    // A recording of 256 MB as the daemon keeps it, a zstd stream (of
    // zeros: small on disk), served decompressed as it is sent.
    let rrd = dir.path().join("runs").join(format!("{id}.rrd.zst"));
    let size: u64 = 256 * 1024 * 1024;
    {
        let mut z = zstd::Encoder::new(std::fs::File::create(&rrd).expect("rrd"), 3).expect("zstd");
        let zeros = vec![0u8; 1 << 20];
        for _ in 0..size >> 20 {
            std::io::Write::write_all(&mut z, &zeros).expect("write");
        }
        z.finish().expect("finish");
    }
    let pid = daemon.pid().expect("pid");
    let before_kb = peak_rss_kb(pid);
    let url = format!("{}/api/v1/runs/{id}/recording.rrd", daemon.url);
    let downloads: Vec<_> = (0..8)
        .map(|_| {
            let url = url.clone();
            std::thread::spawn(move || {
                let client = reqwest::blocking::Client::builder()
                    .timeout(Duration::from_secs(120))
                    .build()
                    .expect("client");
                let mut r = client.get(&url).send().expect("GET recording");
                assert_eq!(r.status(), 200);
                let mut buf = vec![0u8; 1 << 16];
                let mut total = 0u64;
                loop {
                    let n = r.read(&mut buf).expect("read");
                    if n == 0 {
                        break;
                    }
                    total += n as u64;
                    // A slow reader: the daemon must not buffer ahead of it.
                    if total % (32 << 20) < (1 << 16) {
                        std::thread::sleep(Duration::from_millis(20));
                    }
                }
                total
            })
        })
        .collect();
    for d in downloads {
        assert_eq!(d.join().expect("download"), size);
    }
    let growth_mb = peak_rss_kb(pid).saturating_sub(before_kb) / 1024;
    assert!(
        growth_mb < 128,
        "8 concurrent downloads of 256 MB grew the daemon by {growth_mb} MB"
    );
    // A record kept plain (as before the zstd form; sparse: the page cache
    // serves it quickly) is served from disk with Range: the bytes asked
    // for, 206.
    std::fs::File::create(&rrd)
        .and_then(|f| f.set_len(size))
        .expect("big plain recording");
    let client = reqwest::blocking::Client::new();
    let r = client
        .get(&url)
        .header("range", "bytes=100-199")
        .send()
        .expect("range");
    assert_eq!(r.status(), 206);
    assert_eq!(
        r.headers()
            .get("content-range")
            .and_then(|v| v.to_str().ok()),
        Some(format!("bytes 100-199/{size}").as_str())
    );
    assert_eq!(r.bytes().expect("body").len(), 100);
    let r = client
        .get(&url)
        .header("range", format!("bytes={}-", size + 10))
        .send()
        .expect("range");
    assert_eq!(r.status(), 416);
    // The samples CSV streams too, with its type.
    let csv = client
        .get(format!("{}/api/v1/runs/{id}/samples", daemon.url))
        .send()
        .expect("samples");
    assert_eq!(csv.status(), 200);
    assert!(
        csv.headers()
            .get("content-type")
            .and_then(|v| v.to_str().ok())
            .is_some_and(|c| c.starts_with("text/csv"))
    );
    assert_eq!(ankle_e2e::csv_rows(&csv.text().expect("csv")), 500);
}

#[test]
fn retention_keeps_the_newest_runs_and_deletes_files_and_rows_together() {
    let dir = tempfile::tempdir().expect("temp dir");
    let daemon = Daemon::start(
        dir.path(),
        &[
            "--emulate",
            "--emulate-speed",
            "max",
            "--keep-runs",
            "2",
            RELAXED_WATCHDOG[0],
            RELAXED_WATCHDOG[1],
        ],
    );
    daemon.wait_connected(Duration::from_secs(20));
    let ids: Vec<i64> = (0..4)
        .map(|_| daemon.submit(&sine_run("multi-pma-4", 10.0, 1.0, 0.2)))
        .collect();
    for &id in &ids {
        daemon.wait_finished(id, Duration::from_secs(60));
    }
    let runs = dir.path().join("runs");
    wait_for(
        Duration::from_secs(30),
        "retention to delete two runs",
        || daemon.get("/api/v1/runs").json()["total"] == 2,
    );
    for &id in &ids[..2] {
        assert_eq!(daemon.get(&format!("/api/v1/runs/{id}")).status, 404);
        assert!(!runs.join(format!("{id}.csv.zst")).exists());
        assert!(!runs.join(format!("{id}.rrd.zst")).exists());
    }
    for &id in &ids[2..] {
        assert_eq!(daemon.run(id)["state"], "completed");
        assert!(runs.join(format!("{id}.csv.zst")).exists());
    }
}

#[test]
fn a_daemon_short_of_disk_refuses_runs_and_keeps_serving() {
    let dir = tempfile::tempdir().expect("temp dir");
    // More free space required than any disk has.
    let daemon = Daemon::start(dir.path(), &["--emulate", "--min-free-mb", "1000000000"]);
    let a = daemon.post(
        "/api/v1/runs",
        &sine_run("multi-pma-4", 10.0, 1.0, 1.0).to_string(),
    );
    assert_eq!(a.status, 507, "{}", a.text);
    assert_eq!(a.json()["error"], "disk_full");
    assert_eq!(daemon.get("/api/v1/health").status, 200);
}

#[test]
fn a_run_longer_than_its_profile_allows_is_a_422() {
    let dir = tempfile::tempdir().expect("temp dir");
    let daemon = Daemon::start(dir.path(), &["--emulate"]);
    let a = daemon.post(
        "/api/v1/runs",
        &sine_run("multi-pma-4", 20.0, 1.0, 86_400.0).to_string(),
    );
    assert_eq!(a.status, 422, "{}", a.text);
    assert_eq!(a.json()["field"], "trajectory.duration_s");
    assert!(a.text.contains("max_run_duration_s"), "{}", a.text);
}
