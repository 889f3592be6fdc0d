//! Speed of the offline closed loop: `simulate` of a long run (Multi-PMA
//! N = 4, 20 sin t, 3 kg, experiment gains, 600 s of bench time), reported
//! as simulated seconds per wall-clock second on one core (target ≥ 1000×).
//! Prints the median of 9 runs and each run's figure, at the profiles'
//! physics step (1 ms; its accuracy against 0.1 ms is held by
//! `tests/physics_step.rs`) and, for comparison, at 0.5 ms and at the
//! 0.1 ms reference step.
//!
//! Run: `cargo bench -p ankle-emulator --bench simulate_speed`.

use std::path::Path;
use std::time::Instant;

use ankle_emulator::offline::{SimulateRequest, simulate};
use ankle_profile::{BenchProfile, GainSet, TrajectorySpec};

const SIMULATED_S: f64 = 600.0;
const RUNS: usize = 9;

fn main() {
    // `cargo bench` passes `--bench`; nothing else to parse.
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../bench-configs");
    for (profile_name, step_s) in [
        ("multi-pma-4", None),
        ("s-pma", None),
        ("multi-pma-4", Some(5e-4)),
        ("multi-pma-4", Some(1e-4)),
    ] {
        let mut profile =
            BenchProfile::load(dir.join(format!("{profile_name}.toml"))).expect("profile");
        if let Some(step_s) = step_s {
            profile.physics.step_s = step_s;
        }
        let trajectory = TrajectorySpec::parse("sine:20:1").expect("trajectory");
        let mut ratios = Vec::new();
        for _ in 0..RUNS {
            let req =
                SimulateRequest::new(&profile, trajectory, SIMULATED_S, GainSet::Experiment, 1);
            let mut samples = 0u64;
            let t0 = Instant::now();
            let outcome = simulate(&req, |_| samples += 1).expect("simulate");
            let wall_s = t0.elapsed().as_secs_f64();
            assert_eq!(outcome.metrics.samples, samples);
            ratios.push(SIMULATED_S / wall_s);
        }
        let mut sorted = ratios.clone();
        sorted.sort_by(f64::total_cmp);
        let median = sorted[RUNS / 2];
        println!(
            "simulate {profile_name} sine:20:1 {SIMULATED_S} s, RK4 step {} ms: median {median:.0}× \
             real time (runs: {})",
            profile.physics.step_s * 1e3,
            ratios
                .iter()
                .map(|r| format!("{r:.0}×"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
}
