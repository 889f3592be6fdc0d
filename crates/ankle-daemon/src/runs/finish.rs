//! The end of a run: its final state and reason from the MCU's end-of-run
//! reason (or the link's loss, or silence), the metrics, measurements and
//! verdict, and the record.
//!
//! A run ends on the MCU's `RunFinished` (its reason gives the state:
//! `TrajectoryDone` → completed, an operator abort → aborted, anything else
//! → failed with that reason), on link loss (failed, "link lost"), or —
//! when the end-of-run report itself was lost on a faulty link —
//! [`super::rules::END_GRACE`] after the trajectory's end or a terminal MCU state.

use ankle_analysis::MetricsAccumulator;
use ankle_protocol::{FaultInjection, Reason};

use super::actor::{BenchActor, Ending};
use super::rules::reason_text;
use super::spans::RunPhase;
use super::verdict::{evaluate, verdict};
use crate::observer::RunEnd;
use crate::record::{RunMetricsView, RunState, Verdict};
use crate::store::RunOutcome;

impl BenchActor {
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
        active.spans.enter(RunPhase::Finishing);
        if let Some(stream) = active.stream.take() {
            stream.abort();
        }
        // The samples the accounting still holds belong to the record.
        active.close_accounting(&self.bus);
        let bench_time = active.bench_time();
        active.flush_observers();
        if let Err(e) = active.writer.finish() {
            tracing::error!(run = active.id, "cannot close the samples file: {e}");
        }
        let link_now = self.bench.health().counters;
        let accounting = active.accounting.stats();
        let mut analysis = active.acc.finish();
        // One count of the missing samples: the accounting's (it sees the
        // head and the tail through the MCU's own count).
        analysis.sequence.missing_samples = accounting.missing_samples;
        // Each counter one event: a duplicate is not out of order, a late
        // sample (given up as missing) is not a reordered one.
        analysis.sequence.out_of_order_samples = accounting.reordered_samples;
        analysis.sequence.duplicate_samples = accounting.duplicate_samples;
        analysis.sequence.mcu_resets = accounting.mcu_resets;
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
            events_folded: active.events.folded(),
            events: active.events.close(bench_time),
            spans: Some(active.spans),
        });
    }

    /// The end of a run that never took samples; recorded (and announced)
    /// by the loop ([`BenchActor::record_pending`]).
    pub(super) fn record_outcome(&mut self, id: i64, outcome: RunOutcome) {
        self.endings.push(Ending {
            id,
            outcome,
            events: Vec::new(),
            events_folded: 0,
            spans: None,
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
