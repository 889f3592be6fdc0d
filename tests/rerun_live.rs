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
