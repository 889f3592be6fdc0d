//! Benchmark of the processor-in-the-loop bench, printing its figures:
//!
//! 1. Speed: multi-pma-4, θd = 20 sin t, 12 s (12 000 samples) — POST over
//!    HTTP until the daemon reports it completed, the compiled Cortex-M3
//!    firmware under QEMU with `ankle-emulator plant --speed max` — against
//!    the offline `simulate` of the same case in-process (the control core on
//!    x86); medians of several repetitions and their ratio, in one run.
//! 2. The firmware's cost on the Cortex-M3: instructions per control step
//!    (median / p99 / max, from SysTick under `-icount shift=0`) for the
//!    paper law and the model-based law, in the control periods and in the
//!    recruitment periods, as the plant reports them at the end of each run.
//!
//! Run: `bash scripts/cross-build.sh && cargo build --workspace --bins &&
//! cargo run -p ankle-e2e --bin pil-bench`.

use std::time::{Duration, Instant};

use ankle_e2e::{Daemon, PilBench, profile_path};
use ankle_emulator::offline::{SimulateRequest, simulate};
use ankle_profile::{BenchProfile, TrajectorySpec};
use serde_json::{Value, json};

const REPEATS: usize = 3;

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

fn run(daemon: &Daemon, controller: &str) -> f64 {
    let body = json!({
        "profile": "multi-pma-4",
        "trajectory": {"kind": "sine", "amplitude_deg": 20.0, "omega_rad_s": 1.0, "duration_s": 12.0},
        "controller": controller,
    });
    let t0 = Instant::now();
    let id = daemon.submit(&body);
    loop {
        let run = daemon.run(id);
        if run["state"] != "queued" && run["state"] != "running" {
            assert_eq!(run["state"], "completed", "{run}");
            assert_eq!(run["metrics"]["samples"], 12_000, "{run}");
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    t0.elapsed().as_secs_f64()
}

fn cost_line(label: &str, e: &Value) {
    let c = &e["instructions_per_step"];
    let part = |k: &str| {
        format!(
            "{:>6} / {:>6} / {:>6} ({} periods)",
            c[k]["median"], c[k]["p99"], c[k]["max"], c[k]["periods"]
        )
    };
    println!("  {label:<12} control periods     {}", part("control"));
    println!("  {label:<12} recruitment periods {}", part("recruitment"));
}

fn main() {
    let dir = tempfile::tempdir().expect("temp dir");
    let link = dir.path().join("pil.pty");
    let bench = PilBench::start(&link, &["--speed", "max"]);
    let daemon = Daemon::start(
        &dir.path().join("data"),
        &["--serial", &link.display().to_string()],
    );
    daemon.wait_connected(Duration::from_secs(30));

    let offline = offline_seconds();
    let pil = median((0..REPEATS).map(|_| run(&daemon, "paper")).collect());
    run(&daemon, "model");
    println!("PIL benchmark (multi-pma-4, 20 sin t, 12 s = 12 000 samples, medians of {REPEATS})");
    println!("  simulate (x86, in-process)        {offline:.3} s");
    println!("  PIL (daemon + QEMU Cortex-M3)     {pil:.3} s");
    println!("  ratio PIL / simulate              {:.1}", pil / offline);
    println!(
        "  PIL speed                         {:.2} × real time",
        12.0 / pil
    );
    let finished = bench.events("run_finished");
    println!("Instructions per control step on the Cortex-M3 (median / p99 / max):");
    if let Some(paper) = finished.iter().rev().nth(1) {
        cost_line("paper law", paper);
    }
    if let Some(model) = finished.last() {
        cost_line("model law", model);
    }
    println!("  budget: STM32F103 at 72 MHz, 1 ms period = 72 000 cycles");
}
