//! Helpers shared by the closed-loop tests.
#![allow(dead_code)]

use std::path::PathBuf;

use ankle_emulator::offline::{SimulateRequest, SimulationOutcome, simulate};
use ankle_profile::{BenchProfile, GainSet, TrajectorySpec};

/// The repository's `bench-configs/`.
pub fn profiles_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../bench-configs")
}

/// A bench profile by file stem.
pub fn profile(name: &str) -> BenchProfile {
    BenchProfile::load(profiles_dir().join(format!("{name}.toml"))).expect("profile loads")
}

/// θd = 20 sin(ω t) on `profile` for `duration_s` with 3 kg, seed 1.
pub fn run_sine(
    name: &str,
    gains: GainSet,
    omega_rad_s: f64,
    duration_s: f64,
) -> SimulationOutcome {
    let p = profile(name);
    let trajectory = TrajectorySpec::parse(&format!("sine:20:{omega_rad_s}")).expect("spec");
    let mut req = SimulateRequest::new(&p, trajectory, duration_s, gains, 1);
    req.load_kg = Some(3.0);
    let outcome = simulate(&req, |_| {}).expect("simulation runs");
    assert_eq!(outcome.finish_reason, "TrajectoryDone", "{outcome:?}");
    outcome
}
