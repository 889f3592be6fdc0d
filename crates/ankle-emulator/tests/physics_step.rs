//! The bench profiles' physics step (1 ms) against the 0.1 ms reference on
//! the paper's seven cases (docs/model.md §4, as `reproduce` runs them):
//! the angle RMSE moves by < 0.03° (the criterion for a step, docs/model.md §2.9) and
//! every stall interval by < 0.02 s. Measured when the step was chosen: the
//! seven cases agree to 2e-5° RMSE and identical stall intervals.

mod common;

use ankle_emulator::offline::{SimulateRequest, simulate};
use ankle_profile::{GainSet, TrajectorySpec};

const REFERENCE_STEP_S: f64 = 1.0e-4;
const RMSE_TOLERANCE_DEG: f64 = 0.03;
const STALL_TOLERANCE_S: f64 = 0.02;

/// (profile, gains, ω, duration): the simulation and experiment sections.
const PAPER_CASES: [(&str, GainSet, f64, f64); 7] = [
    ("s-pma", GainSet::Simulation, 1.0, 6.3),
    ("d-pma", GainSet::Simulation, 1.0, 6.3),
    ("multi-pma-4", GainSet::Simulation, 1.0, 6.3),
    ("multi-pma-2", GainSet::Experiment, 1.0, 12.0),
    ("multi-pma-2", GainSet::Experiment, 2.0, 12.0),
    ("multi-pma-4", GainSet::Experiment, 1.0, 12.0),
    ("multi-pma-4", GainSet::Experiment, 2.0, 12.0),
];

/// RMSE and stall intervals of one case at `step_s` (`None`: the profile's).
fn run(
    name: &str,
    gains: GainSet,
    omega: f64,
    duration_s: f64,
    step_s: Option<f64>,
) -> (f64, Vec<[f64; 2]>) {
    let mut profile = common::profile(name);
    if let Some(step_s) = step_s {
        profile.physics.step_s = step_s;
    }
    let trajectory = TrajectorySpec::parse(&format!("sine:20:{omega}")).expect("spec");
    let mut req = SimulateRequest::new(&profile, trajectory, duration_s, gains, 1);
    req.load_kg = Some(3.0);
    let outcome = simulate(&req, |_| {}).expect("simulation runs");
    let rmse = outcome.metrics.rmse_deg.expect("samples");
    (rmse, outcome.metrics.stall_intervals_s)
}

#[test]
fn the_profiles_physics_step_is_coarser_than_the_reference() {
    for (name, ..) in PAPER_CASES {
        let step_s = common::profile(name).physics.step_s;
        assert!(step_s > REFERENCE_STEP_S, "{name}: step {step_s} s");
    }
}

#[test]
fn the_profile_step_keeps_the_paper_cases_of_the_reference_step() {
    for (name, gains, omega, duration_s) in PAPER_CASES {
        let (rmse, stalls) = run(name, gains, omega, duration_s, None);
        let (rmse_ref, stalls_ref) = run(name, gains, omega, duration_s, Some(REFERENCE_STEP_S));
        let case = format!("{name} {gains:?} ω = {omega}");
        assert!(
            (rmse - rmse_ref).abs() < RMSE_TOLERANCE_DEG,
            "{case}: RMSE {rmse}° vs {rmse_ref}° at 0.1 ms"
        );
        assert_eq!(
            stalls.len(),
            stalls_ref.len(),
            "{case}: {stalls:?} vs {stalls_ref:?}"
        );
        for (s, r) in stalls.iter().zip(&stalls_ref) {
            assert!(
                (s[0] - r[0]).abs() < STALL_TOLERANCE_S && (s[1] - r[1]).abs() < STALL_TOLERANCE_S,
                "{case}: stall {s:?} vs {r:?} at 0.1 ms"
            );
        }
    }
}
