//! Recorder behaviour that needs no viewer: the file holds everything; a live
//! target with no viewer behind it neither blocks the run nor loses the file.

use std::time::{Duration, Instant};

use ankle_protocol::{Telemetry, deg_to_counts, deg_to_mdeg, n_to_cn};
use ankle_rerun::{
    EventLevel, LinkSample, ReceivedSample, RecordedEvent, RecorderConfig, RunRecorder, RunSetup,
    host_now_ns,
};

/// A 20 sin t trajectory sampled at 1 kHz, with plausible actuator fields.
fn sine_samples(n: u32) -> Vec<ReceivedSample> {
    let t0 = host_now_ns();
    (0..n)
        .map(|k| {
            let t_s = f64::from(k) * 1e-3;
            let desired = 20.0 * t_s.sin();
            let actual = 20.0 * (t_s - 0.05).sin();
            let a_active = desired >= actual;
            ReceivedSample {
                telemetry: Telemetry {
                    mcu_time_us: u64::from(k) * 1000,
                    sample_seq: k,
                    encoder_counts: deg_to_counts(actual),
                    desired_angle_mdeg: deg_to_mdeg(desired),
                    force_cn: n_to_cn(30.0 * t_s.cos()),
                    pressure_a_kpa: if a_active { 300 } else { 0 },
                    pressure_b_kpa: if a_active { 0 } else { 250 },
                    valve_mask: if a_active { 0b0000_0011 } else { 0b0001_0000 },
                    recruited_a: 2,
                    recruited_b: 1,
                    duty_a_permille: if a_active { 600 } else { 0 },
                    duty_b_permille: if a_active { 0 } else { 400 },
                    flags: 0b11,
                },
                host_time_ns: t0 + i64::from(k) * 1_000_000,
            }
        })
        .collect()
}

#[test]
fn absent_live_viewer_neither_blocks_nor_costs_the_file_anything() {
    let dir = tempfile::tempdir().expect("tempdir");
    // A port nobody listens on.
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .expect("free port")
        .port();
    let mut config = RecorderConfig::new(dir.path())
        .with_live_url(&format!("rerun+http://127.0.0.1:{port}/proxy"))
        .expect("valid url");
    config.live_connect_grace = Duration::from_millis(100);
    config.live_finish_timeout = Duration::from_millis(200);
    config.live_queue_batches = 4;
    let t_start = Instant::now();
    let mut rec = RunRecorder::start(&config, &RunSetup::new("no-viewer")).expect("start");
    let samples = sine_samples(20_000);
    let started = Instant::now();
    rec.push_event(RecordedEvent::new(EventLevel::Info, "run started"));
    rec.push_samples(samples.iter().copied());
    rec.push_link_sample(LinkSample {
        host_time_ns: host_now_ns(),
        rtt_ms: Some(1.0),
        ..LinkSample::default()
    });
    let pushing = started.elapsed();
    let t_finish = Instant::now();
    let summary = rec.finish().expect("finish");
    eprintln!(
        "push {pushing:?} finish {:?} path {:?}",
        t_finish.elapsed(),
        summary.path
    );
    std::fs::copy(&summary.path, "/tmp/no-viewer.rrd").ok();
    assert_eq!(summary.samples, 20_000);
    assert_eq!(summary.events, 1);
    assert_eq!(summary.link_reports, 1);
    let live = summary.live.expect("live stats");
    assert!(!live.connected);
    assert_eq!(live.samples_sent, 0);
    assert_eq!(live.samples_dropped, 20_000, "{live:?}");
    assert!(summary.path.is_file());
    // Pushing only appends to memory and hands batches to threads; with a
    // dead viewer it must not have waited on any network timeout.
    assert!(pushing < Duration::from_secs(5), "pushing took {pushing:?}");
    // Nor may starting (no waiting for a connection) or finishing (bounded
    // by `live_finish_timeout`).
    let whole = t_start.elapsed();
    assert!(
        whole < Duration::from_secs(5),
        "start to finish took {whole:?}"
    );
}
