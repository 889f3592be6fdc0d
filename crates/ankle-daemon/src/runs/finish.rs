//! The end of a run: its final state and reason from the MCU's end-of-run
//! reason (or the link's loss, or silence), the metrics, measurements and
//! verdict, and the record.
//!
//! A run ends on the MCU's `RunFinished` (its reason gives the state:
//! `TrajectoryDone` → completed, an operator abort → aborted, anything else
//! → failed with that reason), on link loss (failed, "link lost"), or —
//! when the end-of-run report itself was lost on a faulty link —
//! [`END_GRACE`] after the trajectory's end or a terminal MCU state.

use std::time::Duration;

use ankle_analysis::MetricsAccumulator;
use ankle_protocol::{Configure, FaultInjection, FaultText, Reason};

use super::actor::{Ending, Manager};
use super::model::{RunMetricsView, RunState, Verdict};
use super::verdict::{evaluate, verdict};
use crate::link::FirmwareInfo;
use crate::observer::RunEnd;
use crate::store::RunOutcome;

/// How long after the trajectory's end (or a terminal MCU state) a run
/// waits for the MCU's `RunFinished` before it is closed without it.
pub const END_GRACE: Duration = Duration::from_millis(1500);
/// A running run that receives no telemetry for this long fails.
/// A running run that receives no telemetry for this long fails — judged
/// on the arrival stamps the link thread puts on the frames as they come
/// off the wire, once every frame the link has handed over is taken.
pub const TELEMETRY_SILENCE: Duration = Duration::from_secs(5);
/// How long the silence must last with the link's deliveries taken at
/// every tick before it is declared: the link thread's own backlog (frames
/// it holds while the channel is full) reaches the channel meanwhile. A
/// silent bench thus fails within `TELEMETRY_SILENCE + SILENCE_CONFIRM`
/// (plus a tick); one that stops answering at all is lost far sooner
/// ([`crate::link::LOST_AFTER`]).
pub const SILENCE_CONFIRM: Duration = Duration::from_millis(500);

impl Manager {
    /// The run's final state and reason for the MCU's end-of-run `reason`:
    /// a fault reported during the run fails it with the fault in words,
    /// whatever the end; an operator's e-stop is "e-stop (operator)" even
    /// when the latch was reset before the end-of-run report came.
    pub(super) fn end_of_run(&self, reason: Reason) -> (RunState, Option<String>) {
        let Some(a) = self.active.as_ref() else {
            return (RunState::Failed, Some(reason_text(reason)));
        };
        if let Some((state, why)) = &a.host_end {
            return (*state, Some(why.clone()));
        }
        if a.estop_requested {
            return (RunState::Failed, Some("e-stop (operator)".into()));
        }
        if let Some(fault) = &a.fault {
            return (RunState::Failed, Some(fault.words.clone()));
        }
        match reason {
            Reason::TrajectoryDone => (RunState::Completed, None),
            Reason::HostAbort | Reason::HostStop if a.abort_requested => {
                (RunState::Aborted, Some("aborted by the operator".into()))
            }
            other => (RunState::Failed, Some(reason_text(other))),
        }
    }

    pub(super) fn finish(&mut self, state: RunState, reason: Option<String>) {
        let Some(mut active) = self.active.take() else {
            return;
        };
        if let Some(stream) = active.stream.take() {
            stream.abort();
        }
        // The samples the accounting still holds belong to the record.
        active.close_accounting(&self.bus);
        active.flush_observers();
        if let Err(e) = active.writer.flush() {
            tracing::error!(run = active.id, "cannot flush samples: {e}");
        }
        let link_now = self.bench.health().counters;
        let accounting = active.accounting.stats();
        let mut analysis = active.acc.finish();
        // One count of the missing samples: the accounting's (it sees the
        // head and the tail through the MCU's own count).
        analysis.sequence.missing_samples = accounting.missing_samples;
        analysis.sequence.out_of_order_samples =
            accounting.duplicate_samples + accounting.reordered_samples + accounting.late_samples;
        let metrics = RunMetricsView {
            corrupted_frames: link_now
                .corrupted_frames()
                .saturating_sub(active.link_at_start.corrupted_frames()),
            dropped_frames: link_now
                .frames_missing
                .saturating_sub(active.link_at_start.frames_missing),
            mcu_reported_samples: active.mcu_reported_samples,
            accounting,
            analysis,
        };
        let injected = !active.plan.faults_before_arm.is_empty()
            || !active.plan.faults_after_start.is_empty()
            || !active.plan.faults_timed.is_empty();
        if injected && self.connected {
            // Stop corrupting the link now rather than at the next run's set-up.
            let bench = self.bench.clone();
            tokio::spawn(async move {
                let _ = bench.inject_fault(FaultInjection::ClearFaults).await;
            });
        }
        let measurements = evaluate(&metrics, &active.plan.limits);
        let verdict = verdict(state, &measurements);
        // A completed run that fails its limits says which.
        let reason = reason.or_else(|| {
            let out: Vec<String> = measurements
                .iter()
                .filter(|m| m.outcome == Verdict::Fail)
                .map(|m| {
                    let value = m
                        .value
                        .map_or_else(|| "none".to_owned(), |v| format!("{v}"));
                    match (m.min, m.max) {
                        (_, Some(max)) if m.value.is_some_and(|v| v > max) => {
                            format!("{} {value} > {max}", m.name)
                        }
                        (Some(min), _) if m.value.is_some_and(|v| v < min) => {
                            format!("{} {value} < {min}", m.name)
                        }
                        _ => format!("{} {value}", m.name),
                    }
                })
                .collect();
            (!out.is_empty()).then(|| format!("out of limits: {}", out.join(", ")))
        });
        crate::metrics::run_finished(state.as_str(), verdict.as_str());
        let outcome = RunOutcome {
            verdict,
            state,
            metrics,
            measurements,
            reason,
        };
        for o in &mut active.observers {
            o.on_run_end(&RunEnd {
                run_id: active.id,
                state,
                verdict: outcome.verdict,
                reason: outcome.reason.clone(),
                samples: outcome.metrics.analysis.samples,
            });
        }
        let _ = active.request;
        // Ended other than by the trajectory's end: the MCU may still be
        // running it, stopping, armed or safe — it is brought back to
        // `Disarmed` before the next run is claimed.
        if state != RunState::Completed {
            self.resync_due = Some(active.id);
        }
        self.endings.push(Ending {
            id: active.id,
            outcome,
            events: std::mem::take(&mut active.pending_events),
        });
    }

    /// The end of a run that never took samples; recorded (and announced)
    /// by the loop ([`Manager::record_pending`]).
    pub(super) fn record_outcome(&mut self, id: i64, outcome: RunOutcome) {
        self.endings.push(Ending {
            id,
            outcome,
            events: Vec::new(),
        });
    }

    pub(super) fn outcome_without_samples(&self, state: RunState, reason: &str) -> RunOutcome {
        let analysis = MetricsAccumulator::default().finish();
        RunOutcome {
            state,
            metrics: RunMetricsView {
                analysis,
                corrupted_frames: 0,
                dropped_frames: 0,
                mcu_reported_samples: None,
                accounting: Default::default(),
            },
            measurements: Vec::new(),
            verdict: Verdict::Fail,
            reason: Some(reason.to_owned()),
        }
    }
}

/// The MCU's end-of-run or state-change reason in words.
pub(super) fn reason_text(reason: Reason) -> String {
    match reason {
        Reason::HeartbeatLost => "heartbeat lost (MCU watchdog)".into(),
        Reason::AngleLimit => "limit: angle".into(),
        Reason::PressureLimit => "limit: pressure".into(),
        Reason::ForceLimit => "limit: force".into(),
        Reason::SensorFault => "fault: sensor".into(),
        Reason::InternalFault => "fault: MCU internal".into(),
        Reason::McuReset => "MCU reset".into(),
        Reason::ConfigInvalid => "configuration rejected by the MCU".into(),
        Reason::HostAbort => "aborted (host)".into(),
        Reason::HostStop => "stopped (host)".into(),
        Reason::EStop => "e-stop".into(),
        Reason::EStopReset => "e-stop reset".into(),
        other => format!("{other:?}"),
    }
}

/// A `Fault` in words: its reason and what its detail means (the
/// protocol's [`FaultText`], the table both ends share).
pub fn fault_words(reason: Reason, detail: i32) -> String {
    FaultText { reason, detail }.to_string()
}

/// The run's sample period, µs: the configured one (control period ×
/// telemetry divider), or the MCU's declared highest rate if that is slower.
pub(super) fn sample_period_us(configure: &Configure, firmware: Option<&FirmwareInfo>) -> u64 {
    let configured =
        u64::from(configure.control_period_us) * u64::from(configure.telemetry_divider);
    let declared = firmware
        .map(|f| f.max_telemetry_hz)
        .filter(|hz| *hz > 0)
        .map_or(0, |hz| 1_000_000 / u64::from(hz));
    configured.max(declared)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fault_details_are_in_words() {
        assert_eq!(
            fault_words(
                Reason::SensorFault,
                ankle_protocol::fault_detail::SENSOR_FORCE_INVALID
            ),
            "sensor fault: force reading invalid"
        );
        assert!(fault_words(Reason::AngleLimit, 31_250).contains("31.250°"));
        assert!(fault_words(Reason::HeartbeatLost, 95).contains("95 ms"));
    }
}
