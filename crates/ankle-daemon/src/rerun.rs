//! The rerun recording of every run, as a [`RunObserver`]: one
//! `ankle_rerun::RunRecorder` per run, writing `<data-dir>/runs/<id>.rrd`
//! (served at `GET /api/v1/runs/{id}/recording.rrd`) and, with
//! `--rerun URL`, streaming the run live to a viewer.
//!
//! The recorder never blocks the run manager while the run goes on (its
//! sinks run on their own threads; a slow or absent live viewer drops and
//! counts). At the end of the run, [`RunObserver::on_run_end`] waits until the
//! `.rrd` is complete on disk — before the run is recorded as finished, so a
//! client that sees the run ended can fetch the whole recording.

use std::sync::Arc;
use std::time::Duration;

use ankle_rerun::{
    EventLevel, LinkSample, ReceivedSample, RecordedEvent, RecorderConfig, RunRecorder, RunSetup,
    host_now_ns,
};

use crate::link::LinkHealth;
use crate::observer::{ObservedSample, ObserverFactory, RunEnd, RunObserver, RunStart};
use crate::record::RunEventKind;

/// How long the end of a run waits for the live viewer to take the rest.
const LIVE_FINISH_TIMEOUT: Duration = Duration::from_secs(1);
/// Run-log lines the recording takes per second of host time (a burst of
/// as many is allowed); beyond that they are dropped from the recording and
/// counted — the run's record (the store) keeps every one.
const EVENTS_PER_S: f64 = 200.0;

/// The observer factory of the rerun recorder: every run gets one; `live_url`
/// (`--rerun`) is checked here, at start-up.
pub fn observer_factory(
    live_url: Option<&str>,
) -> Result<ObserverFactory, ankle_rerun::RecorderError> {
    // `data_dir` is set per run from `RunStart::runs_dir`.
    let mut config = RecorderConfig::new(".");
    if let Some(url) = live_url {
        config = config.with_live_url(url)?;
    }
    config.live_finish_timeout = LIVE_FINISH_TIMEOUT;
    let config = Arc::new(config);
    Ok(Box::new(move |_start: &RunStart| {
        vec![Box::new(RerunObserver {
            config: config.clone(),
            recorder: None,
            epoch_ns: 0,
            event_budget: EVENTS_PER_S,
            budget_at: std::time::Instant::now(),
            events_dropped: 0,
        }) as Box<dyn RunObserver>]
    }))
}

/// Records one run into rerun.
struct RerunObserver {
    config: Arc<RecorderConfig>,
    recorder: Option<RunRecorder>,
    /// Host wall-clock time of the run's start (`host_rx_us` = 0), ns since the epoch.
    epoch_ns: i64,
    /// Run-log lines the recording may still take now ([`EVENTS_PER_S`]).
    event_budget: f64,
    budget_at: std::time::Instant,
    /// Run-log lines left out of the recording.
    events_dropped: u64,
}

impl RunObserver for RerunObserver {
    fn on_run_start(&mut self, run: &RunStart) {
        self.epoch_ns = host_now_ns();
        let mut config = (*self.config).clone();
        // The recorder writes `<data_dir>/runs/<id>.rrd.zst`, the store's recording path.
        config.data_dir = run.runs_dir.parent().map_or_else(|| ".".into(), Into::into);
        let r = &run.request;
        let setup =
            RunSetup::from_configure(run.run_id.to_string(), &run.configure).with_name(format!(
                "run {} · {} · {}",
                run.run_id,
                r.profile,
                serde_json::to_string(&r.trajectory).unwrap_or_default()
            ));
        match RunRecorder::start(&config, &setup) {
            Ok(recorder) => {
                tracing::info!(run = run.run_id, path = %recorder.path().display(), live = ?config.live.as_ref().map(|l| l.url()), "rerun recording started");
                self.recorder = Some(recorder);
            }
            Err(e) => tracing::error!(run = run.run_id, "no rerun recording for this run: {e}"),
        }
    }

    fn on_samples(&mut self, samples: &[ObservedSample]) {
        let Some(recorder) = &mut self.recorder else {
            return;
        };
        let epoch_ns = self.epoch_ns;
        recorder.push_samples(samples.iter().map(|s| ReceivedSample {
            telemetry: s.telemetry,
            host_time_ns: epoch_ns.saturating_add(
                i64::try_from(s.host_rx_us.saturating_mul(1000)).unwrap_or(i64::MAX),
            ),
        }));
    }

    fn on_event(&mut self, bench_time_us: Option<u64>, kind: RunEventKind, text: &str) {
        let now = std::time::Instant::now();
        let refill = now.duration_since(self.budget_at).as_secs_f64() * EVENTS_PER_S;
        self.budget_at = now;
        self.event_budget = (self.event_budget + refill).min(EVENTS_PER_S);
        if self.event_budget < 1.0 {
            self.events_dropped += 1;
            return;
        }
        self.event_budget -= 1.0;
        if let Some(recorder) = &mut self.recorder {
            let mut event = RecordedEvent::new(level_of(kind), text);
            event.mcu_time_us = bench_time_us;
            recorder.push_event(event);
        }
    }

    fn on_link(&mut self, _bench_time_us: Option<u64>, health: &LinkHealth) {
        if let Some(recorder) = &mut self.recorder {
            let c = &health.counters;
            recorder.push_link_sample(LinkSample {
                host_time_ns: host_now_ns(),
                rx_bytes: c.rx_bytes,
                rx_frames: c.rx_frames,
                bad_frames: c.corrupted_frames(),
                crc_errors: c.crc_errors,
                seq_gaps: c.seq_gaps,
                frames_missing: c.frames_missing,
                rtt_ms: health.rtt_us.map(|us| us as f64 / 1000.0),
            });
        }
    }

    fn on_run_end(&mut self, end: &RunEnd) {
        let Some(mut recorder) = self.recorder.take() else {
            return;
        };
        let level = if end.reason.is_some() {
            EventLevel::Warn
        } else {
            EventLevel::Info
        };
        if self.events_dropped > 0 {
            recorder.push_event(RecordedEvent::new(
                EventLevel::Warn,
                format!(
                    "{} run-log lines beyond {EVENTS_PER_S}/s left out of this recording (all are in the run's record)",
                    self.events_dropped
                ),
            ));
        }
        let reason = end
            .reason
            .as_deref()
            .map(|r| format!(": {r}"))
            .unwrap_or_default();
        recorder.push_event(RecordedEvent::new(
            level,
            format!(
                "run {} (verdict {}){reason}",
                end.state.as_str(),
                end.verdict.as_str()
            ),
        ));
        let run_id = end.run_id;
        match finish_blocking(recorder) {
            Ok(summary) => tracing::info!(
                run = run_id,
                samples = summary.samples,
                live = ?summary.live,
                "rerun recording complete: {}",
                summary.path.display()
            ),
            Err(e) => tracing::error!(run = run_id, "rerun recording incomplete: {e}"),
        }
    }
}

/// `RunRecorder::finish` from the run manager's task: on a multi-threaded
/// runtime the worker thread is handed over (`block_in_place`) while the file
/// is completed, so other tasks (the HTTP API, the link) keep running.
fn finish_blocking(
    recorder: RunRecorder,
) -> Result<ankle_rerun::RecordingSummary, ankle_rerun::RecorderError> {
    use tokio::runtime::{Handle, RuntimeFlavor};
    let multi_thread =
        Handle::try_current().is_ok_and(|h| h.runtime_flavor() == RuntimeFlavor::MultiThread);
    if multi_thread {
        tokio::task::block_in_place(|| recorder.finish())
    } else {
        recorder.finish()
    }
}

/// The severity of a run event, from its kind: a fault or a protocol
/// violation is an error; the link going stale or lost and the operator's
/// abort or e-stop are warnings; the rest (state changes, the MCU's log
/// lines, the run's own notes) information.
fn level_of(kind: RunEventKind) -> EventLevel {
    match kind {
        RunEventKind::Fault | RunEventKind::Protocol => EventLevel::Error,
        RunEventKind::Link | RunEventKind::Operator => EventLevel::Warn,
        RunEventKind::State | RunEventKind::Log | RunEventKind::Run | RunEventKind::Bench => {
            EventLevel::Info
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_severity_comes_from_the_kind() {
        assert_eq!(level_of(RunEventKind::Fault), EventLevel::Error);
        assert_eq!(level_of(RunEventKind::Protocol), EventLevel::Error);
        assert_eq!(level_of(RunEventKind::Link), EventLevel::Warn);
        assert_eq!(level_of(RunEventKind::Operator), EventLevel::Warn);
        assert_eq!(level_of(RunEventKind::Run), EventLevel::Info);
    }

    #[test]
    fn a_live_url_that_is_not_a_proxy_endpoint_is_refused_at_start_up() {
        assert!(observer_factory(Some("http://example.invalid")).is_err());
        assert!(observer_factory(Some("rerun+http://127.0.0.1:9876/proxy")).is_ok());
        assert!(observer_factory(None).is_ok());
    }
}
