//! The rerun recording through the whole pipeline (HTTP → daemon → PTY →
//! `ankle-emulator serve`): a run at `--emulate-speed max` and one at
//! `realtime` each leave a `.rrd`, served at
//! `GET /api/v1/runs/{id}/recording.rrd`, that `rerun rrd verify` accepts and
//! whose rows match the run's sample count entity by entity, the run's twin
//! included (written into the file after the run, `ankle_rerun::twin`); with
//! `--rerun` a headless receiving viewer gets the same data (the twin
//! aside: it is made after the live stream has ended).

mod rerun_support;

use std::path::{Path, PathBuf};
use std::time::Duration;

use ankle_e2e::{Daemon, RELAXED_WATCHDOG, csv_rows, profile_path, sine_run};
use ankle_rerun::entities as ent;
use ankle_rerun::schematic::FrameDecimator;
use rerun_support::{
    LiveReceiver, Rows, assert_same_data, rows, timelines, verify, verify_without_footer,
    without_entities,
};

/// Schematic rate of the daemon's recorder (`RecorderConfig` default).
const SCHEMATIC_HZ: f64 = 30.0;

fn start_daemon(dir: &Path, speed: &str, extra: &[&str]) -> Daemon {
    let emulator_profile = format!(
        "--emulator-arg=--profile={}",
        profile_path("multi-pma-4").display()
    );
    let mut args = vec!["--emulate", "--emulate-speed", speed, &emulator_profile];
    args.extend_from_slice(extra);
    let daemon = Daemon::start(dir, &args);
    daemon.wait_connected(Duration::from_secs(20));
    daemon
}

/// Runs 20 sin t for `duration_s`; returns (run id, samples, MCU times of the samples).
fn completed_run(daemon: &Daemon, duration_s: f64) -> (i64, u64, Vec<u64>) {
    let id = daemon.submit(&sine_run("multi-pma-4", 20.0, 1.0, duration_s));
    let run = daemon.wait_finished(id, Duration::from_secs(60 + 3 * duration_s as u64));
    assert_eq!(run["state"], "completed", "{run}");
    let samples = run["metrics"]["samples"].as_u64().expect("metrics.samples");
    let csv = daemon.samples_csv(id);
    assert_eq!(csv_rows(&csv) as u64, samples);
    // The twin rewrites the recording before it is `done`: from then on the
    // file is final.
    let twin = daemon.wait_twin(id, Duration::from_secs(120));
    assert_eq!(twin["state"], "done", "{twin}");
    (id, samples, mcu_times(&csv))
}

fn mcu_times(csv: &str) -> Vec<u64> {
    let mut lines = ankle_e2e::csv_lines(csv);
    let header = lines.next().expect("CSV header");
    let col = header
        .split(',')
        .position(|h| h == "mcu_time_us")
        .expect("mcu_time_us column");
    lines
        .map(|l| {
            l.split(',')
                .nth(col)
                .and_then(|v| v.parse().ok())
                .expect("mcu_time_us")
        })
        .collect()
}

/// `GET /api/v1/runs/{id}/recording.rrd`, saved to `dir`; must equal the file
/// the recorder wrote under the data dir.
fn download_recording(daemon: &Daemon, id: i64, dir: &Path) -> PathBuf {
    let url = format!("{}/api/v1/runs/{id}/recording.rrd", daemon.url);
    let response = reqwest::blocking::get(&url).expect("GET recording.rrd");
    assert_eq!(response.status().as_u16(), 200, "GET {url}");
    let bytes = response.bytes().expect("recording body");
    // Kept as one zstd stream, served decompressed: the `.rrd` itself.
    let kept = daemon.data_dir.join(format!("runs/{id}.rrd.zst"));
    let on_disk = std::fs::read(rerun_support::plain_rrd(&kept)).expect("rrd");
    assert!(
        bytes[..] == on_disk[..],
        "served recording differs from the file"
    );
    let path = dir.join(format!("downloaded-{id}.rrd"));
    std::fs::write(&path, &bytes).expect("save recording");
    path
}

/// Entity by entity: one row per sample for the telemetry series, one per
/// 30 Hz frame of bench time for the schematic; events and link reports present.
fn assert_rows_match_run(rows: &Rows, samples: u64, times: &[u64], expect_link: bool) {
    assert!(samples > 0);
    for entity in ent::per_sample_entities(4) {
        assert_eq!(
            rows.get(&entity, "Scalars:scalars"),
            samples,
            "rows of {entity}"
        );
    }
    let mut decimator = FrameDecimator::new(SCHEMATIC_HZ);
    let frames = times.iter().filter(|&&t| decimator.take(t)).count() as u64;
    for entity in [
        ent::SCHEMATIC_FOOT,
        ent::SCHEMATIC_FOOT_DESIRED,
        ent::SCHEMATIC_PMAS,
    ] {
        assert_eq!(
            rows.get(entity, "LineStrips2D:strips"),
            frames,
            "rows of {entity}"
        );
    }
    assert!(
        rows.get(ent::EVENTS, "TextLog:text") >= 2,
        "run start and end events"
    );
    let reports = rows.get(&ent::link("frames_ok"), "Scalars:scalars");
    for counter in [
        "bytes",
        "frames_bad",
        "crc_errors",
        "seq_gaps",
        "frames_missing",
    ] {
        assert_eq!(
            rows.get(&ent::link(counter), "Scalars:scalars"),
            reports,
            "link/{counter}"
        );
    }
    if expect_link {
        assert!(reports > 0, "no link-health reports");
    }
}

fn check_recorded_run(speed: &str, duration_s: f64) {
    let dir = tempfile::tempdir().expect("tempdir");
    // Realtime: not a test of the watchdog (see RELAXED_WATCHDOG).
    let extra: &[&str] = if speed == "realtime" {
        &RELAXED_WATCHDOG
    } else {
        &[]
    };
    let daemon = start_daemon(&dir.path().join("data"), speed, extra);
    let (id, samples, times) = completed_run(&daemon, duration_s);
    let path = download_recording(&daemon, id, dir.path());
    verify(&path);
    let t = timelines(&path);
    assert!(
        t.contains(ent::BENCH_TIME) && t.contains(ent::HOST_TIME),
        "{t:?}"
    );
    let rows = rows(&path);
    assert_rows_match_run(&rows, samples, &times, speed == "realtime");
    // The twin beside the bench: on the plain virtual bench it compares
    // every sample, one row each.
    for entity in ankle_rerun::twin::twin_entities() {
        assert_eq!(
            rows.get(&entity, "Scalars:scalars"),
            samples,
            "rows of {entity}"
        );
    }
}

#[test]
fn run_at_max_speed_leaves_a_verified_recording_with_every_sample() {
    check_recorded_run("max", 6.0);
}

#[test]
fn run_in_realtime_leaves_a_verified_recording_with_every_sample() {
    check_recorded_run("realtime", 3.0);
}

#[test]
fn daemon_with_rerun_flag_streams_the_same_data_to_a_live_viewer() {
    let dir = tempfile::tempdir().expect("tempdir");
    let receiver = LiveReceiver::start(dir.path().join("live.rrd"));
    let url = receiver.url();
    let daemon = start_daemon(&dir.path().join("data"), "max", &["--rerun", &url]);
    let (id, samples, times) = completed_run(&daemon, 4.0);
    let file = download_recording(&daemon, id, dir.path());
    let events = rows(&file).get(ent::EVENTS, "TextLog:text");
    // The viewer writes asynchronously; the last message is the last event.
    let seen = receiver.wait_for_rows(ent::EVENTS, "TextLog:text", events, Duration::from_secs(30));
    assert_eq!(seen, events, "events the viewer wrote");
    let live = receiver.stop();
    verify_without_footer(&live);
    verify(&file);
    assert_rows_match_run(&rows(&live), samples, &times, false);
    let bench_only = dir.path().join("bench-only.rrd");
    without_entities(&file, &ankle_rerun::twin::twin_entities(), &bench_only);
    assert_same_data(&bench_only, &live);
}

fn threads_of(daemon: &Daemon) -> usize {
    let pid = daemon.pid().expect("daemon pid");
    std::fs::read_dir(format!("/proc/{pid}/task")).map_or(0, |d| d.count())
}

/// Every run's recording threads are joined at its end: after the first
/// run (which may start the process's one-time ones) the thread count
/// comes back to where it was — give or take one tokio worker that `block_in_place`
/// may have replaced and not yet retired (a leak of the old kind was 2 per
/// run: 8 here).
#[test]
fn runs_leave_no_threads_behind() {
    let dir = tempfile::tempdir().expect("tempdir");
    let daemon = start_daemon(&dir.path().join("data"), "max", &[]);
    let _ = completed_run(&daemon, 0.3);
    let after_first = threads_of(&daemon);
    for _ in 0..4 {
        let _ = completed_run(&daemon, 0.3);
    }
    // Idle threads of tokio's blocking pool (the twin's file work) retire
    // after its 10 s keep-alive: a leaked thread never does. So the count
    // may settle for up to 15 s (a loaded machine runs more of them at once).
    let settle_until = std::time::Instant::now() + Duration::from_secs(15);
    let mut now = threads_of(&daemon);
    while now > after_first + 1 && std::time::Instant::now() < settle_until {
        std::thread::sleep(Duration::from_millis(250));
        now = threads_of(&daemon);
    }
    assert!(
        now <= after_first + 1,
        "threads grew over 4 runs: {after_first} → {now}"
    );
}
