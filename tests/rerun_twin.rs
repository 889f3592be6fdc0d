//! A run's twin written into its `.rrd` after the run (`ankle_rerun::twin`),
//! checked with the real rerun CLI: the rewritten file verifies (one stream,
//! one footer per store), holds one row per compared sample for every twin
//! entity, and without the twin's entities holds exactly the data it held
//! before; a second twin replaces the first.

mod rerun_support;

use ankle_emulator::offline::{SimulateRequest, simulate};
use ankle_profile::{BenchProfile, TrajectorySpec};
use ankle_rerun::twin::{TwinSample, add_twin, twin_entities};
use ankle_rerun::{RecorderConfig, RrdForm};
use rerun_support::{
    assert_different_data, assert_same_data, record_emulated_run, rows, verify, without_entities,
};

/// The run `record_emulated_run` recorded (same profile, trajectory, seed:
/// the same samples), as a twin whose angle is off by `offset_deg`.
fn twin_of_the_run(duration_s: f64, offset_deg: f64) -> Vec<TwinSample> {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../bench-configs/multi-pma-4.toml");
    let profile = BenchProfile::load(&path).expect("profile");
    let spec = TrajectorySpec::parse("sine:20:1").expect("spec");
    let req = SimulateRequest::new(&profile, spec, duration_s, profile.default_gain_set(), 1);
    let mut twin = Vec::new();
    simulate(&req, |t| {
        twin.push(TwinSample {
            bench_time_us: t.mcu_time_us,
            bench_angle_deg: t.angle_deg(),
            twin_angle_deg: t.angle_deg() + offset_deg,
            twin_pressure_a_kpa: f64::from(t.pressure_a_kpa),
            twin_pressure_b_kpa: f64::from(t.pressure_b_kpa),
        });
    })
    .expect("simulate");
    twin
}

#[test]
fn the_twin_is_written_beside_the_bench_and_nothing_else_changes() {
    twin_written_into(RrdForm::Zstd);
}

#[test]
fn the_twin_is_written_into_a_plain_rrd_too() {
    twin_written_into(RrdForm::Plain);
}

/// The twin written into a recording kept as `form` (the daemon keeps
/// `.rrd.zst`; a plain `.rrd` stays plain).
fn twin_written_into(form: RrdForm) {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut config = RecorderConfig::new(dir.path());
    config.rrd_form = form;
    let summary = record_emulated_run(&config, "twin-run-1", 2.0);
    assert!(
        summary.path.to_string_lossy().ends_with(form.extension()),
        "{}",
        summary.path.display()
    );
    let original = dir.path().join(format!("original.{}", form.extension()));
    std::fs::copy(&summary.path, &original).expect("copy");

    let twin = twin_of_the_run(2.0, 0.5);
    assert_eq!(
        twin.len() as u64,
        summary.samples,
        "one twin sample per sample"
    );
    let written = add_twin(&summary.path, &twin).expect("add the twin");
    assert_eq!(
        (written.rows, written.twin_chunks_replaced),
        (summary.samples, 0)
    );
    verify(&summary.path);
    let rows_after = rows(&summary.path);
    for entity in twin_entities() {
        assert_eq!(
            rows_after.get(&entity, "Scalars:scalars"),
            summary.samples,
            "rows of {entity}"
        );
    }
    let bench_only = dir.path().join("bench-only.rrd");
    without_entities(&summary.path, &twin_entities(), &bench_only);
    assert_same_data(&bench_only, &original);
    // … and the comparison sees a missing entity.
    let short = dir.path().join("short.rrd");
    without_entities(
        &bench_only,
        &[ankle_rerun::entities::EVENTS.to_owned()],
        &short,
    );
    assert_different_data(&short, &original);

    // A second twin of the same run replaces the first.
    let again = add_twin(&summary.path, &twin_of_the_run(2.0, -0.5)).expect("again");
    assert_eq!(again.twin_chunks_replaced, twin_entities().len() as u64);
    verify(&summary.path);
    let rows_again = rows(&summary.path);
    for entity in twin_entities() {
        assert_eq!(
            rows_again.get(&entity, "Scalars:scalars"),
            summary.samples,
            "rows of {entity} after a second twin"
        );
    }
}

#[test]
fn a_file_that_is_not_a_recording_is_refused_and_left_alone() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("not.rrd");
    std::fs::write(&path, b"not an rrd at all").expect("write");
    let err = add_twin(&path, &[]).expect_err("not an rrd");
    assert!(err.to_string().contains("not.rrd"), "{err}");
    assert_eq!(std::fs::read(&path).expect("read"), b"not an rrd at all");
    let missing = add_twin(&dir.path().join("missing.rrd"), &[]).expect_err("missing");
    assert!(missing.to_string().contains("missing.rrd"), "{missing}");
}
