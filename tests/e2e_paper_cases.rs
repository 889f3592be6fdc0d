//! The paper's cases over the whole pipeline (HTTP → daemon → PTY →
//! `ankle-emulator serve --speed max`) give exactly the metrics of the
//! offline `ankle-emulator simulate` of the same profile, trajectory, load
//! and seed: same sample count, RMSE equal to 1e-9, same error range — no
//! sample lost or reordered on the way. The twin check of each run
//! (docs/model.md §5.1) agrees exactly: angle RMSE 0, valve agreement 1.

use std::time::Duration;

use ankle_e2e::paper_cases::cases_of;
use ankle_e2e::{Daemon, csv_rows, profile_path};

fn check_profile(profile: &'static str, seed: u64) {
    let dir = tempfile::tempdir().expect("temp dir");
    let emulator_profile = format!(
        "--emulator-arg=--profile={}",
        profile_path(profile).display()
    );
    let daemon = Daemon::start(
        dir.path(),
        &["--emulate", "--emulate-speed", "max", &emulator_profile],
    );
    daemon.wait_connected(Duration::from_secs(15));
    for case in cases_of(profile) {
        let id = daemon.submit(&case.request(seed));
        let run = daemon.wait_finished(id, Duration::from_secs(120));
        case.assert_matches("virtual bench", &run, &case.simulate(seed), 1e-9);
        let csv = daemon.samples_csv(id);
        assert_eq!(
            csv_rows(&csv) as u64,
            run["metrics"]["samples"].as_u64().unwrap_or(0),
            "one CSV row per sample"
        );
        // The twin of a run on the plain virtual bench agrees exactly
        // (docs/model.md §5.1).
        let twin = daemon.wait_twin(id, Duration::from_secs(120));
        assert_eq!(twin["state"], "done", "{case:?}: {twin}");
        assert_eq!(twin["params_version"], 0, "{twin}");
        assert_eq!(twin["angle_rmse_deg"].as_f64(), Some(0.0), "{case:?}: {twin}");
        assert_eq!(twin["angle_max_abs_deg"].as_f64(), Some(0.0), "{twin}");
        assert_eq!(twin["valve_agreement"].as_f64(), Some(1.0), "{case:?}: {twin}");
        assert_eq!(twin["recruitment_agreement"].as_f64(), Some(1.0), "{twin}");
        assert_eq!(
            twin["samples_compared"],
            run["metrics"]["samples"],
            "every sample compared: {twin}"
        );
    }
}

#[test]
fn single_and_dual_pma_cases_match_simulate() {
    check_profile("s-pma", 1);
    check_profile("d-pma", 1);
}

#[test]
fn multi_pma_2_cases_match_simulate() {
    check_profile("multi-pma-2", 1);
}

#[test]
fn multi_pma_4_cases_match_simulate_with_another_seed() {
    check_profile("multi-pma-4", 7);
}
