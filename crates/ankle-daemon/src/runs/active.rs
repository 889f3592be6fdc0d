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
use std::time::{Duration, Instant};

use ankle_analysis::{
    AccountingStats, MetricsAccumulator, RunMetrics, SampleAccounting, SampleRow,
};
use ankle_protocol::{
    BenchState, FaultInjection, McuToHost, PlantReport, Reason, StateFlags, Telemetry,
};

use super::event_log::EventLog;
use super::plan::RunPlan;
use super::rules::{END_GRACE, SILENCE_CONFIRM, TELEMETRY_SILENCE, reason_text};
use super::spans::{RunPhase, RunSpans};
use crate::events::{DaemonEvent, EventBus, LiveSample};
use crate::link::{LinkHealth, LinkTotals};
use crate::observer::{ObservedSample, RunObserver};
use crate::record::{Progress, RunEvent, RunEventKind, RunState};
use crate::store::{SampleWriter, Store, now_rfc3339};

/// Samples handed to observers per batch (at most).
const OBSERVER_BATCH: usize = 64;
/// Events written to the store per transaction (at most; also every tick).
const EVENT_BATCH: usize = 256;
/// How often the link's health goes to the observers during a run.
const LINK_REPORT: Duration = Duration::from_millis(100);

/// Where a started run is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    /// `Start` acknowledged; waiting for the MCU to report `Running`.
    Starting,
    /// Following the trajectory.
    Running,
}

/// The run on the bench (see the module documentation). Its state is its
/// own: the actor tells it what happened and asks what follows.
pub(super) struct ActiveRun {
    id: i64,
    /// Its trace spans: the phase it is in (`super::spans`).
    spans: RunSpans,
    plan: Box<RunPlan>,
    phase: Phase,
    accounting: SampleAccounting<(Telemetry, Instant)>,
    acc: MetricsAccumulator,
    writer: SampleWriter,
    started: Instant,
    first_mcu_us: Option<u64>,
    last_mcu_us: u64,
    link_at_start: LinkTotals,
    observers: Vec<Box<dyn RunObserver>>,
    batch: Vec<ObservedSample>,
    /// The run's event log, bounded, not yet written to the store (one
    /// transaction per batch).
    events: EventLog,
    timed_faults: VecDeque<(f64, FaultInjection)>,
    abort_requested: bool,
    /// The daemon ended the run itself (a full disk: `Failed`; its own
    /// shutdown: `Interrupted`), with the reason; the MCU's end-of-run
    /// report then closes it with this state.
    host_end: Option<(RunState, String)>,
    estop_requested: bool,
    /// When the newest sample of the run came off the wire (the link
    /// thread's stamp, not when this actor got round to it), or the start.
    last_telemetry: Instant,
    /// Since when the run has looked silent with every frame the link
    /// delivered taken (silence is declared [`SILENCE_CONFIRM`] later).
    silent_since: Option<Instant>,
    last_link_report: Instant,
    /// Set once the trajectory's end or a terminal MCU state was seen.
    ending_since: Option<Instant>,
    /// The terminal state's reason the MCU reported.
    terminal: Option<Reason>,
    /// The first fault the MCU reported during the run, in words (the
    /// run's reason).
    fault: Option<String>,
    /// A fault came while the MCU was not in its safe state; the next frame
    /// that tells decides whether it went safe
    /// ([`ActiveRun::fault_left_unsafe`]).
    fault_awaits_safe_state: bool,
    /// Rate violations already reported in the run log.
    rate_reported: u64,
    mcu_reported_samples: Option<u64>,
    /// The task streaming the rest of a point table.
    stream: Option<tokio::task::JoinHandle<()>>,
}

/// What a run leaves for its record once closed ([`ActiveRun::close`]):
/// everything its end is computed from.
pub(super) struct ClosedRun {
    pub(super) id: i64,
    pub(super) plan: Box<RunPlan>,
    pub(super) accounting: AccountingStats,
    pub(super) analysis: RunMetrics,
    /// The link's counters when the run started.
    pub(super) link_at_start: LinkTotals,
    pub(super) mcu_reported_samples: Option<u64>,
    pub(super) observers: Vec<Box<dyn RunObserver>>,
    /// Its events not yet written (with the note of what was folded).
    pub(super) events: Vec<RunEvent>,
    /// Its events not stored, beyond the run's bound.
    pub(super) events_folded: u64,
    /// Its trace spans, in `finishing`.
    pub(super) spans: RunSpans,
}

impl ActiveRun {
    /// Run `id` of `plan`, its samples written by `writer`, observed by
    /// `observers`, at one sample per `period_us`; the link's counters were
    /// `link_at_start`.
    pub(super) fn new(
        id: i64,
        plan: Box<RunPlan>,
        spans: RunSpans,
        writer: SampleWriter,
        observers: Vec<Box<dyn RunObserver>>,
        period_us: u64,
        link_at_start: LinkTotals,
    ) -> Self {
        let timed_faults = plan.faults_timed.iter().copied().collect();
        Self {
            id,
            plan,
            phase: Phase::Starting,
            accounting: SampleAccounting::default().with_period_us(period_us),
            acc: MetricsAccumulator::default(),
            writer,
            started: Instant::now(),
            first_mcu_us: None,
            last_mcu_us: 0,
            link_at_start,
            observers,
            batch: Vec::new(),
            events: EventLog::default(),
            timed_faults,
            abort_requested: false,
            host_end: None,
            estop_requested: false,
            last_telemetry: Instant::now(),
            silent_since: None,
            last_link_report: Instant::now(),
            ending_since: None,
            terminal: None,
            fault: None,
            fault_awaits_safe_state: false,
            rate_reported: 0,
            mcu_reported_samples: None,
            stream: None,
            spans,
        }
    }

    pub(super) fn id(&self) -> i64 {
        self.id
    }

    /// Its plan.
    pub(super) fn plan(&self) -> &RunPlan {
        &self.plan
    }

    /// Its trace spans, lent out for the set-up ([`ActiveRun::put_spans`]
    /// gives them back).
    pub(super) fn take_spans(&mut self) -> RunSpans {
        std::mem::replace(&mut self.spans, RunSpans::detached())
    }

    /// Its trace spans back from the set-up.
    pub(super) fn put_spans(&mut self, spans: RunSpans) {
        self.spans = spans;
    }

    /// Set up and started, with the task streaming the rest of its point
    /// table: silence counts from now, however long the set-up took.
    pub(super) fn started(&mut self, stream: Option<tokio::task::JoinHandle<()>>) {
        self.stream = stream;
        self.last_telemetry = self.last_telemetry.max(Instant::now());
    }

    fn elapsed_s(&self) -> f64 {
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

    // ----- what the operator and the daemon asked -------------------------

    /// The operator asked for the run's abort.
    pub(super) fn request_abort(&mut self) {
        self.abort_requested = true;
    }

    /// The operator pressed the e-stop.
    pub(super) fn request_estop(&mut self) {
        self.estop_requested = true;
    }

    /// The daemon ends the run itself with `state` and `why`.
    pub(super) fn end_by_host(&mut self, state: RunState, why: String) {
        self.host_end = Some((state, why));
    }

    // ----- what the MCU said ---------------------------------------------

    /// A state change the MCU reported.
    pub(super) fn on_mcu_state(&mut self, state: BenchState, reason: Reason) {
        match state {
            BenchState::Running => self.phase = Phase::Running,
            BenchState::SafeState | BenchState::EStopLatched | BenchState::Disarmed
                if self.phase == Phase::Running =>
            {
                // The first terminal state says how the run ended (an e-stop
                // quickly reset is still an e-stop).
                self.terminal.get_or_insert(reason);
                self.ending_since.get_or_insert_with(Instant::now);
            }
            _ => {}
        }
    }

    /// A fault the MCU reported (in `words`), `safe` whether it was in its
    /// safe state: the first fault is the run's; when not safe, the next
    /// frame that tells decides ([`ActiveRun::fault_left_unsafe`]).
    pub(super) fn on_fault(&mut self, words: String, safe: bool) {
        if self.fault.is_none() {
            self.fault = Some(words);
        }
        if !safe && self.terminal.is_none() {
            self.fault_awaits_safe_state = true;
        }
    }

    /// After a fault, the next frame that tells: `State(SafeState)` (or
    /// `EStopLatched`) — the MCU went safe as the SPEC orders; anything
    /// else (telemetry, another state, a log, the run's end) — it did not.
    /// Answers to commands do not tell. `true` when this frame says the MCU
    /// did not go safe (the host then aborts the run).
    pub(super) fn fault_left_unsafe(&mut self, msg: &McuToHost) -> bool {
        if !self.fault_awaits_safe_state {
            return false;
        }
        let went_safe = match msg {
            McuToHost::State(sc) => {
                matches!(sc.state, BenchState::SafeState | BenchState::EStopLatched)
            }
            McuToHost::Ack { .. }
            | McuToHost::Nack { .. }
            | McuToHost::ChunkAck { .. }
            | McuToHost::HelloReply(_)
            | McuToHost::Fault(_)
            | McuToHost::PlantReport(_) => return false,
            McuToHost::Telemetry(_) | McuToHost::Log { .. } | McuToHost::RunFinished { .. } => {
                false
            }
        };
        self.fault_awaits_safe_state = false;
        !went_safe
    }

    /// The MCU's `RunFinished`: `false` when it is not this run's end (a
    /// `RunFinished(None)` before the run is running: the previous run's).
    pub(super) fn mcu_finished(&mut self, reason: Reason, samples: u32) -> bool {
        if self.phase == Phase::Starting && reason == Reason::None {
            return false;
        }
        self.mcu_reported_samples = Some(u64::from(samples));
        true
    }

    /// The plant's report of the virtual bench.
    pub(super) fn on_plant_report(&mut self, report: &PlantReport) {
        self.acc.set_plant_report(report);
    }

    /// A telemetry frame, `received` when it came off the wire: `false`
    /// when it is not one of the run's samples. The run's samples are
    /// exactly those flagged RUNNING (between `Start` and `RunFinished`),
    /// as in `ankle-emulator simulate`.
    pub(super) fn on_telemetry(
        &mut self,
        t: &Telemetry,
        received: Instant,
        bus: &EventBus,
    ) -> bool {
        if !StateFlags(t.flags).contains(StateFlags::RUNNING) {
            return false;
        }
        self.phase = Phase::Running;
        // The wire's arrival stamp: a frame taken late is not news of now.
        self.last_telemetry = self.last_telemetry.max(received);
        self.push_frame(t, received, bus);
        true
    }

    /// The MCU sends faster than the configured rate, first seen now (it is
    /// reported once).
    pub(super) fn new_rate_violation(&mut self) -> bool {
        let violations = self.accounting.stats().rate_violations;
        if violations > self.rate_reported && self.rate_reported == 0 {
            self.rate_reported = violations;
            return true;
        }
        false
    }

    /// The next timed fault of the plan once its time (of the run's samples)
    /// has come.
    pub(super) fn due_fault(&mut self) -> Option<(f64, FaultInjection)> {
        let elapsed_s = self.elapsed_s();
        if self
            .timed_faults
            .front()
            .is_some_and(|(at_s, _)| *at_s <= elapsed_s)
        {
            return self.timed_faults.pop_front();
        }
        None
    }

    // ----- the tick --------------------------------------------------------

    /// Whether the link's health is to be reported to the observers again
    /// (every 100 ms); if so it counts as reported now.
    pub(super) fn link_report_due(&mut self) -> bool {
        if self.last_link_report.elapsed() >= LINK_REPORT {
            self.last_link_report = Instant::now();
            return true;
        }
        false
    }

    /// The link's health to the observers.
    pub(super) fn report_link(&mut self, health: &LinkHealth) {
        let bench = self.bench_time();
        for o in &mut self.observers {
            o.on_link(bench, health);
        }
    }

    /// [`END_GRACE`] has passed since the trajectory's end or a terminal
    /// state, with no end-of-run report.
    pub(super) fn ended_quietly(&self) -> bool {
        self.ending_since
            .is_some_and(|since| since.elapsed() >= END_GRACE)
    }

    /// The terminal state's reason the MCU reported, if any.
    pub(super) fn terminal(&self) -> Option<Reason> {
        self.terminal
    }

    /// The newest sample came off the wire [`TELEMETRY_SILENCE`] ago.
    pub(super) fn looks_silent(&self) -> bool {
        self.last_telemetry.elapsed() >= TELEMETRY_SILENCE
    }

    /// Not silent: a silence starts again from nothing.
    pub(super) fn clear_silence(&mut self) {
        self.silent_since = None;
    }

    /// With every frame the link delivered taken: the silence, in ms since
    /// the last sample came off the wire, once it has lasted
    /// [`SILENCE_CONFIRM`].
    pub(super) fn silence_confirmed(&mut self) -> Option<u128> {
        if !self.looks_silent() {
            self.silent_since = None;
            return None;
        }
        let since = *self.silent_since.get_or_insert_with(Instant::now);
        if since.elapsed() < SILENCE_CONFIRM {
            return None;
        }
        Some(self.last_telemetry.elapsed().as_millis())
    }

    // ----- its end ---------------------------------------------------------

    /// The run's final state and reason for the MCU's end-of-run `reason`:
    /// the daemon's own end first; a fault reported during the run fails it
    /// with the fault in words, whatever the end; an operator's e-stop is
    /// "e-stop (operator)" even when the latch was reset before the
    /// end-of-run report came.
    pub(super) fn end_of_run(&self, reason: Reason) -> (RunState, Option<String>) {
        if let Some((state, why)) = &self.host_end {
            return (*state, Some(why.clone()));
        }
        if self.estop_requested {
            return (RunState::Failed, Some("e-stop (operator)".into()));
        }
        if let Some(words) = &self.fault {
            return (RunState::Failed, Some(words.clone()));
        }
        match reason {
            Reason::TrajectoryDone => (RunState::Completed, None),
            Reason::HostAbort | Reason::HostStop if self.abort_requested => {
                (RunState::Aborted, Some("aborted by the operator".into()))
            }
            other => (RunState::Failed, Some(reason_text(other))),
        }
    }

    /// Close the run: its streaming stopped, the samples the accounting
    /// still holds taken into the record, the observers' last batch sent,
    /// the samples file closed, its event log closed.
    pub(super) fn close(mut self, bus: &EventBus) -> ClosedRun {
        self.spans.enter(RunPhase::Finishing);
        if let Some(stream) = self.stream.take() {
            stream.abort();
        }
        // The samples the accounting still holds belong to the record.
        self.close_accounting(bus);
        let bench_time = self.bench_time();
        self.flush_observers();
        if let Err(e) = self.writer.finish() {
            tracing::error!(run = self.id, "cannot close the samples file: {e}");
        }
        ClosedRun {
            id: self.id,
            accounting: self.accounting.stats(),
            analysis: self.acc.finish(),
            link_at_start: self.link_at_start,
            mcu_reported_samples: self.mcu_reported_samples,
            events_folded: self.events.folded(),
            events: self.events.close(bench_time),
            observers: self.observers,
            plan: self.plan,
            spans: self.spans,
        }
    }

    // ----- its records -----------------------------------------------------

    /// An event of the run: to the observers (after the samples before it)
    /// and into its bounded log.
    pub(super) fn log_event(&mut self, bench_time_us: Option<u64>, kind: RunEventKind, text: &str) {
        self.flush_observers();
        for o in &mut self.observers {
            o.on_event(bench_time_us, kind, text);
        }
        self.events.push(RunEvent {
            at: now_rfc3339(),
            bench_time_us,
            kind,
            text: text.to_owned(),
        });
    }

    /// A full batch of events is waiting to be written.
    pub(super) fn events_batch_full(&self) -> bool {
        self.events.pending_len() >= EVENT_BATCH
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
    fn push_frame(&mut self, t: &Telemetry, received: Instant, bus: &EventBus) {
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
    fn close_accounting(&mut self, bus: &EventBus) {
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
