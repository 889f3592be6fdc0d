//! Benchmarks of the whole pipeline (the pipeline's speed targets), printing figures:
//!
//! 1. An accelerated end-to-end run (multi-pma-4, θd = 20 sin t, 12 s, the
//!    profile's telemetry rate) — POST over HTTP until the daemon reports it
//!    completed, daemon and `ankle-emulator serve --speed max` as separate
//!    processes over a PTY — against the offline `simulate` of the same case
//!    in-process; median of several repetitions, the ratio, and the target
//!    `e2e ≤ 2 × simulate + 0.2 s`.
//! 2. In realtime mode, the telemetry interval at the host (receive time of
//!    consecutive samples, 1 kHz nominal): p50 and p99 of the interval and of
//!    its deviation from 1 ms, and the loss, over a bare PTY and over a PTY
//!    paced like a 921600-baud UART.
//!
//! Run: `cargo build --workspace --bins && cargo run -p ankle-e2e --bin pipeline-bench`
//! (the dev profile the tests use; `--release` builds all for release).

use std::time::{Duration, Instant};

use ankle_e2e::{Daemon, profile_path, sine_run};
use ankle_emulator::offline::{SimulateRequest, simulate};
use ankle_profile::{BenchProfile, TrajectorySpec};

const REPEATS: usize = 5;
const REALTIME_S: f64 = 10.0;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        return f64::NAN;
    }
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let rank = (p / 100.0 * (sorted.len() - 1) as f64).round() as usize;
    sorted[rank.min(sorted.len() - 1)]
}

fn offline_seconds() -> f64 {
    let profile = BenchProfile::load(profile_path("multi-pma-4")).expect("profile");
    let trajectory = TrajectorySpec::parse("sine:20:1").expect("spec");
    let req = SimulateRequest::new(&profile, trajectory, 12.0, profile.default_gain_set(), 1);
    let mut times = Vec::new();
    for _ in 0..REPEATS {
        let t0 = Instant::now();
        let outcome = simulate(&req, |_| {}).expect("simulate");
        times.push(t0.elapsed().as_secs_f64());
        assert_eq!(outcome.metrics.samples, 12_000);
    }
    median(times)
}

fn accelerated_seconds() -> f64 {
    let dir = tempfile::tempdir().expect("temp dir");
    let daemon = Daemon::start(dir.path(), &["--emulate", "--emulate-speed", "max"]);
    daemon.wait_connected(Duration::from_secs(15));
    let mut times = Vec::new();
    for _ in 0..REPEATS {
        let t0 = Instant::now();
        let id = daemon.submit(&sine_run("multi-pma-4", 20.0, 1.0, 12.0));
        loop {
            let run = daemon.run(id);
            if run["state"] != "queued" && run["state"] != "running" {
                assert_eq!(run["state"], "completed", "{run}");
                assert_eq!(run["metrics"]["samples"], 12_000, "{run}");
                break;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        times.push(t0.elapsed().as_secs_f64());
    }
    median(times)
}

struct Jitter {
    outcome: String,
    samples: u64,
    expected: u64,
    missing: u64,
    interval_p50_us: f64,
    interval_p99_us: f64,
    deviation_p50_us: f64,
    deviation_p99_us: f64,
}

fn realtime_jitter(extra: &[&str]) -> Jitter {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut args = vec!["--emulate", "--emulate-speed", "realtime"];
    args.extend_from_slice(extra);
    let daemon = Daemon::start(dir.path(), &args);
    daemon.wait_connected(Duration::from_secs(15));
    let id = daemon.submit(&sine_run("multi-pma-4", 20.0, 1.0, REALTIME_S));
    let run = daemon.wait_finished(id, Duration::from_secs(60));
    let csv = daemon.samples_csv(id);
    let mut lines = ankle_e2e::csv_lines(&csv);
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let col = header
        .iter()
        .position(|h| *h == "host_rx_us")
        .expect("host_rx_us column");
    let rx: Vec<f64> = lines
        .filter_map(|l| l.split(',').nth(col)?.parse::<f64>().ok())
        .collect();
    let mut intervals: Vec<f64> = rx.windows(2).map(|w| w[1] - w[0]).collect();
    let mut deviations: Vec<f64> = intervals.iter().map(|d| (d - 1000.0).abs()).collect();
    intervals.sort_by(f64::total_cmp);
    deviations.sort_by(f64::total_cmp);
    let m = &run["metrics"];
    Jitter {
        outcome: format!(
            "{}{}",
            run["state"].as_str().unwrap_or("?"),
            run["reason"]
                .as_str()
                .map(|r| format!(" ({r})"))
                .unwrap_or_default()
        ),
        samples: m["samples"].as_u64().unwrap_or(0),
        expected: m["mcu_reported_samples"].as_u64().unwrap_or(0),
        missing: m["sequence"]["missing_samples"].as_u64().unwrap_or(0),
        interval_p50_us: percentile(&intervals, 50.0),
        interval_p99_us: percentile(&intervals, 99.0),
        deviation_p50_us: percentile(&deviations, 50.0),
        deviation_p99_us: percentile(&deviations, 99.0),
    }
}

fn print_jitter(label: &str, j: &Jitter) {
    let lost = j.expected.saturating_sub(j.samples);
    let loss_pct = if j.expected > 0 {
        100.0 * lost as f64 / j.expected as f64
    } else {
        f64::NAN
    };
    println!(
        "realtime {label:<22} run {}, samples {:>6}/{:<6} lost {lost} ({loss_pct:.3} %, {} by sequence gaps)  \
         interval p50 {:.0} µs p99 {:.0} µs  |interval − 1 ms| p50 {:.0} µs p99 {:.0} µs",
        j.outcome,
        j.samples,
        j.expected,
        j.missing,
        j.interval_p50_us,
        j.interval_p99_us,
        j.deviation_p50_us,
        j.deviation_p99_us,
    );
}

fn main() {
    let offline = offline_seconds();
    let e2e = accelerated_seconds();
    let target = 2.0 * offline + 0.2;
    println!(
        "accelerated 12 s of 20 sin t (multi-pma-4, 1 kHz telemetry): e2e {e2e:.3} s, \
         offline simulate {offline:.3} s, ratio {:.2} (medians of {REPEATS}); \
         target e2e ≤ 2 × simulate + 0.2 s = {target:.3} s: {}",
        e2e / offline,
        if e2e <= target { "met" } else { "NOT met" }
    );
    print_jitter("over a PTY", &realtime_jitter(&[]));
    print_jitter(
        "at 921600 baud (8N1)",
        &realtime_jitter(&["--emulator-arg=--baud=921600"]),
    );
}
