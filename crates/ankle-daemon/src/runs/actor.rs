//! The run manager's actor: a single task owns the bench. It consumes the
//! link's events in order, takes the handle's commands (abort, e-stop),
//! claims the next queued run from the store when the bench is connected
//! and free ([`Store::claim_next`]: the lab's queue with PostgreSQL, this
//! bench's with SQLite) and starts it (through [`super::sequence`]), takes
//! each sample of the running run into its [`ActiveRun`], and ends it
//! through [`super::finish`].
//!
//! The queue is looked at when something may have changed — a run was
//! submitted (the handle's wake-up; with PostgreSQL a `NOTIFY` from any
//! daemon), a run ended, the bench (re)connected, the e-stop was reset —
//! and every [`QUEUE_RECHECK`] as a safety net (a lease that expired, a
//! lost notification). The handlers are synchronous; what they record
//! (a run's end, its event log) is written by the loop right after, before
//! the next run can start and before the end is announced.

use std::collections::VecDeque;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use tokio::sync::Notify;

use ankle_analysis::{MetricsAccumulator, SampleAccounting};
use ankle_protocol::{
    BenchState, ErrorCode, FaultInjection, McuToHost, Reason, StateFlags, Telemetry,
};
use tokio::sync::mpsc;

use super::active::{ActiveRun, EVENT_BATCH, Phase, RunFault};
use super::commands::{BenchView, Command, ManagerError};
use super::plan::{PlanOptions, ProfileCatalog, RunPlan, build_plan, run_inputs};
use super::rules::{END_GRACE, SILENCE_CONFIRM, TELEMETRY_SILENCE, fault_words, sample_period_us};
use super::sequence::set_up_and_start;
use super::spans::RunSpans;
use crate::events::{DaemonEvent, EventBus};
use crate::link::{BenchClient, BenchError, LinkEvent, LinkState};
use crate::observer::{ObserverFactory, RunObserver, RunStart};
use crate::record::{RunEvent, RunEventKind, RunRequest, RunState};
use crate::store::disk::DiskGuard;
use crate::store::lab::Claimed;
use crate::store::{RunOutcome, SampleWriter, Store, now_rfc3339};

/// The slow safety re-check of the queue (wake-ups do the real work).
pub const QUEUE_RECHECK: Duration = Duration::from_secs(2);

pub(super) struct Queued {
    pub(super) id: i64,
    pub(super) request: RunRequest,
    pub(super) plan: Box<RunPlan>,
    /// Its trace spans (the `queued` phase is over).
    pub(super) spans: RunSpans,
}

/// A run's end, decided by a synchronous handler, recorded by the loop.
pub(super) struct Ending {
    pub(super) id: i64,
    pub(super) outcome: RunOutcome,
    /// Its event log not written yet.
    pub(super) events: Vec<RunEvent>,
    /// Its events not stored, beyond the run's bound.
    pub(super) events_folded: u64,
    /// Its trace spans (in `finishing`), closed once it is recorded.
    pub(super) spans: Option<RunSpans>,
}

pub(super) struct BenchActor {
    pub(super) store: Arc<Store>,
    pub(super) profiles: Arc<ProfileCatalog>,
    pub(super) plan_options: Arc<PlanOptions>,
    /// The profiles this bench serves.
    pub(super) serves: Vec<String>,
    /// Woken by submissions (and with PostgreSQL by the lab's notifications).
    pub(super) wake: Arc<Notify>,
    /// The queue may have changed: look at it when the bench is free.
    pub(super) claim_due: bool,
    /// The view's list of queued runs is to be read again.
    pub(super) queue_view_due: bool,
    pub(super) last_recheck: Instant,
    /// Ends to record.
    pub(super) endings: Vec<Ending>,
    pub(super) bench: BenchClient,
    pub(super) bus: EventBus,
    pub(super) observers: Vec<ObserverFactory>,
    pub(super) view: Arc<Mutex<BenchView>>,
    /// The queued runs this bench could take (for the view).
    pub(super) queued: Vec<i64>,
    pub(super) active: Option<ActiveRun>,
    pub(super) estop_latched: bool,
    /// Whether `estop_latched` reflects the connected MCU yet.
    pub(super) latch_known: bool,
    pub(super) connected: bool,
    pub(super) mcu_state: Option<(BenchState, Reason)>,
    pub(super) link_events: mpsc::Receiver<LinkEvent>,
    /// Free space of the data directory, checked before and during runs.
    pub(super) disk: Arc<DiskGuard>,
    /// The daemon is stopping: nothing starts any more.
    pub(super) shutting_down: bool,
    /// A run (this id) ended abnormally: the MCU is brought back to a known
    /// state ([`BenchActor::bring_bench_to_known_state`]) before the next claim.
    pub(super) resync_due: Option<i64>,
}

impl BenchActor {
    pub(super) async fn run(mut self, mut commands: mpsc::Receiver<Command>) {
        let mut tick = tokio::time::interval(Duration::from_millis(50));
        tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        let wake = self.wake.clone();
        loop {
            tokio::select! {
                ev = self.link_events.recv() => match ev {
                    Some(ev) => self.on_link_event(ev),
                    None => return,
                },
                cmd = commands.recv() => match cmd {
                    Some(cmd) => self.on_command(cmd).await,
                    None => return,
                },
                _ = tick.tick() => self.on_tick().await,
                _ = wake.notified() => self.queue_changed(),
            }
            if self.last_recheck.elapsed() >= QUEUE_RECHECK {
                self.queue_changed();
            }
            self.record_pending().await;
            self.start_next_if_idle().await;
            self.publish_view();
        }
    }

    pub(super) fn queue_changed(&mut self) {
        self.claim_due = true;
        self.queue_view_due = true;
        self.last_recheck = Instant::now();
    }

    /// Write what the handlers decided: a full batch of the running run's
    /// events, then every run's end (its remaining events, its outcome),
    /// each announced once recorded.
    pub(super) async fn record_pending(&mut self) {
        if let Some(active) = &mut self.active
            && active.events.pending_len() >= EVENT_BATCH
        {
            active.flush_events(&self.store).await;
        }
        for ending in std::mem::take(&mut self.endings) {
            if !ending.events.is_empty()
                && let Err(e) = self.store.append_events(ending.id, &ending.events).await
            {
                tracing::error!(run = ending.id, "cannot record events: {e}");
            }
            if ending.events_folded > 0
                && let Err(e) = self
                    .store
                    .set_events_folded(ending.id, ending.events_folded)
                    .await
            {
                tracing::error!(run = ending.id, "cannot record the folded events: {e}");
            }
            let outcome = &ending.outcome;
            match self.store.finish_run(ending.id, outcome).await {
                Ok(done) => {
                    if !done.recorded {
                        tracing::warn!(
                            run = ending.id,
                            "the run had already been closed (by the lab); this end is not recorded"
                        );
                    }
                    if let Some(new) = done.requeued {
                        tracing::info!(run = ending.id, new, "re-queued by its suite");
                        self.broadcast_state(new, RunState::Queued, None);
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
            self.broadcast_state(ending.id, outcome.state, outcome.reason.clone());
            self.queue_changed();
        }
    }

    pub(super) fn publish_view(&self) {
        let mut v = self.view.lock().unwrap_or_else(|e| e.into_inner());
        v.mcu_state = self.mcu_state.map(|(s, _)| format!("{s:?}"));
        v.mcu_state_reason = self.mcu_state.map(|(_, r)| format!("{r:?}"));
        v.estop_latched = self.estop_latched;
        v.current_run = self.active.as_ref().map(|a| a.id);
        v.progress = self.active.as_ref().map(ActiveRun::progress);
        v.queued.clone_from(&self.queued);
    }

    // ----- commands ------------------------------------------------------

    /// Take every link event already delivered. After a command's answer
    /// these are what the MCU said before answering: the answer's effect
    /// (e.g. the state after `EStopReset`) goes on top of them.
    fn drain_link_events(&mut self) {
        while let Ok(ev) = self.link_events.try_recv() {
            self.on_link_event(ev);
        }
    }

    pub(super) async fn on_command(&mut self, cmd: Command) {
        match cmd {
            Command::Abort { id, reply } => {
                let _ = reply.send(self.abort(id).await);
            }
            Command::EStop { reply } => {
                let result = self.estop().await;
                // The answer shows the bench as it is after the command.
                self.publish_view();
                let _ = reply.send(result);
            }
            Command::EStopReset { reply } => {
                let result = self.estop_reset().await;
                self.queue_changed();
                self.publish_view();
                let _ = reply.send(result);
            }
            Command::Shutdown { reply } => {
                let result = self.shutdown().await;
                self.publish_view();
                let _ = reply.send(result);
            }
        }
    }

    /// The daemon stops: queued runs and the running one end `interrupted`
    /// (never `failed` for the daemon's own shutdown), with their records.
    pub(super) async fn shutdown(&mut self) -> Result<(), ManagerError> {
        self.shutting_down = true;
        // With PostgreSQL the queued runs stay queued: they are the lab's.
        for id in self.store.queued_interrupted_by_stop().await? {
            let outcome = self.outcome_without_samples(
                RunState::Interrupted,
                "interrupted: the daemon shut down before the run started",
            );
            self.record_outcome(id, outcome);
        }
        let interrupted = "interrupted: the daemon shut down during the run";
        if let Some(active) = &mut self.active {
            active.host_end = Some((RunState::Interrupted, interrupted.to_owned()));
        }
        if self.active.is_some() {
            self.run_event(
                self.bench_time(),
                RunEventKind::Run,
                "the daemon is shutting down",
            );
            if self.connected {
                // Leave the bench in the safe state; a lost answer is no
                // reason to keep the daemon up.
                if let Err(e) = self.bench.abort().await {
                    tracing::warn!("abort at shutdown: {e}");
                }
            }
            self.drain_link_events();
            if self.active.is_some() {
                self.finish(RunState::Interrupted, Some(interrupted.to_owned()));
            }
        }
        self.record_pending().await;
        Ok(())
    }

    pub(super) async fn abort(&mut self, id: i64) -> Result<(), ManagerError> {
        let outcome = self.outcome_without_samples(RunState::Aborted, "aborted before it started");
        if self.store.abort_queued(id, &outcome).await? {
            self.broadcast_state(id, RunState::Aborted, outcome.reason);
            self.queue_changed();
            return Ok(());
        }
        match &mut self.active {
            Some(active) if active.id == id => {
                active.abort_requested = true;
                self.run_event(None, RunEventKind::Operator, "abort requested");
                // The abort must reach the MCU; its answer (the safe state)
                // comes as a state change and `RunFinished`.
                self.bench.abort().await?;
                Ok(())
            }
            _ => match self.store.get_run(id).await? {
                Some(run) if run.state == RunState::Running => Err(ManagerError::OnOtherBench(
                    id,
                    run.bench_id.unwrap_or_default(),
                )),
                Some(run) => Err(ManagerError::AlreadyFinished(id, run.state)),
                None => Err(ManagerError::NotFound(id)),
            },
        }
    }

    pub(super) async fn estop(&mut self) -> Result<(), ManagerError> {
        if !self.connected {
            return Err(ManagerError::NotConnected);
        }
        if let Some(active) = &mut self.active {
            active.estop_requested = true;
        }
        self.run_event(None, RunEventKind::Operator, "e-stop");
        let answer = self.bench.estop().await;
        self.drain_link_events();
        answer?;
        // Acknowledged: the MCU is latched (its state change follows).
        self.estop_latched = true;
        self.mcu_state = Some((BenchState::EStopLatched, Reason::EStop));
        Ok(())
    }

    pub(super) async fn estop_reset(&mut self) -> Result<(), ManagerError> {
        if !self.connected {
            return Err(ManagerError::NotConnected);
        }
        let answer = self.bench.estop_reset().await;
        self.drain_link_events();
        answer?;
        // Acknowledged: the MCU is Disarmed (its state change follows).
        self.estop_latched = false;
        self.mcu_state = Some((BenchState::Disarmed, Reason::EStopReset));
        self.bus_event(None, "e-stop reset".into());
        Ok(())
    }

    // ----- link events ---------------------------------------------------

    pub(super) fn on_link_event(&mut self, ev: LinkEvent) {
        match ev {
            LinkEvent::Connected(hello) => {
                self.connected = true;
                self.latch_known = false;
                self.queue_changed();
                let _ = self.bus.send(DaemonEvent::Link {
                    connected: true,
                    state: LinkState::Connected,
                    text: format!("{} {}", hello.firmware_name, hello.firmware_version),
                });
            }
            LinkEvent::Liveness { state, silent_ms } => {
                let text = if state == LinkState::Stale {
                    format!("link stale: no answer from the MCU for {silent_ms} ms")
                } else {
                    format!("link answering again after {silent_ms} ms")
                };
                let _ = self.bus.send(DaemonEvent::Link {
                    connected: state == LinkState::Connected,
                    state,
                    text: text.clone(),
                });
                if self.active.is_some() {
                    self.run_event(self.bench_time(), RunEventKind::Link, &text);
                }
            }
            LinkEvent::Disconnected(reason) => {
                self.connected = false;
                self.mcu_state = None;
                let _ = self.bus.send(DaemonEvent::Link {
                    connected: false,
                    state: LinkState::Disconnected,
                    text: reason.to_string(),
                });
                if self.active.is_some() {
                    let why = if reason.is_mcu_gone() {
                        reason.to_string()
                    } else {
                        format!("link lost: {reason}")
                    };
                    self.run_event(self.bench_time(), RunEventKind::Link, &why);
                    self.finish(RunState::Failed, Some(why));
                }
            }
            LinkEvent::Message(msg, received) => self.on_message(msg, received),
        }
    }

    pub(super) fn on_message(&mut self, msg: McuToHost, received: Instant) {
        self.settle_fault_safety(&msg);
        match msg {
            McuToHost::Telemetry(t) => self.on_telemetry(&t, received),
            McuToHost::State(sc) => self.on_state(sc.state, sc.reason),
            McuToHost::Fault(f) => self.on_fault(f.reason, f.detail),
            McuToHost::RunFinished { samples, reason } => {
                let Some(active) = &mut self.active else {
                    return;
                };
                if active.phase == Phase::Starting && reason == Reason::None {
                    return;
                }
                active.mcu_reported_samples = Some(u64::from(samples));
                let text = format!("run finished: {reason:?}, {samples} samples sent");
                self.run_event(self.bench_time(), RunEventKind::Run, &text);
                let (state, why) = self.end_of_run(reason);
                self.finish(state, why);
            }
            McuToHost::Log { level, text } => {
                self.run_event(
                    self.bench_time(),
                    RunEventKind::Log,
                    &format!("{level:?}: {text}"),
                );
            }
            McuToHost::PlantReport(report) => {
                if let Some(a) = &mut self.active {
                    a.acc.set_plant_report(&report);
                }
            }
            McuToHost::HelloReply(_)
            | McuToHost::Ack { .. }
            | McuToHost::Nack { .. }
            | McuToHost::ChunkAck { .. } => {}
        }
    }

    /// A fault the MCU reports. During a run it fails the run with the
    /// fault in words — whether the MCU entered its safe state or not. The
    /// SPEC orders `Fault` then `State(SafeState)`: whether the MCU went
    /// safe is decided by the next frame that says ([`Self::settle_fault_safety`]).
    fn on_fault(&mut self, reason: Reason, detail: i32) {
        let words = fault_words(reason, detail);
        self.run_event(
            self.bench_time(),
            RunEventKind::Fault,
            &format!("MCU fault: {words}"),
        );
        let safe = matches!(
            self.mcu_state,
            Some((BenchState::SafeState | BenchState::EStopLatched, _))
        );
        let Some(a) = &mut self.active else {
            return;
        };
        if a.fault.is_none() {
            a.fault = Some(RunFault {
                reason,
                detail,
                words,
            });
        }
        if !safe && a.terminal.is_none() {
            a.fault_awaits_safe_state = true;
        }
    }

    /// After a fault, the next frame that tells: `State(SafeState)` (or
    /// `EStopLatched`) — the MCU went safe as the SPEC orders; anything
    /// else (telemetry, another state, a log, the run's end) — it did not,
    /// and the host aborts the run (the MCU's `Abort` is its way to the
    /// safe state). Answers to commands do not tell.
    fn settle_fault_safety(&mut self, msg: &McuToHost) {
        let Some(a) = &mut self.active else {
            return;
        };
        if !a.fault_awaits_safe_state {
            return;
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
            | McuToHost::PlantReport(_) => return,
            McuToHost::Telemetry(_) | McuToHost::Log { .. } | McuToHost::RunFinished { .. } => {
                false
            }
        };
        a.fault_awaits_safe_state = false;
        if went_safe {
            return;
        }
        let bench = self.bench.clone();
        let id = a.id;
        tokio::spawn(async move {
            if let Err(e) = bench.abort().await {
                tracing::warn!(run = id, "abort after an MCU fault: {e}");
            }
        });
        self.run_event(
            self.bench_time(),
            RunEventKind::Run,
            "the MCU reported a fault without entering its safe state: aborting the run",
        );
    }

    pub(super) fn bench_time(&self) -> Option<u64> {
        self.active.as_ref().and_then(ActiveRun::bench_time)
    }

    pub(super) fn on_state(&mut self, state: BenchState, reason: Reason) {
        self.mcu_state = Some((state, reason));
        match state {
            BenchState::EStopLatched => self.estop_latched = true,
            BenchState::Disarmed if reason == Reason::EStopReset => self.estop_latched = false,
            _ => {}
        }
        let text = format!("MCU state {state:?} ({reason:?})");
        self.run_event(self.bench_time(), RunEventKind::State, &text);
        let Some(active) = &mut self.active else {
            return;
        };
        match state {
            BenchState::Running => active.phase = Phase::Running,
            BenchState::SafeState | BenchState::EStopLatched | BenchState::Disarmed
                if active.phase == Phase::Running =>
            {
                // The first terminal state says how the run ended (an e-stop
                // quickly reset is still an e-stop).
                active.terminal.get_or_insert(reason);
                active.ending_since.get_or_insert_with(Instant::now);
            }
            _ => {}
        }
    }

    pub(super) fn on_telemetry(&mut self, t: &Telemetry, received: Instant) {
        let flags = StateFlags(t.flags);
        // After a (re)connect the latch is learnt from the first sample;
        // from then on from the state changes (a sample queued before an
        // `EStopReset` must not latch it again).
        if !self.latch_known {
            self.estop_latched = flags.contains(StateFlags::ESTOP_LATCHED);
            self.latch_known = true;
        }
        let Some(active) = &mut self.active else {
            return;
        };
        // The run's samples are exactly those flagged RUNNING (between
        // `Start` and `RunFinished`), as in `ankle-emulator simulate`.
        if !flags.contains(StateFlags::RUNNING) {
            return;
        }
        active.phase = Phase::Running;
        // The wire's arrival stamp: a frame taken late is not news of now.
        active.last_telemetry = active.last_telemetry.max(received);
        active.push_frame(t, received, &self.bus);
        crate::metrics::samples_ingested(1);
        let violations = active.accounting.stats().rate_violations;
        if violations > active.rate_reported && active.rate_reported == 0 {
            active.rate_reported = violations;
            let period_us = sample_period_us(
                &active.plan.configure,
                self.bench.health().firmware.as_ref(),
            );
            let text = format!(
                "protocol violation: telemetry faster than the configured rate (one sample per {period_us} µs)"
            );
            self.run_event(Some(t.mcu_time_us), RunEventKind::Protocol, &text);
            return;
        }
        let elapsed_s = active.elapsed_s();
        while active
            .timed_faults
            .front()
            .is_some_and(|(at_s, _)| *at_s <= elapsed_s)
        {
            if let Some((at_s, fault)) = active.timed_faults.pop_front() {
                let id = active.id;
                let bench = self.bench.clone();
                tokio::spawn(async move {
                    if let Err(e) = bench.inject_fault(fault).await {
                        tracing::warn!(run = id, "fault at {at_s} s not sent: {e}");
                    }
                });
                let text = format!("fault injected at {at_s} s: {fault:?}");
                self.run_event(Some(t.mcu_time_us), RunEventKind::Fault, &text);
                return;
            }
        }
    }

    /// The run's final state and reason for the MCU's end-of-run `reason`.
    pub(super) async fn on_tick(&mut self) {
        if self.active.is_some()
            && let Err(full) = self.disk.check()
        {
            // Everything recorded so far stays; the bench goes safe.
            let why = full.to_string();
            self.run_event(self.bench_time(), RunEventKind::Run, &why);
            if let Some(active) = &mut self.active {
                active.host_end = Some((RunState::Failed, why.clone()));
            }
            if self.connected
                && let Err(e) = self.bench.abort().await
            {
                tracing::warn!("abort on a full disk: {e}");
            }
            self.drain_link_events();
            if self.active.is_some() {
                self.finish(RunState::Failed, Some(why));
            }
            return;
        }
        if let Some(active) = &mut self.active {
            active.flush_observers();
            active.flush_events(&self.store).await;
            if active.last_link_report.elapsed() >= Duration::from_millis(100) {
                active.last_link_report = Instant::now();
                let health = self.bench.health();
                let bench = active.first_mcu_us.map(|_| active.last_mcu_us);
                for o in &mut active.observers {
                    o.on_link(bench, &health);
                }
            }
            let ended_quietly = active
                .ending_since
                .is_some_and(|since| since.elapsed() >= END_GRACE);
            let silent = !ended_quietly && active.last_telemetry.elapsed() >= TELEMETRY_SILENCE;
            if silent {
                self.check_silence();
                return;
            }
            if ended_quietly {
                let terminal = active.terminal;
                let (state, why) = match terminal {
                    Some(reason) => self.end_of_run(reason),
                    None => self.end_of_run(Reason::TrajectoryDone),
                };
                let text = match terminal {
                    Some(r) => {
                        format!("no end-of-run report from the MCU; closed after its {r:?}")
                    }
                    None => "no end-of-run report from the MCU; closed after the trajectory's end"
                        .to_owned(),
                };
                self.run_event(self.bench_time(), RunEventKind::Run, &text);
                self.finish(state, why);
            } else {
                active.silent_since = None;
            }
        }
    }

    /// The newest sample the actor took came off the wire
    /// [`TELEMETRY_SILENCE`] ago. That alone is no evidence of a silent
    /// bench: the actor may be behind the frames the link delivered (store
    /// writes under load). Take every frame the link has handed over (their
    /// arrival stamps are the link thread's); if the silence stays for
    /// [`SILENCE_CONFIRM`] with the link's deliveries taken at every tick, no
    /// sample came off the wire: the run fails.
    fn check_silence(&mut self) {
        self.drain_link_events();
        let Some(active) = &mut self.active else {
            return; // what the link delivered ended the run
        };
        if active.last_telemetry.elapsed() < TELEMETRY_SILENCE {
            active.silent_since = None;
            return;
        }
        let since = *active.silent_since.get_or_insert_with(Instant::now);
        if since.elapsed() < SILENCE_CONFIRM {
            return;
        }
        let silent_ms = active.last_telemetry.elapsed().as_millis();
        let why = format!(
            "no telemetry from the bench for {} s",
            TELEMETRY_SILENCE.as_secs()
        );
        let link = self.bench.health();
        let text = format!(
            "{why} (the last sample came off the wire {silent_ms} ms ago; link {:?}, {} frames received)",
            link.state, link.counters.rx_frames
        );
        self.run_event(self.bench_time(), RunEventKind::Run, &text);
        self.finish(RunState::Failed, Some(why));
    }

    /// After a run that ended abnormally (the host's timeout or silence, a
    /// failed set-up, a fault, an abort, link loss) the MCU may still be
    /// running it, stopping, armed or in its safe state, and the next run's
    /// `Configure`/`Stop` would be refused. `Abort` (Armed, Running,
    /// Stopping → SafeState; refused `BadState` when already Disarmed or
    /// safe) then `Stop` (SafeState → Disarmed; refused when already
    /// Disarmed) bring it to `Disarmed` (protocol/SPEC.md §6.1). What the MCU
    /// sent before the answers (the old run's tail) is taken with no run
    /// active, so none of it reaches the next run. Returns what was done.
    pub(super) async fn bring_bench_to_known_state(&mut self) -> Result<String, BenchError> {
        fn said(
            answer: Result<(), BenchError>,
            done: &'static str,
            refused: &'static str,
        ) -> Result<&'static str, BenchError> {
            match answer {
                Ok(()) => Ok(done),
                Err(e) if e.nack_code() == Some(ErrorCode::BadState) => Ok(refused),
                Err(e) => Err(e),
            }
        }
        let before = self.mcu_state.map(|(s, _)| s);
        // The MCU said it is safe or disarmed: an `Abort` it must refuse is
        // not sent.
        let abort = if matches!(before, Some(BenchState::SafeState | BenchState::Disarmed)) {
            "no Abort (the MCU reported it is safe or disarmed)"
        } else {
            let abort = said(
                self.bench.abort().await,
                "Abort → SafeState",
                "Abort refused (already safe or disarmed)",
            );
            self.drain_link_events();
            abort?
        };
        let stop = said(
            self.bench.stop().await,
            "Stop → Disarmed",
            "Stop refused (already disarmed)",
        );
        self.drain_link_events();
        let stop = stop?;
        let before = before.map_or_else(|| "unknown".to_owned(), |s| format!("{s:?}"));
        Ok(format!(
            "bench brought back to a known state after the abnormal end (MCU was {before}): {abort}, {stop}"
        ))
    }

    /// Before a claim: bring the bench back after an abnormal end, and
    /// record it in that run's log. `false` when it could not be done (the
    /// next look at the queue tries again).
    async fn resync_if_due(&mut self) -> bool {
        let Some(id) = self.resync_due else {
            return true;
        };
        let (done, text) = match self.bring_bench_to_known_state().await {
            Ok(text) => (true, text),
            Err(e) => (
                false,
                format!(
                    "could not bring the bench back to a known state after the abnormal end: {e} (tried again before the next run)"
                ),
            ),
        };
        if done {
            self.resync_due = None;
            tracing::info!(run = id, "{text}");
        } else {
            tracing::warn!(run = id, "{text}");
        }
        self.bus_event(None, text.clone());
        let event = RunEvent {
            at: now_rfc3339(),
            bench_time_us: None,
            kind: RunEventKind::Bench,
            text,
        };
        if let Err(e) = self.store.append_events(id, &[event]).await {
            tracing::error!(run = id, "cannot record events: {e}");
        }
        done
    }

    /// When the queue may have changed: refresh the view of it, and if the
    /// bench is connected and free claim the next run and start it.
    pub(super) async fn start_next_if_idle(&mut self) {
        if self.shutting_down {
            return;
        }
        let idle = self.active.is_none() && self.connected && !self.estop_latched;
        if idle && self.claim_due {
            self.claim_due = false;
            self.queue_view_due = true;
            if !self.resync_if_due().await {
                return;
            }
            if self.active.is_some() || !self.connected || self.estop_latched {
                return; // what the MCU said meanwhile changed the picture
            }
            match self.store.claim_next(&self.serves).await {
                Ok(Some(claimed)) => {
                    // Another may be waiting: look again when this one ends.
                    self.claim_due = true;
                    self.start_claimed(claimed).await;
                    self.record_pending().await;
                }
                Ok(None) => {}
                Err(e) => tracing::error!("cannot claim the next run: {e}"),
            }
        }
        if self.queue_view_due {
            self.queue_view_due = false;
            match self.store.queue_for_bench(&self.serves).await {
                Ok(ids) => self.queued = ids,
                Err(e) => tracing::warn!("cannot read the queue: {e}"),
            }
        }
    }

    /// Plan a claimed run (its request was validated at submission) and start it.
    async fn start_claimed(&mut self, c: Claimed) {
        self.broadcast_state(c.id, RunState::Running, None);
        let queued_ms = match self.store.get_run(c.id).await {
            Ok(Some(run)) => chrono::DateTime::parse_from_rfc3339(&run.created_at)
                .ok()
                .map(|t| crate::store::now_ms() - t.timestamp_millis()),
            _ => None,
        };
        let spans = RunSpans::claimed(c.id, self.store.bench_id(), queued_ms);
        match build_plan(&self.profiles, &self.plan_options, c.request) {
            Ok((request, plan)) => {
                self.start(Queued {
                    id: c.id,
                    request,
                    plan: Box::new(plan),
                    spans,
                })
                .await;
            }
            Err(e) => {
                let outcome = self.outcome_without_samples(
                    RunState::Failed,
                    &format!("the request cannot be planned on this bench: {e}"),
                );
                self.record_outcome(c.id, outcome);
            }
        }
    }

    // ----- starting and finishing ---------------------------------------

    pub(super) async fn start(&mut self, q: Queued) {
        let inputs = run_inputs(&q.request, &q.plan);
        let writer = match SampleWriter::create(&self.store.samples_path(q.id), &inputs) {
            Ok(w) => w,
            Err(e) => {
                let outcome = self.outcome_without_samples(
                    RunState::Failed,
                    &format!("cannot create the samples file: {e}"),
                );
                self.record_outcome(q.id, outcome);
                return;
            }
        };
        let start = RunStart {
            run_id: q.id,
            request: q.request.clone(),
            configure: q.plan.configure,
            runs_dir: self.store.data_dir().join("runs"),
        };
        let mut observers: Vec<Box<dyn RunObserver>> =
            self.observers.iter().flat_map(|f| f(&start)).collect();
        for o in &mut observers {
            o.on_run_start(&start);
        }
        let timed_faults: VecDeque<(f64, FaultInjection)> =
            q.plan.faults_timed.iter().copied().collect();
        let period_us = sample_period_us(&q.plan.configure, self.bench.health().firmware.as_ref());
        self.active = Some(ActiveRun {
            id: q.id,
            request: q.request,
            plan: q.plan,
            phase: Phase::Starting,
            accounting: SampleAccounting::default().with_period_us(period_us),
            acc: MetricsAccumulator::default(),
            writer,
            started: Instant::now(),
            first_mcu_us: None,
            last_mcu_us: 0,
            link_at_start: self.bench.health().counters,
            observers,
            batch: Vec::new(),
            events: Default::default(),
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
            spans: q.spans,
        });
        self.run_event(None, RunEventKind::Run, "started on the bench");
        let (plan, mut spans) = match self.active.as_mut() {
            Some(a) => (
                a.plan.clone(),
                std::mem::replace(&mut a.spans, RunSpans::detached()),
            ),
            None => return,
        };
        let result = set_up_and_start(&self.bench, &plan, &mut spans).await;
        if let Some(a) = self.active.as_mut() {
            a.spans = spans;
        }
        match result {
            Ok(started) => {
                if let Some(a) = self.active.as_mut() {
                    a.stream = started.stream;
                    // Silence counts from the `Start`, however long the set-up took.
                    a.last_telemetry = a.last_telemetry.max(Instant::now());
                }
                for f in started.injected {
                    self.run_event(None, RunEventKind::Fault, &format!("fault injected: {f:?}"));
                }
            }
            Err(e) => {
                let why = e.to_string();
                self.run_event(None, RunEventKind::Run, &why);
                self.finish(RunState::Failed, Some(why));
            }
        }
    }

    // ----- events --------------------------------------------------------

    pub(super) fn broadcast_state(&self, run_id: i64, state: RunState, reason: Option<String>) {
        let _ = self.bus.send(DaemonEvent::RunState {
            run_id,
            state,
            reason,
        });
    }

    pub(super) fn bus_event(&self, bench_time_us: Option<u64>, text: String) {
        let _ = self.bus.send(DaemonEvent::Bench {
            run_id: self.active.as_ref().map(|a| a.id),
            bench_time_us,
            text,
        });
    }

    /// Record an event in the current run's log (if any) and publish it.
    /// The log is written in batches (one transaction per [`EVENT_BATCH`]
    /// events or per tick).
    pub(super) fn run_event(&mut self, bench_time_us: Option<u64>, kind: RunEventKind, text: &str) {
        self.bus_event(bench_time_us, text.to_owned());
        let Some(active) = &mut self.active else {
            return;
        };
        active.flush_observers();
        for o in &mut active.observers {
            o.on_event(bench_time_us, kind, text);
        }
        active.events.push(RunEvent {
            at: now_rfc3339(),
            bench_time_us,
            kind,
            text: text.to_owned(),
        });
    }
}
