//! Speed of the twin (docs/model.md §5): the closed-loop twin replay of a
//! 12 s run (Multi-PMA N = 4, 20 sin t, experiment gains; goal ≤ 50 ms,
//! median of 9, with its ratio to the run's 12 s), the open-loop replay of
//! the same run, and a calibration of 4 parameters (force scale, dead
//! time, C_d, damping) from three 12 s runs of a perturbed plant (goal
//! ≤ 60 s on one core), with its replay count and the fitted values.
//!
//! Run: `cargo bench -p ankle-emulator --bench twin_speed`.

use std::path::Path;
use std::time::Instant;

use ankle_emulator::offline::calibrate::{
    CalibrationRequest, Recording, calibrate, parse_fit_param,
};
use ankle_emulator::offline::replay::replay_open_loop;
use ankle_emulator::offline::twin::twin;
use ankle_emulator::offline::{SimulateRequest, plant_params, simulate};
use ankle_profile::{BenchProfile, GainSet, TrajectorySpec};

const RUN_S: f64 = 12.0;
const RUNS: usize = 9;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../bench-configs");
    let profile = BenchProfile::load(dir.join("multi-pma-4.toml")).expect("profile");
    let record = |plant, trajectory: &str| {
        let mut req = SimulateRequest::new(
            &profile,
            TrajectorySpec::parse(trajectory).expect("trajectory"),
            RUN_S,
            GainSet::Experiment,
            1,
        );
        req.plant = plant;
        let mut samples = Vec::new();
        simulate(&req, |t| samples.push(*t)).expect("simulate");
        samples
    };
    let bench = record(None, "sine:20:1");
    let req = SimulateRequest::new(
        &profile,
        TrajectorySpec::parse("sine:20:1").expect("trajectory"),
        RUN_S,
        GainSet::Experiment,
        1,
    );
    let times: Vec<f64> = (0..RUNS)
        .map(|_| {
            let t0 = Instant::now();
            let outcome = twin(&req, &bench).expect("twin");
            assert_eq!(outcome.comparison.angle_rmse_deg, 0.0);
            t0.elapsed().as_secs_f64()
        })
        .collect();
    let t = median(times);
    println!(
        "twin replay (closed loop) of a {RUN_S} s run: {:.1} ms median of {RUNS} ({:.0}× real time; goal ≤ 50 ms)",
        t * 1e3,
        RUN_S / t
    );
    let params = plant_params(&profile);
    let times: Vec<f64> = (0..RUNS)
        .map(|_| {
            let t0 = Instant::now();
            replay_open_loop(&params, &bench, 1000).expect("replay");
            t0.elapsed().as_secs_f64()
        })
        .collect();
    println!(
        "open-loop replay of a {RUN_S} s run: {:.1} ms median of {RUNS}",
        median(times) * 1e3
    );

    let mut truth = params;
    truth.pma_force_scale = 0.9;
    truth.valve.dead_time_ms = 8.0;
    truth.valve.discharge_coefficient = 0.55;
    truth.ankle.damping_nms_per_rad = 2.5;
    let runs: Vec<Recording> = ["sine:20:1", "sine:20:2", "step:0:15:0.5"]
        .iter()
        .map(|t| Recording {
            name: (*t).to_owned(),
            samples: record(Some(truth), t),
            control_period_us: 1000,
        })
        .collect();
    let fit = CalibrationRequest {
        base: params,
        runs: &runs,
        held_out: &[],
        params: [
            "pma.force_scale",
            "valve.dead_time_ms",
            "valve.discharge_coefficient",
            "ankle.damping_nms_per_rad",
        ]
        .iter()
        .map(|k| parse_fit_param(k).expect("param"))
        .collect(),
        stride: 5,
        max_iters: 300,
    };
    let t0 = Instant::now();
    let report = calibrate(&fit, &|_| {}).expect("calibrate");
    let wall = t0.elapsed().as_secs_f64();
    println!(
        "calibration of 4 parameters from three {RUN_S} s runs: {wall:.1} s wall, {} replays, {} iterations (goal ≤ 60 s)",
        report.replays, report.iterations
    );
    for p in &report.params {
        println!(
            "  {:<28} {:>10.5} ± {:.2e} (initial {})",
            p.key,
            p.value,
            p.std_error.unwrap_or(f64::NAN),
            p.initial
        );
    }
    println!(
        "  residuals: angle RMSE {:.4}° → {:.4}°, pressure RMSE {:.3} → {:.3} kPa",
        report.before.angle_rmse_deg,
        report.after.angle_rmse_deg,
        report.before.pressure_rmse_kpa,
        report.after.pressure_rmse_kpa
    );
}
