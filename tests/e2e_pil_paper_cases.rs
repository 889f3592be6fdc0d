//! The paper's cases on the processor-in-the-loop bench: HTTP → daemon →
//! PTY → the compiled Cortex-M3 firmware under QEMU (`ankle-daemon
//! --emulate-pil --emulate-speed max`) → plant link → `ankle-emulator
//! plant`. Each of the seven cases of `reproduce` gives the metrics of the
//! offline `ankle-emulator simulate` (the control core on x86) of the same
//! profile, trajectory, load and seed: the same sample count, angle RMSE,
//! error range and stall time within 1e-6°, the same recruitment
//! histogram, no sample lost — and, sample for sample, the same control
//! outputs (valve mask, PMAs recruited per side, PWM duties, flags) and
//! angles (desired, measured, error). The firmware files its instructions
//! per control step on the Cortex-M3 with the run (an end-of-run `Log`).
//!
//! Why the Cortex-M3 agrees with x86 to the bit: the plant sends the sensor
//! values as the `f32`s the core reads (the conversions happen once, in the
//! plant, as in the virtual bench); the core computes in IEEE-754 binary32
//! on both targets — SSE on x86-64, compiler-builtins' soft-float on the
//! Cortex-M3 (no FPU), both correctly rounded for + − × ÷ and √; rustc never
//! contracts `a * b + c` into a fused multiply-add (`mul_add` is not used);
//! and the transcendental functions come from the same `libm` crate on both
//! (the core is `no_std` on x86 too), so every operation rounds the same
//! way. The run's metrics are computed on the host from the telemetry, so
//! they are equal to the last bit as well; the 1e-6° tolerance is the
//! issue's.
//!
//! One daemon + one QEMU per profile, the cases in sequence (about 10 s
//! each at max speed). Needs the PIL firmware (`scripts/cross-build.sh`,
//! run by `scripts/test.sh`): a missing firmware fails, nothing is skipped.

use std::path::Path;
use std::time::{Duration, Instant};

use ankle_e2e::paper_cases::{PaperCase, cases_of};
use ankle_e2e::{Daemon, csv_rows, profile_path};
use serde_json::Value;

const SEED: u64 = 1;

/// The columns compared sample for sample (the daemon's CSV and
/// `simulate --csv` have the same columns: `ankle_analysis::SampleRow`).
const SAME_COLUMNS: [&str; 9] = [
    "valve_mask",
    "recruited_a",
    "recruited_b",
    "duty_a_permille",
    "duty_b_permille",
    "flags",
    "desired_deg",
    "angle_deg",
    "error_deg",
];

/// The values of the `names` columns of each row of a CSV text.
fn columns(csv: &str, names: [&str; 9]) -> Vec<[f64; 9]> {
    let mut lines = ankle_e2e::csv_lines(csv);
    let header: Vec<&str> = lines.next().expect("CSV header").split(',').collect();
    let index = names.map(|n| {
        header
            .iter()
            .position(|h| *h == n)
            .unwrap_or_else(|| panic!("no column {n} in {header:?}"))
    });
    lines
        .map(|l| {
            let fields: Vec<&str> = l.split(',').collect();
            index.map(|i| {
                fields[i]
                    .parse::<f64>()
                    .unwrap_or_else(|e| panic!("{}: {e} in {l}", header[i]))
            })
        })
        .collect()
}

/// The PIL run's telemetry (the daemon's CSV) equals `simulate`'s, sample
/// for sample: the control outputs (valves, recruitment, duties, flags) and
/// the angles.
fn assert_same_samples(case: &PaperCase, pil_csv: &str, offline_csv: &Path) {
    let pil = columns(pil_csv, SAME_COLUMNS);
    let offline_text = std::fs::read_to_string(offline_csv).expect("simulate's CSV");
    let offline = columns(&offline_text, SAME_COLUMNS);
    assert_eq!(pil.len(), offline.len(), "{}: rows", case.label());
    for (i, (p, o)) in pil.iter().zip(&offline).enumerate() {
        assert!(
            p == o,
            "{}: sample {i} differs: PIL {p:?} x86 {o:?} (columns {SAME_COLUMNS:?})",
            case.label()
        );
    }
}

/// Wait for run `id` to end; a run whose sample count stops growing for
/// [`NO_PROGRESS`] fails the test at once, with the evidence: the bench's
/// link counters and the plant's last events (pacing, `link_stats`).
fn wait_finished(daemon: &Daemon, id: i64) -> Value {
    let mut samples = None;
    let mut progressed = Instant::now();
    loop {
        let run = daemon.run(id);
        if !matches!(run["state"].as_str(), Some("queued" | "running")) {
            return run;
        }
        let now = run["progress"]["samples"].as_u64();
        if now != samples {
            samples = now;
            progressed = Instant::now();
        }
        if progressed.elapsed() > NO_PROGRESS {
            let plant: Vec<String> = daemon
                .stderr
                .snapshot()
                .into_iter()
                .filter(|l| l.contains("ankle_emulator") && !l.contains("\"firmware\""))
                .collect();
            panic!(
                "run {id} made no progress for {NO_PROGRESS:?} at {samples:?} samples\n\
                 bench: {}\nplant's last events:\n{}",
                daemon.get("/api/v1/bench").text,
                plant[plant.len().saturating_sub(30)..].join("\n")
            );
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// Longest a PIL run may go without a new sample.
const NO_PROGRESS: Duration = Duration::from_secs(20);

#[test]
fn the_seven_paper_cases_on_the_cortex_m3_equal_simulate() {
    let scratch = tempfile::tempdir().expect("temp dir");
    for profile in ["s-pma", "d-pma", "multi-pma-2", "multi-pma-4"] {
        let dir = tempfile::tempdir().expect("temp dir");
        let plant_profile = format!(
            "--emulator-arg=--profile={}",
            profile_path(profile).display()
        );
        let daemon = Daemon::start_pil_max_speed(dir.path(), &[&plant_profile]);
        let bench = daemon.wait_connected(Duration::from_secs(30));
        let text = bench.to_string();
        assert!(
            text.contains("\"ankle-pil\""),
            "the PIL firmware answers: {text}"
        );
        for case in cases_of(profile) {
            let id = daemon.submit(&case.request(SEED));
            let run = wait_finished(&daemon, id);
            let offline_csv = scratch.path().join(format!("{id}-{profile}.csv"));
            let offline = case.simulate_to(SEED, Some(&offline_csv));
            let worst = case.assert_matches("PIL", &run, &offline, 1e-6);
            let csv = daemon.samples_csv(id);
            assert_eq!(
                csv_rows(&csv) as u64,
                run["metrics"]["samples"].as_u64().unwrap_or(0),
                "one CSV row per sample"
            );
            assert_same_samples(case, &csv, &offline_csv);
            // The firmware's end-of-run `Log`: its instructions per step.
            let cost = run["events"]
                .as_array()
                .and_then(|events| {
                    events.iter().find_map(|e| {
                        e["text"]
                            .as_str()
                            .filter(|t| t.starts_with("Info: step instructions ctl "))
                    })
                })
                .unwrap_or_else(|| panic!("no instruction counts logged with the run: {run}"))
                .to_owned();
            eprintln!(
                "PIL {}: {} samples, RMSE {} °, largest metric difference to x86 {worst:e}; {cost}",
                case.label(),
                run["metrics"]["samples"],
                run["metrics"]["rmse_deg"]
            );
        }
    }
}
