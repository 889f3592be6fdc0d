//! The paper's cases over the whole pipeline (HTTP → daemon → PTY →
//! `ankle-emulator serve --speed max`) give exactly the metrics of the
//! offline `ankle-emulator simulate` of the same profile, trajectory, load
//! and seed: same sample count, RMSE equal to 1e-9, same error range — no
//! sample lost or reordered on the way.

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
