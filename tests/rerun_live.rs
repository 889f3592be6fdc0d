//! Live streaming to a real headless viewer (`rerun --port P --save live.rrd`):
//! what the viewer received holds the same samples as the run's `.rrd`.

mod rerun_support;

use std::time::Duration;

use ankle_rerun::RecorderConfig;
use rerun_support::{
    LiveReceiver, assert_rows_match, assert_same_data, record_emulated_run, rows, verify,
    verify_without_footer,
};

#[test]
fn live_viewer_receives_every_sample_of_an_emulated_run() {
    let dir = tempfile::tempdir().expect("tempdir");
    let receiver = LiveReceiver::start(dir.path().join("live.rrd"));
    let mut config = RecorderConfig::new(dir.path())
        .with_live_url(&receiver.url())
        .expect("live url");
    config.live_connect_grace = Duration::from_secs(10);
    config.live_finish_timeout = Duration::from_secs(30);
    let summary = record_emulated_run(&config, "live-run-1", 3.0);
    let live = summary.live.clone().expect("live stats");
    assert!(summary.live_drained, "live sink did not drain: {live:?}");
    assert_eq!(live.samples_dropped, 0, "{live:?}");
    assert_eq!(live.samples_sent, summary.samples, "{live:?}");
    assert_eq!(live.samples_pending, 0, "{live:?}");

    // The viewer writes what it receives asynchronously; the run's last
    // message is its last event, and one stream keeps its order.
    let events = receiver.wait_for_rows(
        ankle_rerun::entities::EVENTS,
        "TextLog:text",
        summary.events,
        Duration::from_secs(20),
    );
    assert_eq!(events, summary.events, "events the viewer wrote");
    let live_path = receiver.stop();
    verify_without_footer(&live_path);
    verify(&summary.path);
    let live_rows = rows(&live_path);
    assert_rows_match(&live_rows, &summary, 4);
    assert_rows_match(&rows(&summary.path), &summary, 4);
    // Not just as many rows: the same values at the same times.
    assert_same_data(&summary.path, &live_path);
}

#[test]
fn a_viewer_that_stops_reading_costs_dropped_live_samples_never_a_blocked_run() {
    let dir = tempfile::tempdir().expect("tempdir");
    let receiver = LiveReceiver::start(dir.path().join("live.rrd"));
    let mut config = RecorderConfig::new(dir.path())
        .with_live_url(&receiver.url())
        .expect("live url");
    config.live_connect_grace = Duration::from_secs(10);
    config.live_finish_timeout = Duration::from_millis(500);
    config.live_queue_batches = 8;
    // Connected first, then frozen: the gRPC connection is up but nobody reads.
    let probe = record_emulated_run(&config, "probe", 0.5);
    assert!(
        probe.live.as_ref().is_some_and(|l| l.connected),
        "{probe:?}"
    );
    receiver.freeze();
    // 60 s of telemetry (about 30 MB of rerun data) as fast as the emulator
    // makes it; on a watchdog thread, so a blocked recorder fails the test.
    let (done_tx, done_rx) = std::sync::mpsc::channel();
    let config_for_run = config.clone();
    std::thread::spawn(move || {
        done_tx
            .send(record_emulated_run(&config_for_run, "frozen-viewer", 60.0))
            .ok();
    });
    let summary = done_rx
        .recv_timeout(Duration::from_secs(300))
        .expect("the run was blocked by a viewer that stopped reading");
    receiver.thaw();
    let live = summary.live.clone().expect("live stats");
    assert!(live.samples_dropped > 0, "{live:?}");
    let accounted = live.samples_sent + live.samples_dropped + live.samples_pending;
    assert_eq!(accounted, summary.samples, "{live:?}");
    // The file lost nothing.
    verify(&summary.path);
    assert_rows_match(&rows(&summary.path), &summary, 4);
    drop(receiver);
}
