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
use ankle_protocol::Reason;

use super::active::ActiveRun;
use super::rules::reason_text;
use super::spans::RunSpans;
use super::verdict::{evaluate, verdict};
use crate::events::{DaemonEvent, EventBus};
use crate::link::BenchClient;
use crate::observer::RunEnd;
use crate::record::{RunEvent, RunMetricsView, RunState, Verdict};
use crate::store::{RunOutcome, Store};

/// A run's end, decided by a synchronous handler, recorded by the loop.
struct Ending {
    id: i64,
    outcome: RunOutcome,
    /// Its event log not written yet.
    events: Vec<RunEvent>,
    /// Its events not stored, beyond the run's bound.
    events_folded: u64,
    /// Its trace spans (in `finishing`), closed once it is recorded.
    spans: Option<RunSpans>,
}

/// What the actor does about a run just closed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Closed {
    /// The run.
    pub(super) id: i64,
    /// Its plan injected faults: the bench is to stop corrupting the link.
    pub(super) faults_injected: bool,
}

/// The runs ended and not yet recorded: the finishing part of the actor.
#[derive(Default)]
pub(super) struct Endings {
    pending: Vec<Ending>,
}

/// The run's final state and reason for the MCU's end-of-run `reason`
/// ([`ActiveRun::end_of_run`]); with no run, failed for that reason.
pub(super) fn end_of_run(active: Option<&ActiveRun>, reason: Reason) -> (RunState, Option<String>) {
    match active {
        Some(a) => a.end_of_run(reason),
        None => (RunState::Failed, Some(reason_text(reason))),
    }
}

/// The outcome of a run that never took samples.
pub(super) fn outcome_without_samples(state: RunState, reason: &str) -> RunOutcome {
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

impl Endings {
    /// Close the run: its samples, metrics, measurements and verdict; its
    /// end is recorded by [`Endings::record`].
    pub(super) fn close(
        &mut self,
        active: ActiveRun,
        state: RunState,
        reason: Option<String>,
        bench: &BenchClient,
        bus: &EventBus,
    ) -> Closed {
        let mut run = active.close(bus);
        let link_now = bench.health().counters;
        let accounting = run.accounting;
        let mut analysis = run.analysis;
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
                .saturating_sub(run.link_at_start.corrupted_frames()),
            dropped_frames: link_now
                .frames_missing
                .saturating_sub(run.link_at_start.frames_missing),
            mcu_reported_samples: run.mcu_reported_samples,
            accounting,
            analysis,
        };
        let faults_injected = !run.plan.faults_before_arm.is_empty()
            || !run.plan.faults_after_start.is_empty()
            || !run.plan.faults_timed.is_empty();
        let measurements = evaluate(&metrics, &run.plan.limits);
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
        for o in &mut run.observers {
            o.on_run_end(&RunEnd {
                run_id: run.id,
                state,
                verdict: outcome.verdict,
                reason: outcome.reason.clone(),
                samples: outcome.metrics.analysis.samples,
            });
        }
        self.pending.push(Ending {
            id: run.id,
            outcome,
            events_folded: run.events_folded,
            events: run.events,
            spans: Some(run.spans),
        });
        Closed {
            id: run.id,
            faults_injected,
        }
    }

    /// The end of a run that never took samples (recorded and announced by
    /// [`Endings::record`]).
    pub(super) fn push(&mut self, id: i64, outcome: RunOutcome) {
        self.pending.push(Ending {
            id,
            outcome,
            events: Vec::new(),
            events_folded: 0,
            spans: None,
        });
    }

    /// Record every pending end (its remaining events, its outcome), each
    /// announced once recorded. Returns whether any was.
    pub(super) async fn record(&mut self, store: &Store, bus: &EventBus) -> bool {
        let any = !self.pending.is_empty();
        for ending in std::mem::take(&mut self.pending) {
            if !ending.events.is_empty()
                && let Err(e) = store.append_events(ending.id, &ending.events).await
            {
                tracing::error!(run = ending.id, "cannot record events: {e}");
            }
            if ending.events_folded > 0
                && let Err(e) = store
                    .set_events_folded(ending.id, ending.events_folded)
                    .await
            {
                tracing::error!(run = ending.id, "cannot record the folded events: {e}");
            }
            let outcome = &ending.outcome;
            match store.finish_run(ending.id, outcome).await {
                Ok(done) => {
                    if !done.recorded {
                        tracing::warn!(
                            run = ending.id,
                            "the run had already been closed (by the lab); this end is not recorded"
                        );
                    }
                    if let Some(new) = done.requeued {
                        tracing::info!(run = ending.id, new, "re-queued by its suite");
                        announce(bus, new, RunState::Queued, None);
                    }
                }
                Err(e) => tracing::error!(run = ending.id, "cannot record the end of the run: {e}"),
            }
            let in_span = ending.spans.as_ref().map(|s| s.current().clone());
            tracing::info!(
                parent: in_span.as_ref().and_then(tracing::Span::id),
                run = ending.id,
                state = outcome.state.as_str(),
                verdict = outcome.verdict.as_str(),
                reason = outcome.reason.as_deref().unwrap_or(""),
                "run ended"
            );
            announce(bus, ending.id, outcome.state, outcome.reason.clone());
        }
        any
    }
}

/// A run's new state, to the event bus.
pub(super) fn announce(bus: &EventBus, run_id: i64, state: RunState, reason: Option<String>) {
    let _ = bus.send(DaemonEvent::RunState {
        run_id,
        state,
        reason,
    });
}
