//! Benchmarks of the link's robustness, printing figures:
//!
//! * `log-flood` — the fake MCU sends `Log` frames with every sample (1 and
//!   2 per sample: at and beyond what a 921 600-baud line carries) for a
//!   12 s run: the worst gap between two heartbeats the device received, the
//!   run's outcome, the daemon's RSS before and after.
//! * `soak [RUNS]` — RUNS (200) back-to-back runs at max speed on the
//!   emulated bench: the daemon's threads, open fds and RSS after each run,
//!   with the least-squares slope per run over the second half (after the
//!   allocator's warm-up).
//! * `realtime [RUNS [WATCHDOG_MS]]` — RUNS (10) 12 s runs of the emulator at realtime,
//!   paced like a 921 600-baud UART (over the realtime emulated bench's
//!   loopback TCP link; the link's scheduling is printed), while the other core is kept busy
//!   (`stress-ng --cpu 1` when installed, else a spinning thread of this
//!   benchmark): samples lost per run by the daemon's sequence accounting.
//!
//! Run: `cargo build --workspace --bins && cargo run -p ankle-e2e --bin link-bench -- MODE`
//! (no MODE: all three).

use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use ankle_e2e::fake_mcu::{FakeBench, Script};
use ankle_e2e::{Daemon, sine_run};

/// `/proc` figures of a process.
#[derive(Debug, Clone, Copy)]
struct Usage {
    threads: u64,
    fds: u64,
    rss_kb: u64,
}

fn usage(pid: u32) -> Usage {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
    let field = |name: &str| {
        status
            .lines()
            .find(|l| l.starts_with(name))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|v| v.parse().ok())
            .unwrap_or(0)
    };
    let fds = std::fs::read_dir(format!("/proc/{pid}/fd")).map_or(0, |d| d.count() as u64);
    Usage {
        threads: field("Threads:"),
        fds,
        rss_kb: field("VmRSS:"),
    }
}

/// Least-squares slope of `ys` over their index.
fn slope(ys: &[f64]) -> f64 {
    let n = ys.len() as f64;
    if ys.len() < 2 {
        return 0.0;
    }
    let mx = (n - 1.0) / 2.0;
    let my = ys.iter().sum::<f64>() / n;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (i, y) in ys.iter().enumerate() {
        let dx = i as f64 - mx;
        sxy += dx * (y - my);
        sxx += dx * dx;
    }
    sxy / sxx
}

fn log_flood() {
    for logs_per_sample in [1, 2] {
        let b = FakeBench::start_with(
            Script {
                run_s: 12.0,
                logs_per_sample,
                ..Script::default()
            },
            &[],
        )
        .wait_connected();
        let (daemon, fake) = (&b.daemon, &b.fake);
        let pid = daemon.pid().expect("daemon pid");
        let before = usage(pid);
        let t0 = Instant::now();
        let id = daemon.submit(&sine_run("multi-pma-4", 10.0, 1.0, 12.0));
        let mut peak_rss = before.rss_kb;
        // Poll the cheap `/bench` (a run's record with 24 000 log lines is
        // big: fetching it every 100 ms would be the benchmark's own load).
        std::thread::sleep(Duration::from_millis(500));
        loop {
            let bench = daemon.get("/api/v1/bench").json();
            peak_rss = peak_rss.max(usage(pid).rss_kb);
            if bench["runs"]["current_run"].is_null()
                && bench["runs"]["queued"] == serde_json::json!([])
            {
                break;
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        let run = daemon.run(id);
        let gap = fake.observed().worst_heartbeat_gap(t0, Instant::now());
        let after = usage(pid);
        println!(
            "log-flood {logs_per_sample} Log/sample (~{} B/s of Log frames): run {} verdict {} samples {} \
             events {}; worst heartbeat gap {:.1} ms (period 10 ms); RSS {} → peak {} → {} kB",
            logs_per_sample * 1000 * 80,
            run["state"].as_str().unwrap_or("?"),
            run["verdict"].as_str().unwrap_or("?"),
            run["metrics"]["samples"],
            run["events"].as_array().map_or(0, Vec::len),
            gap.as_secs_f64() * 1e3,
            before.rss_kb,
            peak_rss,
            after.rss_kb,
        );
    }
}

fn soak(runs: usize) {
    let dir = tempfile::tempdir().expect("temp dir");
    let daemon = Daemon::start(dir.path(), &["--emulate", "--emulate-speed", "max"]);
    daemon.wait_connected(Duration::from_secs(15));
    let pid = daemon.pid().expect("daemon pid");
    let idle = usage(pid);
    let mut samples = Vec::new();
    let t0 = Instant::now();
    for i in 0..runs {
        let id = daemon.submit(&sine_run("multi-pma-4", 10.0, 1.0, 0.5));
        let run = daemon.wait_finished(id, Duration::from_secs(60));
        assert_eq!(run["state"], "completed", "run {i}: {run}");
        // Let the run's threads wind down before sampling.
        std::thread::sleep(Duration::from_millis(20));
        samples.push(usage(pid));
    }
    let half = &samples[samples.len() / 2..];
    let col = |f: fn(&Usage) -> u64| half.iter().map(|u| f(u) as f64).collect::<Vec<_>>();
    let last = samples.last().copied().unwrap_or(idle);
    println!(
        "soak {runs} runs of 0.5 s at max speed in {:.1} s: threads {} → {} (slope {:+.4}/run), \
         fds {} → {} (slope {:+.4}/run), RSS {} → {} kB (slope {:+.2} kB/run over runs {}..{})",
        t0.elapsed().as_secs_f64(),
        idle.threads,
        last.threads,
        slope(&col(|u| u.threads)),
        idle.fds,
        last.fds,
        slope(&col(|u| u.fds)),
        idle.rss_kb,
        last.rss_kb,
        slope(&col(|u| u.rss_kb)),
        runs / 2,
        runs,
    );
}

/// Load on the other core for as long as it lives.
struct Load {
    child: Option<Child>,
    stop: Arc<AtomicBool>,
    what: &'static str,
}

impl Load {
    fn start() -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        if let Ok(child) = Command::new("stress-ng")
            .args(["--cpu", "1", "--timeout", "3600"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
        {
            return Self {
                child: Some(child),
                stop,
                what: "stress-ng --cpu 1",
            };
        }
        let flag = stop.clone();
        std::thread::spawn(move || {
            let mut x = 0u64;
            while !flag.load(Ordering::Relaxed) {
                x = x.wrapping_mul(6364136223846793005).wrapping_add(1);
                std::hint::black_box(x);
            }
        });
        Self {
            child: None,
            stop,
            what: "a spinning thread",
        }
    }
}

impl Drop for Load {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(c) = &mut self.child {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

fn realtime(runs: usize, watchdog_ms: Option<&str>) {
    let load = Load::start();
    let dir = tempfile::tempdir().expect("temp dir");
    let mut args = vec![
        "--emulate",
        "--emulate-speed",
        "realtime",
        "--emulator-arg=--baud=921600",
    ];
    if let Some(ms) = watchdog_ms {
        args.extend(["--heartbeat-timeout-ms", ms]);
    }
    let daemon = Daemon::start(dir.path(), &args);
    daemon.wait_connected(Duration::from_secs(15));
    let bench = daemon.get("/api/v1/bench").json();
    println!(
        "realtime: link {}, the link thread scheduled {}",
        bench["link"]["target"], bench["link"]["scheduling"]
    );
    let mut lost = Vec::new();
    for i in 0..runs {
        let id = daemon.submit(&sine_run("multi-pma-4", 20.0, 1.0, 12.0));
        let run = daemon.wait_finished(id, Duration::from_secs(60));
        let host_gap_us =
            daemon.get("/api/v1/bench").json()["link"]["heartbeat_worst_gap_us"].clone();
        let m = &run["metrics"]["accounting"];
        let missing = m["missing_samples"].as_u64().unwrap_or(u64::MAX);
        println!(
            "realtime run {i}: {} {} samples {} missing {missing} (device counted {}; host's worst heartbeat gap so far {host_gap_us} µs){}",
            run["state"].as_str().unwrap_or("?"),
            run["verdict"].as_str().unwrap_or("?"),
            run["metrics"]["samples"],
            m["device_samples"],
            run["reason"]
                .as_str()
                .map(|r| format!(": {r}"))
                .unwrap_or_default(),
        );
        lost.push(missing);
    }
    println!(
        "realtime at 921600 baud under load ({}), MCU watchdog {} ms: {runs} runs of 12 s, samples lost per run {:?}, total {}",
        load.what,
        watchdog_ms.unwrap_or("90 (default)"),
        lost,
        lost.iter().sum::<u64>()
    );
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let n = |default: usize| args.get(1).and_then(|a| a.parse().ok()).unwrap_or(default);
    match args.first().map(String::as_str) {
        Some("log-flood") => log_flood(),
        Some("soak") => soak(n(200)),
        Some("realtime") => realtime(n(10), args.get(2).map(String::as_str)),
        _ => {
            log_flood();
            soak(200);
            realtime(10, None);
        }
    }
}
