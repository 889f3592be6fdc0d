//! The run on the bench: its plan, its sample accounting and the places
//! its samples go (metrics, CSV, observers, the live stream), its pending
//! event log, and what the MCU said about its end.
//!
//! Every telemetry frame flagged `RUNNING` goes through the run's
//! [`SampleAccounting`] (duplicates dropped, reordering undone, gaps and
//! rate counted); what comes out, once each and in sequence order, is the
//! run's record: [`ActiveRun::take_sample`] puts it into the metrics and the
//! CSV (never dropped), then hands it to the observers and the live stream
//! (which drop on their own side when they cannot keep up).

use std::collections::VecDeque;
use std::time::Instant;

use ankle_analysis::{MetricsAccumulator, SampleAccounting, SampleRow};
use ankle_protocol::{FaultInjection, Reason, Telemetry};

use super::event_log::EventLog;
use super::plan::RunPlan;
use crate::events::{DaemonEvent, EventBus, LiveSample};
use crate::link::LinkTotals;
use crate::observer::{ObservedSample, RunObserver};
use crate::record::{Progress, RunRequest, RunState};
use crate::store::{SampleWriter, Store};

/// Samples handed to observers per batch (at most).
const OBSERVER_BATCH: usize = 64;
/// Events written to the store per transaction (at most; also every tick).
pub(super) const EVENT_BATCH: usize = 256;

/// Where a started run is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Phase {
    /// `Start` acknowledged; waiting for the MCU to report `Running`.
    Starting,
    /// Following the trajectory.
    Running,
}

/// A fault the MCU reported during the run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) struct RunFault {
    pub(super) reason: Reason,
    pub(super) detail: i32,
    /// The fault in words (the run's reason).
    pub(super) words: String,
}

pub(super) struct ActiveRun {
    pub(super) id: i64,
    /// Its trace spans: the phase it is in (`super::spans`).
    pub(super) spans: super::spans::RunSpans,
    pub(super) request: RunRequest,
    pub(super) plan: Box<RunPlan>,
    pub(super) phase: Phase,
    pub(super) accounting: SampleAccounting<(Telemetry, Instant)>,
    pub(super) acc: MetricsAccumulator,
    pub(super) writer: SampleWriter,
    pub(super) started: Instant,
    pub(super) first_mcu_us: Option<u64>,
    pub(super) last_mcu_us: u64,
    pub(super) link_at_start: LinkTotals,
    pub(super) observers: Vec<Box<dyn RunObserver>>,
    pub(super) batch: Vec<ObservedSample>,
    /// The run's event log, bounded, not yet written to the store (one
    /// transaction per batch).
    pub(super) events: EventLog,
    pub(super) timed_faults: VecDeque<(f64, FaultInjection)>,
    pub(super) abort_requested: bool,
    /// The daemon ended the run itself (a full disk: `Failed`; its own
    /// shutdown: `Interrupted`), with the reason; the MCU's end-of-run
    /// report then closes it with this state.
    pub(super) host_end: Option<(RunState, String)>,
    pub(super) estop_requested: bool,
    /// When the newest sample of the run came off the wire (the link
    /// thread's stamp, not when this actor got round to it), or the start.
    pub(super) last_telemetry: Instant,
    /// Since when the run has looked silent with every frame the link
    /// delivered taken (silence is declared [`super::rules::SILENCE_CONFIRM`] later).
    pub(super) silent_since: Option<Instant>,
    pub(super) last_link_report: Instant,
    /// Set once the trajectory's end or a terminal MCU state was seen.
    pub(super) ending_since: Option<Instant>,
    /// The terminal state's reason the MCU reported.
    pub(super) terminal: Option<Reason>,
    /// The first fault the MCU reported during the run.
    pub(super) fault: Option<RunFault>,
    /// A fault came while the MCU was not in its safe state; the next frame
    /// that tells decides whether it went safe (see the actor's
    /// `settle_fault_safety`).
    pub(super) fault_awaits_safe_state: bool,
    /// Rate violations already reported in the run log.
    pub(super) rate_reported: u64,
    pub(super) mcu_reported_samples: Option<u64>,
    /// The task streaming the rest of a point table.
    pub(super) stream: Option<tokio::task::JoinHandle<()>>,
}

impl ActiveRun {
    pub(super) fn elapsed_s(&self) -> f64 {
        self.first_mcu_us.map_or(0.0, |first| {
            self.last_mcu_us.saturating_sub(first) as f64 * 1e-6
        })
    }

    pub(super) fn progress(&self) -> Progress {
        Progress {
            elapsed_s: self.elapsed_s(),
            duration_s: self.plan.duration_s,
            samples: self.acc.samples(),
        }
    }

    /// Bench time of the newest sample taken, once there is one.
    pub(super) fn bench_time(&self) -> Option<u64> {
        self.first_mcu_us.map(|_| self.last_mcu_us)
    }

    pub(super) fn flush_observers(&mut self) {
        if self.batch.is_empty() {
            return;
        }
        for o in &mut self.observers {
            o.on_samples(&self.batch);
        }
        self.batch.clear();
    }

    /// Write the pending events in one transaction.
    pub(super) async fn flush_events(&mut self, store: &Store) {
        self.events.flush(store, self.id).await;
    }

    /// Take one frame of the run's telemetry through the accounting; the
    /// samples now in order go to [`ActiveRun::take_sample`].
    pub(super) fn push_frame(&mut self, t: &Telemetry, received: Instant, bus: &EventBus) {
        let mut ready = Vec::new();
        self.accounting
            .push(t.sample_seq, t.mcu_time_us, (*t, received), |s| {
                ready.push(s)
            });
        for (t, received) in ready {
            self.take_sample(&t, received, bus);
        }
    }

    /// Close the accounting against the MCU's count; the samples it held go
    /// to the record.
    pub(super) fn close_accounting(&mut self, bus: &EventBus) {
        let mut ready = Vec::new();
        self.accounting
            .finish(self.mcu_reported_samples, |s| ready.push(s));
        for (t, received) in ready {
            self.take_sample(&t, received, bus);
        }
    }

    /// One sample of the run, in order, exactly once.
    fn take_sample(&mut self, t: &Telemetry, received: Instant, bus: &EventBus) {
        self.first_mcu_us.get_or_insert(t.mcu_time_us);
        self.last_mcu_us = self.last_mcu_us.max(t.mcu_time_us);
        let host_rx_us = received.saturating_duration_since(self.started).as_micros() as u64;
        let row = SampleRow::from_telemetry(t).with_host_rx_us(host_rx_us);
        self.acc.push_row(&row);
        if let Err(e) = self.writer.write(&row) {
            tracing::error!(run = self.id, "cannot write samples: {e}");
        }
        self.batch.push(ObservedSample {
            telemetry: *t,
            host_rx_us,
        });
        if self.batch.len() >= OBSERVER_BATCH {
            self.flush_observers();
        }
        if bus.receiver_count() > 0 {
            let _ = bus.send(DaemonEvent::Sample(LiveSample {
                run_id: self.id,
                row,
            }));
        }
        if self.elapsed_s() + 1e-6 >= self.plan.duration_s {
            self.ending_since.get_or_insert_with(Instant::now);
        }
    }
}
