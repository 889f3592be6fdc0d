//! The run manager's actor: a single task owns the bench. It consumes the
//! link's events in order, takes the handle's commands (abort, e-stop),
//! claims the next queued run from the store when the bench is connected
//! and free (its part of the queue is [`RunQueue`]) and starts it (through
//! [`super::sequence`]), takes each sample of the running run into its
//! [`ActiveRun`], and ends it through [`super::finish`] ([`Endings`]).
//!
//! Its state is in parts that own their fields: the queue ([`RunQueue`]),
//! what is known of the MCU ([`McuTracker`]), the run on the bench
//! ([`ActiveRun`]) and the runs ended but not yet recorded ([`Endings`]);
//! beside them the services it uses (the store, the profiles, the link's
//! client, the event bus, the observers, the published view, the disk
//! guard). The handlers are synchronous; what they record (a run's end,
//! its event log) is written by the loop right after, before the next run
//! can start and before the end is announced.

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use tokio::sync::Notify;

use ankle_protocol::{
    BenchState, ErrorCode, FaultInjection, McuToHost, Reason, StateFlags, Telemetry,
};
use tokio::sync::mpsc;

use super::active::ActiveRun;
use super::commands::{BenchView, Command, ManagerError};
use super::finish::{Endings, announce, end_of_run, outcome_without_samples};
use super::mcu::McuTracker;
use super::plan::{PlanOptions, Planning, ProfileCatalog, RunPlan, build_plan, run_inputs};
use super::queue::RunQueue;
use super::rules::{TELEMETRY_SILENCE, fault_words, sample_period_us};
use super::sequence::set_up_and_start;
use super::spans::RunSpans;
use crate::events::{DaemonEvent, EventBus};
use crate::link::{BenchClient, BenchError, LinkEvent, LinkHandle, LinkState};
use crate::observer::{ObserverFactory, RunObserver, RunStart};
use crate::record::{RunEvent, RunEventKind, RunRequest, RunState};
use crate::store::disk::DiskGuard;
use crate::store::lab::Claimed;
use crate::store::{SampleWriter, Store, now_rfc3339};

/// A claimed run, planned, on its way to the bench.
struct Queued {
    id: i64,
    request: RunRequest,
    plan: Box<RunPlan>,
    /// Its trace spans (the `queued` phase is over).
    spans: RunSpans,
}

pub(super) struct BenchActor {
    // The services.
    store: Arc<Store>,
    profiles: Arc<ProfileCatalog>,
    plan_options: Arc<PlanOptions>,
    bench: BenchClient,
    link_events: mpsc::Receiver<LinkEvent>,
    bus: EventBus,
    observers: Vec<ObserverFactory>,
    view: Arc<Mutex<BenchView>>,
    /// Free space of the data directory, checked before and during runs.
    disk: Arc<DiskGuard>,
    // The parts.
    queue: RunQueue,
    mcu: McuTracker,
    active: Option<ActiveRun>,
    endings: Endings,
    /// The daemon is stopping: nothing starts any more.
    shutting_down: bool,
}

impl BenchActor {
    /// The actor of a bench on `link`, not started ([`BenchActor::run`]).
    pub(super) fn new(
        store: Arc<Store>,
        link: LinkHandle,
        link_events: mpsc::Receiver<LinkEvent>,
        bus: EventBus,
        observers: Vec<ObserverFactory>,
        disk: Arc<DiskGuard>,
        planning: Planning,
    ) -> Self {
        Self {
            store,
            profiles: planning.profiles,
            plan_options: planning.options,
            bench: BenchClient::new(link),
            link_events,
            bus,
            observers,
            view: Arc::new(Mutex::new(BenchView::default())),
            disk,
            queue: RunQueue::new(planning.serves),
            mcu: McuTracker::default(),
            active: None,
            endings: Endings::default(),
            shutting_down: false,
        }
    }

    /// The view it publishes.
    pub(super) fn view(&self) -> Arc<Mutex<BenchView>> {
        self.view.clone()
    }

    /// The wake-up of its queue.
    pub(super) fn wake(&self) -> Arc<Notify> {
        self.queue.wake().clone()
    }

    pub(super) async fn run(mut self, mut commands: mpsc::Receiver<Command>) {
        let mut tick = tokio::time::interval(Duration::from_millis(50));
        tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        let wake = self.wake();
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
            self.queue.recheck_if_due();
            self.record_pending().await;
            self.start_next_if_idle().await;
            self.publish_view();
        }
    }

    fn queue_changed(&mut self) {
        self.queue.changed();
    }

    /// Write what the handlers decided: a full batch of the running run's
    /// events, then every run's end (its remaining events, its outcome),
    /// each announced once recorded.
    async fn record_pending(&mut self) {
        if let Some(active) = &mut self.active
            && active.events_batch_full()
        {
            active.flush_events(&self.store).await;
        }
        if self.endings.record(&self.store, &self.bus).await {
            self.queue_changed();
        }
    }

    fn publish_view(&self) {
        let mut v = self.view.lock().unwrap_or_else(|e| e.into_inner());
        self.mcu.fill_view(&mut v);
        v.current_run = self.active.as_ref().map(ActiveRun::id);
        v.progress = self.active.as_ref().map(ActiveRun::progress);
        v.queued.clear();
        v.queued.extend_from_slice(self.queue.queued());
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

    async fn on_command(&mut self, cmd: Command) {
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
    async fn shutdown(&mut self) -> Result<(), ManagerError> {
        self.shutting_down = true;
        // With PostgreSQL the queued runs stay queued: they are the lab's.
        for id in self.store.queued_interrupted_by_stop().await? {
            let outcome = outcome_without_samples(
                RunState::Interrupted,
                "interrupted: the daemon shut down before the run started",
            );
            self.endings.push(id, outcome);
        }
        let interrupted = "interrupted: the daemon shut down during the run";
        if let Some(active) = &mut self.active {
            active.end_by_host(RunState::Interrupted, interrupted.to_owned());
        }
        if self.active.is_some() {
            self.run_event(
                self.bench_time(),
                RunEventKind::Run,
                "the daemon is shutting down",
            );
            if self.mcu.connected() {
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

    async fn abort(&mut self, id: i64) -> Result<(), ManagerError> {
        let outcome = outcome_without_samples(RunState::Aborted, "aborted before it started");
        if self.store.abort_queued(id, &outcome).await? {
            self.broadcast_state(id, RunState::Aborted, outcome.reason);
            self.queue_changed();
            return Ok(());
        }
        match &mut self.active {
            Some(active) if active.id() == id => {
                active.request_abort();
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

    async fn estop(&mut self) -> Result<(), ManagerError> {
        if !self.mcu.connected() {
            return Err(ManagerError::NotConnected);
        }
        if let Some(active) = &mut self.active {
            active.request_estop();
        }
        self.run_event(None, RunEventKind::Operator, "e-stop");
        let answer = self.bench.estop().await;
        self.drain_link_events();
        answer?;
        self.mcu.estop_acknowledged();
        Ok(())
    }

    async fn estop_reset(&mut self) -> Result<(), ManagerError> {
        if !self.mcu.connected() {
            return Err(ManagerError::NotConnected);
        }
        let answer = self.bench.estop_reset().await;
        self.drain_link_events();
        answer?;
        self.mcu.estop_reset_acknowledged();
        self.bus_event(None, "e-stop reset".into());
        Ok(())
    }

    // ----- link events ---------------------------------------------------

    fn on_link_event(&mut self, ev: LinkEvent) {
        match ev {
            LinkEvent::Connected(hello) => {
                self.mcu.on_connected();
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
                self.mcu.on_disconnected();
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

    fn on_message(&mut self, msg: McuToHost, received: Instant) {
        self.settle_fault_safety(&msg);
        match msg {
            McuToHost::Telemetry(t) => self.on_telemetry(&t, received),
            McuToHost::State(sc) => self.on_state(sc.state, sc.reason),
            McuToHost::Fault(f) => self.on_fault(f.reason, f.detail),
            McuToHost::RunFinished { samples, reason } => {
                let Some(active) = &mut self.active else {
                    return;
                };
                if !active.mcu_finished(reason, samples) {
                    return;
                }
                let text = format!("run finished: {reason:?}, {samples} samples sent");
                self.run_event(self.bench_time(), RunEventKind::Run, &text);
                let (state, why) = end_of_run(self.active.as_ref(), reason);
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
                    a.on_plant_report(&report);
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
        let safe = self.mcu.is_safe();
        if let Some(a) = &mut self.active {
            a.on_fault(words, safe);
        }
    }

    /// After a fault, the next frame that tells whether the MCU went safe
    /// ([`ActiveRun::fault_left_unsafe`]); when it did not, the host aborts
    /// the run (the MCU's `Abort` is its way to the safe state).
    fn settle_fault_safety(&mut self, msg: &McuToHost) {
        let Some(a) = &mut self.active else {
            return;
        };
        if !a.fault_left_unsafe(msg) {
            return;
        }
        let bench = self.bench.clone();
        let id = a.id();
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

    fn bench_time(&self) -> Option<u64> {
        self.active.as_ref().and_then(ActiveRun::bench_time)
    }

    fn on_state(&mut self, state: BenchState, reason: Reason) {
        self.mcu.on_state(state, reason);
        let text = format!("MCU state {state:?} ({reason:?})");
        self.run_event(self.bench_time(), RunEventKind::State, &text);
        if let Some(active) = &mut self.active {
            active.on_mcu_state(state, reason);
        }
    }

    fn on_telemetry(&mut self, t: &Telemetry, received: Instant) {
        self.mcu.on_telemetry_flags(StateFlags(t.flags));
        let Some(active) = &mut self.active else {
            return;
        };
        if !active.on_telemetry(t, received, &self.bus) {
            return;
        }
        crate::metrics::samples_ingested(1);
        if active.new_rate_violation() {
            let period_us = sample_period_us(
                &active.plan().configure,
                self.bench.health().firmware.as_ref(),
            );
            let text = format!(
                "protocol violation: telemetry faster than the configured rate (one sample per {period_us} µs)"
            );
            self.run_event(Some(t.mcu_time_us), RunEventKind::Protocol, &text);
            return;
        }
        if let Some((at_s, fault)) = active.due_fault() {
            let id = active.id();
            let bench = self.bench.clone();
            tokio::spawn(async move {
                if let Err(e) = bench.inject_fault(fault).await {
                    tracing::warn!(run = id, "fault at {at_s} s not sent: {e}");
                }
            });
            let text = format!("fault injected at {at_s} s: {fault:?}");
            self.run_event(Some(t.mcu_time_us), RunEventKind::Fault, &text);
        }
    }

    /// Every 50 ms: the disk, the run's batches and link report, its
    /// silence or its quiet end.
    async fn on_tick(&mut self) {
        if self.active.is_some()
            && let Err(full) = self.disk.check()
        {
            // Everything recorded so far stays; the bench goes safe.
            let why = full.to_string();
            self.run_event(self.bench_time(), RunEventKind::Run, &why);
            if let Some(active) = &mut self.active {
                active.end_by_host(RunState::Failed, why.clone());
            }
            if self.mcu.connected()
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
            if active.link_report_due() {
                active.report_link(&self.bench.health());
            }
            let ended_quietly = active.ended_quietly();
            let silent = !ended_quietly && active.looks_silent();
            if silent {
                self.check_silence();
                return;
            }
            if ended_quietly {
                let terminal = active.terminal();
                let (state, why) = match terminal {
                    Some(reason) => end_of_run(self.active.as_ref(), reason),
                    None => end_of_run(self.active.as_ref(), Reason::TrajectoryDone),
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
                active.clear_silence();
            }
        }
    }

    /// The newest sample the actor took came off the wire
    /// [`TELEMETRY_SILENCE`] ago. That alone is no evidence of a silent
    /// bench: the actor may be behind the frames the link delivered (store
    /// writes under load). Take every frame the link has handed over (their
    /// arrival stamps are the link thread's); if the silence stays for
    /// [`super::rules::SILENCE_CONFIRM`] with the link's deliveries taken at every tick, no
    /// sample came off the wire: the run fails.
    fn check_silence(&mut self) {
        self.drain_link_events();
        let Some(active) = &mut self.active else {
            return; // what the link delivered ended the run
        };
        let Some(silent_ms) = active.silence_confirmed() else {
            return;
        };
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
    async fn bring_bench_to_known_state(&mut self) -> Result<String, BenchError> {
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
        let before = self.mcu.state();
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
        let Some(id) = self.mcu.resync_due() else {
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
            self.mcu.resynced();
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
    async fn start_next_if_idle(&mut self) {
        if self.shutting_down {
            return;
        }
        let idle = self.active.is_none() && self.mcu.can_start();
        if idle && self.queue.take_claim() {
            if !self.resync_if_due().await {
                return;
            }
            if self.active.is_some() || !self.mcu.can_start() {
                return; // what the MCU said meanwhile changed the picture
            }
            match self.queue.claim_next(&self.store).await {
                Ok(Some(claimed)) => {
                    // Another may be waiting: look again when this one ends.
                    self.queue.claim_again();
                    self.start_claimed(claimed).await;
                    self.record_pending().await;
                }
                Ok(None) => {}
                Err(e) => tracing::error!("cannot claim the next run: {e}"),
            }
        }
        self.queue.refresh_view(&self.store).await;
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
                let outcome = outcome_without_samples(
                    RunState::Failed,
                    &format!("the request cannot be planned on this bench: {e}"),
                );
                self.endings.push(c.id, outcome);
            }
        }
    }

    // ----- starting and finishing ---------------------------------------

    async fn start(&mut self, q: Queued) {
        let inputs = run_inputs(&q.request, &q.plan);
        let writer = match SampleWriter::create(&self.store.samples_path(q.id), &inputs) {
            Ok(w) => w,
            Err(e) => {
                let outcome = outcome_without_samples(
                    RunState::Failed,
                    &format!("cannot create the samples file: {e}"),
                );
                self.endings.push(q.id, outcome);
                return;
            }
        };
        let start = RunStart {
            run_id: q.id,
            request: q.request,
            configure: q.plan.configure,
            runs_dir: self.store.data_dir().join("runs"),
        };
        let mut observers: Vec<Box<dyn RunObserver>> =
            self.observers.iter().flat_map(|f| f(&start)).collect();
        for o in &mut observers {
            o.on_run_start(&start);
        }
        let period_us = sample_period_us(&q.plan.configure, self.bench.health().firmware.as_ref());
        self.active = Some(ActiveRun::new(
            q.id,
            q.plan,
            q.spans,
            writer,
            observers,
            period_us,
            self.bench.health().counters,
        ));
        self.run_event(None, RunEventKind::Run, "started on the bench");
        let (plan, mut spans) = match self.active.as_mut() {
            Some(a) => (a.plan().clone(), a.take_spans()),
            None => return,
        };
        let result = set_up_and_start(&self.bench, &plan, &mut spans).await;
        if let Some(a) = self.active.as_mut() {
            a.put_spans(spans);
        }
        match result {
            Ok(started) => {
                if let Some(a) = self.active.as_mut() {
                    // Silence counts from the `Start`, however long the set-up took.
                    a.started(started.stream);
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

    fn broadcast_state(&self, run_id: i64, state: RunState, reason: Option<String>) {
        announce(&self.bus, run_id, state, reason);
    }

    /// End the run on the bench with `state` ([`Endings::close`]): the
    /// bench stops corrupting the link if the run injected faults, and
    /// after an end other than the trajectory's it is brought back to a
    /// known state before the next claim.
    fn finish(&mut self, state: RunState, reason: Option<String>) {
        let Some(active) = self.active.take() else {
            return;
        };
        let closed = self
            .endings
            .close(active, state, reason, &self.bench, &self.bus);
        if closed.faults_injected && self.mcu.connected() {
            // Stop corrupting the link now rather than at the next run's set-up.
            let bench = self.bench.clone();
            tokio::spawn(async move {
                let _ = bench.inject_fault(FaultInjection::ClearFaults).await;
            });
        }
        // Ended other than by the trajectory's end: the MCU may still be
        // running it, stopping, armed or safe — it is brought back to
        // `Disarmed` before the next run is claimed.
        if state != RunState::Completed {
            self.mcu.resync_after(closed.id);
        }
    }

    fn bus_event(&self, bench_time_us: Option<u64>, text: String) {
        let _ = self.bus.send(DaemonEvent::Bench {
            run_id: self.active.as_ref().map(ActiveRun::id),
            bench_time_us,
            text,
        });
    }

    /// Record an event in the current run's log (if any) and publish it.
    /// The log is written in batches (one transaction per full batch of
    /// events or per tick).
    fn run_event(&mut self, bench_time_us: Option<u64>, kind: RunEventKind, text: &str) {
        self.bus_event(bench_time_us, text.to_owned());
        let Some(active) = &mut self.active else {
            return;
        };
        active.log_event(bench_time_us, kind, text);
    }
}
