//! The paper's cases over the whole pipeline (HTTP → daemon → PTY →
//! `ankle-emulator serve --speed max`) give exactly the metrics of the
//! offline `ankle-emulator simulate` of the same profile, trajectory, load
//! and seed: same sample count, RMSE equal to 1e-9, same error range — no
//! sample lost or reordered on the way — and the same samples: the bench
//! run's CSV (`GET /runs/{id}/samples`) and `simulate --csv` of the case have
//! one shape (`ankle_analysis::SampleRow`), the same `# run:` inputs, and
//! differ only in the columns [`MUST_DIFFER`] names. Each run's twin
//! (docs/model.md §5: the run replayed on the model by the daemon) agrees
//! exactly on this plain virtual bench: angle RMSE 0, same valve mask and
//! recruitment on every sample.

use std::collections::BTreeSet;
use std::time::Duration;

use ankle_e2e::paper_cases::cases_of;
use ankle_e2e::{Daemon, csv_lines, csv_rows, profile_path};

/// The columns in which a bench run's samples CSV and `simulate --csv` of
/// the same case must differ, and why:
/// * `host_rx_us`: when the daemon received the sample (offline: empty);
/// * `mcu_time_us`: the bench's MCU clock has run since the emulator
///   started (offline: it starts with the run);
/// * `sample_seq`: the bench's MCU numbers every telemetry sample it has
///   sent since the handshake (SPEC: telemetry flows before `Configure`
///   too), offline numbering starts with the run — the two differ by one
///   constant offset, which [`check_profile`] checks;
/// * `tendon_force_{a,b}_n`, `max_force_{a,b}_n`: the plant's truth, which
///   only an offline run knows (the bench: empty).
const MUST_DIFFER: [&str; 7] = [
    "host_rx_us",
    "mcu_time_us",
    "sample_seq",
    "tendon_force_a_n",
    "tendon_force_b_n",
    "max_force_a_n",
    "max_force_b_n",
];

/// The `# run: {json}` line of a samples CSV, parsed.
fn run_line(csv: &str) -> serde_json::Value {
    let line = csv
        .lines()
        .find_map(|l| l.strip_prefix("# run: "))
        .unwrap_or_else(|| panic!("no run line in {}", &csv[..csv.len().min(300)]));
    serde_json::from_str(line).expect("run line JSON")
}

/// The columns whose values differ in any row of two samples CSVs with the
/// same header and the same number of rows.
fn differing_columns(bench: &str, offline: &str) -> BTreeSet<String> {
    let (mut a, mut b) = (csv_lines(bench), csv_lines(offline));
    let header = a.next().expect("bench header");
    assert_eq!(Some(header), b.next(), "one header for both");
    let names: Vec<&str> = header.split(',').collect();
    let (rows_a, rows_b): (Vec<&str>, Vec<&str>) = (a.collect(), b.collect());
    assert_eq!(rows_a.len(), rows_b.len(), "rows");
    let mut differ = BTreeSet::new();
    for (ra, rb) in rows_a.iter().zip(&rows_b) {
        for ((name, va), vb) in names.iter().zip(ra.split(',')).zip(rb.split(',')) {
            if va != vb {
                differ.insert((*name).to_owned());
            }
        }
    }
    differ
}

/// The values of one integer column of a samples CSV.
fn column(csv: &str, name: &str) -> Vec<u64> {
    let mut lines = csv_lines(csv);
    let header = lines.next().expect("header");
    let index = header
        .split(',')
        .position(|c| c == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    lines
        .map(|row| {
            row.split(',')
                .nth(index)
                .and_then(|v| v.parse().ok())
                .unwrap_or_else(|| panic!("{name} in {row}"))
        })
        .collect()
}

/// Run `id`'s twin, once the daemon has replayed it: exactly the bench's
/// samples (the plain virtual bench is the model), compared on every one.
fn check_twin(daemon: &Daemon, id: i64, run: &serde_json::Value, label: String) {
    let twin = daemon.wait_twin(id, Duration::from_secs(120));
    assert_eq!(twin["state"], "done", "{label}: twin {twin}");
    assert_eq!(twin["params_version"], 0, "{label}: twin {twin}");
    let samples = run["metrics"]["samples"].as_u64().expect("samples");
    assert_eq!(
        twin["samples_compared"].as_u64(),
        Some(samples),
        "{label}: every sample compared: {twin}"
    );
    for (field, exact) in [
        ("angle_rmse_deg", 0.0),
        ("angle_max_abs_deg", 0.0),
        ("valve_agreement", 1.0),
        ("recruitment_agreement", 1.0),
    ] {
        assert_eq!(
            twin[field].as_f64(),
            Some(exact),
            "{label}: twin {field}: {twin}"
        );
    }
    for side in ["a", "b"] {
        assert_eq!(
            twin["pressure_rmse_kpa"][side].as_f64(),
            Some(0.0),
            "{label}: twin pressure {side}: {twin}"
        );
    }
}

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
        check_twin(&daemon, id, &run, case.label());
        let offline_csv = dir.path().join(format!("simulate-{id}.csv"));
        let offline = case.simulate_to(seed, Some(&offline_csv));
        case.assert_matches("virtual bench", &run, &offline, 1e-9);
        let csv = daemon.samples_csv(id);
        assert_eq!(
            csv_rows(&csv) as u64,
            run["metrics"]["samples"].as_u64().unwrap_or(0),
            "one CSV row per sample"
        );
        let offline_text = std::fs::read_to_string(&offline_csv).expect("simulate's CSV");
        assert_eq!(
            run_line(&csv),
            run_line(&offline_text),
            "{}: run inputs",
            case.label()
        );
        let differ = differing_columns(&csv, &offline_text);
        let allowed: BTreeSet<String> = MUST_DIFFER.iter().map(|c| (*c).to_owned()).collect();
        assert!(
            differ.is_subset(&allowed),
            "{}: columns that must be equal differ: {:?}",
            case.label(),
            differ.difference(&allowed).collect::<Vec<_>>()
        );
        let (bench_seq, offline_seq) = (
            column(&csv, "sample_seq"),
            column(&offline_text, "sample_seq"),
        );
        let offset = bench_seq[0].wrapping_sub(offline_seq[0]);
        assert!(
            bench_seq
                .iter()
                .zip(&offline_seq)
                .all(|(b, o)| b.wrapping_sub(*o) == offset),
            "{}: sample_seq differs by one constant offset",
            case.label()
        );
        for must in ["host_rx_us", "tendon_force_a_n", "max_force_a_n"] {
            assert!(
                differ.contains(must),
                "{}: {must} is the same",
                case.label()
            );
        }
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
