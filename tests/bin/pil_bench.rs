//! Benchmark of the processor-in-the-loop bench, printing its figures:
//!
//! 1. Speed: multi-pma-4, θd = 20 sin t, 12 s (12 000 samples) — POST over
//!    HTTP until the daemon reports it completed, the compiled Cortex-M3
//!    firmware under QEMU (`ankle-daemon --emulate-pil --emulate-speed max`,
//!    which starts `ankle-emulator plant` on loopback TCP) — against the
//!    offline `simulate` of the same case in-process (the control core on
//!    x86); medians of several repetitions and their ratio, in one run.
//! 2. The firmware's cost on the Cortex-M3: instructions per control step
//!    (median / p99 / max, from SysTick under `-icount shift=0`) for the
//!    paper law and the model-based law, in the control periods and in the
//!    recruitment periods, from the firmware's end-of-run `Log` filed with
//!    each run (`step instructions ctl m/p99/max rec m/p99/max`), for every
//!    profile.
//!
//! Run: `bash scripts/cross-build.sh && cargo build --workspace --bins &&
//! cargo run -p ankle-e2e --bin pil-bench`.

use std::time::{Duration, Instant};

use ankle_e2e::{Daemon, pil_firmware, profile_path};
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

/// One 12 s run of `controller` on `profile`: its wall time and the run as
/// `GET /runs/{id}` shows it.
fn run(daemon: &Daemon, profile: &str, controller: &str) -> (f64, Value) {
    let body = json!({
        "profile": profile,
        "trajectory": {"kind": "sine", "amplitude_deg": 20.0, "omega_rad_s": 1.0, "duration_s": 12.0},
        "controller": controller,
    });
    let t0 = Instant::now();
    let id = daemon.submit(&body);
    loop {
        let run = daemon.run(id);
        if run["state"] != "queued" && run["state"] != "running" {
            let elapsed = t0.elapsed().as_secs_f64();
            assert_eq!(run["state"], "completed", "{run}");
            assert_eq!(run["metrics"]["samples"], 12_000, "{run}");
            return (elapsed, run);
        }
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// The firmware's end-of-run line, `ctl m/p99/max rec m/p99/max`.
fn cost_of(run: &Value) -> String {
    run["events"]
        .as_array()
        .and_then(|events| {
            events.iter().find_map(|e| {
                e["text"]
                    .as_str()
                    .and_then(|t| t.strip_prefix("Info: step instructions "))
            })
        })
        .unwrap_or("(no step instructions logged)")
        .to_owned()
}

fn daemon_for(dir: &std::path::Path, profile: &str) -> Daemon {
    let firmware = pil_firmware().display().to_string();
    let plant_profile = format!(
        "--emulator-arg=--profile={}",
        profile_path(profile).display()
    );
    let daemon = Daemon::start(
        dir,
        &[
            "--emulate-pil",
            "--pil-firmware",
            &firmware,
            "--emulate-speed",
            "max",
            &plant_profile,
        ],
    );
    daemon.wait_connected(Duration::from_secs(30));
    daemon
}

fn main() {
    let dir = tempfile::tempdir().expect("temp dir");
    let daemon = daemon_for(&dir.path().join("multi-pma-4"), "multi-pma-4");
    let offline = offline_seconds();
    let mut costs = Vec::new();
    let mut times = Vec::new();
    for _ in 0..REPEATS {
        let (t, run) = run(&daemon, "multi-pma-4", "paper");
        times.push(t);
        costs.push(("multi-pma-4", "paper", cost_of(&run)));
    }
    let pil = median(times);
    let (_, run_model) = run(&daemon, "multi-pma-4", "model");
    costs.push(("multi-pma-4", "model", cost_of(&run_model)));
    drop(daemon);
    for profile in ["s-pma", "d-pma", "multi-pma-2"] {
        let daemon = daemon_for(&dir.path().join(profile), profile);
        for controller in ["paper", "model"] {
            let (_, r) = run(&daemon, profile, controller);
            costs.push((profile, controller, cost_of(&r)));
        }
    }
    println!("PIL benchmark (multi-pma-4, 20 sin t, 12 s = 12 000 samples, medians of {REPEATS})");
    println!("  simulate (x86, in-process)        {offline:.3} s");
    println!("  PIL (daemon + QEMU Cortex-M3)     {pil:.3} s");
    println!("  ratio PIL / simulate              {:.1}", pil / offline);
    println!(
        "  PIL speed                         {:.2} × real time",
        12.0 / pil
    );
    println!(
        "Instructions per control step on the Cortex-M3, 20 sin t, 12 s (median / p99 / max):"
    );
    costs.dedup();
    for (profile, controller, cost) in &costs {
        println!("  {profile:<12} {controller:<6} {cost}");
    }
    println!("  target: ≤ 18 000 (p99 and max); STM32F103 at 72 MHz, 1 ms period = 72 000 cycles");
}
