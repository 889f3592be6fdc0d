//! The `.rrd` of a real emulated run, checked with the real rerun CLI:
//! `rerun rrd verify` accepts it and `rerun rrd print` shows every entity with
//! as many rows as the run has samples (frames, events, reports).

mod rerun_support;

use ankle_rerun::RecorderConfig;
use rerun_support::{assert_rows_match, record_emulated_run, rows, timelines, verify};

#[test]
fn recording_of_an_emulated_run_verifies_and_has_one_row_per_sample_per_entity() {
    let dir = tempfile::tempdir().expect("tempdir");
    let config = RecorderConfig::new(dir.path());
    let summary = record_emulated_run(&config, "emulated-run-1", 3.0);
    assert_eq!(summary.path, dir.path().join("runs/emulated-run-1.rrd.zst"));
    verify(&summary.path);
    let rows = rows(&summary.path);
    assert_rows_match(&rows, &summary, 4);
    let timelines = timelines(&summary.path);
    for t in [
        ankle_rerun::entities::BENCH_TIME,
        ankle_rerun::entities::HOST_TIME,
    ] {
        assert!(timelines.contains(t), "timeline {t} missing: {timelines:?}");
    }
    // 3 s of 20 sin t at the profile's telemetry rate, all of it recorded.
    assert!(summary.samples >= 2900, "{} samples", summary.samples);
}
