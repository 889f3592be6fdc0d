//! The run manager: one bench, one run at a time, a FIFO queue.
//!
//! A single task owns the bench: it consumes the link's events in order,
//! takes commands from the HTTP layer (submit, abort, e-stop), starts the
//! next queued run when the bench is connected and free, and records each
//! run — samples to CSV, metrics, event log, measurements, verdict.
//!
//! States: `queued → running → completed | failed | aborted` (and
//! `interrupted`, given by the store at the next start to a run the daemon
//! did not finish). A run ends on the MCU's `RunFinished` (its reason gives
//! the state: `TrajectoryDone` → completed, an operator abort → aborted,
//! anything else → failed with that reason), on link loss (failed, "link
//! lost"), or — when the end-of-run report itself was lost on a faulty
//! link — [`END_GRACE`] after the trajectory's end or a terminal MCU state.

use std::collections::VecDeque;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use ankle_analysis::MetricsAccumulator;
use ankle_protocol::{
    BenchState, EmulatorCommand, ErrorCode, FaultInjection, HostToMcu, McuToHost, POINTS_PER_CHUNK,
    Reason, StateFlags, Telemetry,
};
use serde::Serialize;
use tokio::sync::{mpsc, oneshot};
use utoipa::ToSchema;

use super::model::{Progress, Run, RunEvent, RunMetricsView, RunRequest, RunState};
use super::plan::{PlannedTrajectory, RunPlan};
use super::verdict::{evaluate, verdict};
use crate::events::{DaemonEvent, EventBus, LiveSample};
use crate::link::{LinkError, LinkEvent, LinkHandle, LinkTotals, Reply};
use crate::observer::{ObservedSample, ObserverFactory, RunEnd, RunObserver, RunStart};
use crate::store::{RunOutcome, SampleRow, SampleWriter, Store, StoreError, now_rfc3339};

/// How long after the trajectory's end (or a terminal MCU state) a run
/// waits for the MCU's `RunFinished` before it is closed without it.
pub const END_GRACE: Duration = Duration::from_millis(1500);
/// A running run that receives no telemetry for this long fails.
pub const TELEMETRY_SILENCE: Duration = Duration::from_secs(5);
/// Wall time between two looks at a full point table while streaming.
const STREAM_POLL: Duration = Duration::from_millis(1);
/// Samples handed to observers per batch (at most).
const OBSERVER_BATCH: usize = 64;

/// Why the manager refused a command.
#[derive(Debug, thiserror::Error)]
pub enum ManagerError {
    /// The e-stop is latched: no run can start until it is reset.
    #[error("the e-stop is latched; reset it with POST /api/v1/estop/reset")]
    EStopLatched,
    /// No run with this id.
    #[error("no run {0}")]
    NotFound(i64),
    /// The run has already ended.
    #[error("run {0} has already ended ({1:?})")]
    AlreadyFinished(i64, RunState),
    /// The bench is not connected.
    #[error("the bench is not connected")]
    NotConnected,
    /// The link failed to deliver the command.
    #[error("link: {0}")]
    Link(#[from] LinkError),
    /// The MCU refused the command.
    #[error("the MCU refused the command: {0:?}")]
    Refused(ErrorCode),
    /// The records could not be written.
    #[error("records: {0}")]
    Store(#[from] StoreError),
    /// The manager task is gone (daemon stopping).
    #[error("the run manager has stopped")]
    Stopped,
}

/// What `GET /api/v1/bench` shows of the run manager.
#[derive(Debug, Clone, Default, PartialEq, Serialize, ToSchema)]
pub struct BenchView {
    /// Last state the MCU reported (`Disarmed`, `Armed`, `Running`, …).
    pub mcu_state: Option<String>,
    /// Reason of the last MCU state change.
    pub mcu_state_reason: Option<String>,
    /// E-stop latched.
    pub estop_latched: bool,
    /// The run on the bench.
    pub current_run: Option<i64>,
    /// Its progress.
    pub progress: Option<Progress>,
    /// Queued runs, in order.
    pub queued: Vec<i64>,
}

enum Command {
    Submit {
        request: RunRequest,
        plan: Box<RunPlan>,
        reply: oneshot::Sender<Result<Run, ManagerError>>,
    },
    Abort {
        id: i64,
        reply: oneshot::Sender<Result<(), ManagerError>>,
    },
    EStop {
        reply: oneshot::Sender<Result<(), ManagerError>>,
    },
    EStopReset {
        reply: oneshot::Sender<Result<(), ManagerError>>,
    },
}

/// Handle to the run manager (cheap to clone).
#[derive(Debug, Clone)]
pub struct ManagerHandle {
    commands: mpsc::Sender<Command>,
    view: Arc<Mutex<BenchView>>,
}

impl std::fmt::Debug for Command {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Command")
    }
}

impl ManagerHandle {
    async fn call<T>(
        &self,
        make: impl FnOnce(oneshot::Sender<Result<T, ManagerError>>) -> Command,
    ) -> Result<T, ManagerError> {
        let (tx, rx) = oneshot::channel();
        self.commands
            .send(make(tx))
            .await
            .map_err(|_| ManagerError::Stopped)?;
        rx.await.map_err(|_| ManagerError::Stopped)?
    }

    /// Queue a validated run.
    pub async fn submit(&self, request: RunRequest, plan: RunPlan) -> Result<Run, ManagerError> {
        self.call(|reply| Command::Submit {
            request,
            plan: Box::new(plan),
            reply,
        })
        .await
    }

    /// Abort run `id` (queued: dropped from the queue; running: the MCU goes
    /// to the safe state and the run ends `aborted`).
    pub async fn abort(&self, id: i64) -> Result<(), ManagerError> {
        self.call(|reply| Command::Abort { id, reply }).await
    }

    /// Emergency stop.
    pub async fn estop(&self) -> Result<(), ManagerError> {
        self.call(|reply| Command::EStop { reply }).await
    }

    /// Release the e-stop latch.
    pub async fn estop_reset(&self) -> Result<(), ManagerError> {
        self.call(|reply| Command::EStopReset { reply }).await
    }

    /// Snapshot of the bench as the manager sees it.
    pub fn view(&self) -> BenchView {
        self.view.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }
}

/// Start the run manager.
pub fn spawn_manager(
    store: Arc<Store>,
    link: LinkHandle,
    link_events: mpsc::Receiver<LinkEvent>,
    bus: EventBus,
    observers: Vec<ObserverFactory>,
) -> ManagerHandle {
    let (commands, command_rx) = mpsc::channel(64);
    let view = Arc::new(Mutex::new(BenchView::default()));
    let manager = Manager {
        store,
        link,
        bus,
        observers,
        view: view.clone(),
        queue: VecDeque::new(),
        active: None,
        estop_latched: false,
        latch_known: false,
        connected: false,
        mcu_state: None,
    };
    tokio::spawn(manager.run(link_events, command_rx));
    ManagerHandle { commands, view }
}

struct Queued {
    id: i64,
    request: RunRequest,
    plan: Box<RunPlan>,
}

struct Manager {
    store: Arc<Store>,
    link: LinkHandle,
    bus: EventBus,
    observers: Vec<ObserverFactory>,
    view: Arc<Mutex<BenchView>>,
    queue: VecDeque<Queued>,
    active: Option<ActiveRun>,
    estop_latched: bool,
    /// Whether `estop_latched` reflects the connected MCU yet.
    latch_known: bool,
    connected: bool,
    mcu_state: Option<(BenchState, Reason)>,
}

/// Where a started run is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    /// `Start` acknowledged; waiting for the MCU to report `Running`.
    Starting,
    /// Following the trajectory.
    Running,
}

struct ActiveRun {
    id: i64,
    request: RunRequest,
    plan: Box<RunPlan>,
    phase: Phase,
    acc: MetricsAccumulator,
    writer: SampleWriter,
    started: Instant,
    first_mcu_us: Option<u64>,
    last_mcu_us: u64,
    link_at_start: LinkTotals,
    observers: Vec<Box<dyn RunObserver>>,
    batch: Vec<ObservedSample>,
    timed_faults: VecDeque<(f64, FaultInjection)>,
    abort_requested: bool,
    estop_requested: bool,
    last_telemetry: Instant,
    last_link_report: Instant,
    /// Set once the trajectory's end or a terminal MCU state was seen.
    ending_since: Option<Instant>,
    /// The terminal state the MCU reported (state, reason).
    terminal: Option<Reason>,
    fault: Option<(Reason, i32)>,
    mcu_reported_samples: Option<u64>,
    /// The task streaming the rest of a point table.
    stream: Option<tokio::task::JoinHandle<()>>,
}

/// Streams the rest of a point table while the run goes: whenever the
/// MCU's table has room (`ChunkAck` says how much), the chunks that fill it
/// go out together (the window allows that much before the next answer);
/// a full table is polled with an empty chunk.
async fn stream_points(
    link: LinkHandle,
    points: Vec<ankle_protocol::TrajPoint>,
    mut next: u32,
    mut window: u16,
) {
    while (next as usize) < points.len() {
        if window == 0 {
            tokio::time::sleep(STREAM_POLL).await;
        }
        let end = (next as usize + usize::from(window)).min(points.len());
        let mut requests = Vec::new();
        let mut offset = next as usize;
        loop {
            let n = POINTS_PER_CHUNK.min(end - offset);
            let Ok(chunk) = heapless::Vec::from_slice(&points[offset..offset + n]) else {
                return;
            };
            requests.push(link.request(HostToMcu::PointsChunk {
                offset: offset as u32,
                points: chunk,
            }));
            offset += n;
            if offset >= end {
                break;
            }
        }
        let mut progressed = false;
        for reply in futures::future::join_all(requests).await {
            match reply {
                Ok(Reply::ChunkAck {
                    next_offset,
                    window: w,
                }) if next_offset >= next => {
                    progressed |= next_offset > next;
                    next = next_offset;
                    window = w;
                }
                Ok(_) | Err(LinkError::Timeout(_)) => window = 0,
                // The link is gone: the run ends with it.
                Err(_) => return,
            }
        }
        if !progressed && window > 0 && end > next as usize {
            // Refused though announced as room (the run ended): stop.
            return;
        }
    }
}

impl ActiveRun {
    fn elapsed_s(&self) -> f64 {
        self.first_mcu_us.map_or(0.0, |first| {
            self.last_mcu_us.saturating_sub(first) as f64 * 1e-6
        })
    }

    fn progress(&self) -> Progress {
        Progress {
            elapsed_s: self.elapsed_s(),
            duration_s: self.plan.duration_s,
            samples: self.acc.samples(),
        }
    }

    fn flush_observers(&mut self) {
        if self.batch.is_empty() {
            return;
        }
        for o in &mut self.observers {
            o.on_samples(&self.batch);
        }
        self.batch.clear();
    }
}

impl Manager {
    async fn run(
        mut self,
        mut link_events: mpsc::Receiver<LinkEvent>,
        mut commands: mpsc::Receiver<Command>,
    ) {
        let mut tick = tokio::time::interval(Duration::from_millis(50));
        tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        loop {
            tokio::select! {
                ev = link_events.recv() => match ev {
                    Some(ev) => self.on_link_event(ev),
                    None => return,
                },
                cmd = commands.recv() => match cmd {
                    Some(cmd) => self.on_command(cmd).await,
                    None => return,
                },
                _ = tick.tick() => self.on_tick().await,
            }
            self.start_next_if_idle().await;
            self.publish_view();
        }
    }

    fn publish_view(&self) {
        let mut v = self.view.lock().unwrap_or_else(|e| e.into_inner());
        v.mcu_state = self.mcu_state.map(|(s, _)| format!("{s:?}"));
        v.mcu_state_reason = self.mcu_state.map(|(_, r)| format!("{r:?}"));
        v.estop_latched = self.estop_latched;
        v.current_run = self.active.as_ref().map(|a| a.id);
        v.progress = self.active.as_ref().map(ActiveRun::progress);
        v.queued = self.queue.iter().map(|q| q.id).collect();
    }

    // ----- commands ------------------------------------------------------

    async fn on_command(&mut self, cmd: Command) {
        match cmd {
            Command::Submit {
                request,
                plan,
                reply,
            } => {
                let _ = reply.send(self.submit(request, plan));
            }
            Command::Abort { id, reply } => {
                let _ = reply.send(self.abort(id).await);
            }
            Command::EStop { reply } => {
                let _ = reply.send(self.estop().await);
            }
            Command::EStopReset { reply } => {
                let _ = reply.send(self.estop_reset().await);
            }
        }
    }

    fn submit(&mut self, request: RunRequest, plan: Box<RunPlan>) -> Result<Run, ManagerError> {
        if self.estop_latched {
            return Err(ManagerError::EStopLatched);
        }
        let id = self.store.insert_run(&request, &now_rfc3339())?;
        self.queue.push_back(Queued { id, request, plan });
        self.broadcast_state(id, RunState::Queued, None);
        self.store.get_run(id)?.ok_or(ManagerError::NotFound(id))
    }

    async fn abort(&mut self, id: i64) -> Result<(), ManagerError> {
        if let Some(pos) = self.queue.iter().position(|q| q.id == id) {
            self.queue.remove(pos);
            let outcome =
                self.outcome_without_samples(RunState::Aborted, "aborted before it started");
            self.store.finish_run(id, &outcome)?;
            self.broadcast_state(id, RunState::Aborted, outcome.reason);
            return Ok(());
        }
        match &mut self.active {
            Some(active) if active.id == id => {
                active.abort_requested = true;
                self.run_event(None, "operator", "abort requested");
                // The abort must reach the MCU; its answer (the safe state)
                // comes as a state change and `RunFinished`.
                self.link.send(HostToMcu::Abort).await?;
                Ok(())
            }
            _ => match self.store.get_run(id)? {
                Some(run) => Err(ManagerError::AlreadyFinished(id, run.state)),
                None => Err(ManagerError::NotFound(id)),
            },
        }
    }

    async fn estop(&mut self) -> Result<(), ManagerError> {
        if !self.connected {
            return Err(ManagerError::NotConnected);
        }
        if let Some(active) = &mut self.active {
            active.estop_requested = true;
        }
        self.run_event(None, "operator", "e-stop");
        self.link.send(HostToMcu::EStop).await?;
        self.estop_latched = true;
        Ok(())
    }

    async fn estop_reset(&mut self) -> Result<(), ManagerError> {
        if !self.connected {
            return Err(ManagerError::NotConnected);
        }
        match self.link.request(HostToMcu::EStopReset).await? {
            Reply::Ack => {
                self.estop_latched = false;
                self.bus_event(None, "e-stop reset".into());
                Ok(())
            }
            Reply::Nack(code) => Err(ManagerError::Refused(code)),
            Reply::ChunkAck { .. } => Err(ManagerError::Refused(ErrorCode::BadState)),
        }
    }

    // ----- link events ---------------------------------------------------

    fn on_link_event(&mut self, ev: LinkEvent) {
        match ev {
            LinkEvent::Connected(hello) => {
                self.connected = true;
                self.latch_known = false;
                let _ = self.bus.send(DaemonEvent::Link {
                    connected: true,
                    text: format!("{} {}", hello.firmware_name, hello.firmware_version),
                });
            }
            LinkEvent::Disconnected(reason) => {
                self.connected = false;
                self.mcu_state = None;
                let _ = self.bus.send(DaemonEvent::Link {
                    connected: false,
                    text: reason.clone(),
                });
                if self.active.is_some() {
                    self.run_event(None, "link", &format!("link lost: {reason}"));
                    self.finish(RunState::Failed, Some(format!("link lost: {reason}")));
                }
            }
            LinkEvent::Message(msg, received) => self.on_message(msg, received),
        }
    }

    fn on_message(&mut self, msg: McuToHost, received: Instant) {
        match msg {
            McuToHost::Telemetry(t) => self.on_telemetry(&t, received),
            McuToHost::State(sc) => self.on_state(sc.state, sc.reason),
            McuToHost::Fault(f) => {
                let text = format!("fault: {:?} (detail {})", f.reason, f.detail);
                if let Some(a) = &mut self.active {
                    a.fault = Some((f.reason, f.detail));
                }
                self.run_event(self.bench_time(), "fault", &text);
            }
            McuToHost::RunFinished { samples, reason } => {
                let Some(active) = &mut self.active else {
                    return;
                };
                if active.phase == Phase::Starting && reason == Reason::None {
                    return;
                }
                active.mcu_reported_samples = Some(u64::from(samples));
                let text = format!("run finished: {reason:?}, {samples} samples sent");
                self.run_event(self.bench_time(), "run", &text);
                let (state, why) = self.end_of_run(reason);
                self.finish(state, why);
            }
            McuToHost::Log { level, text } => {
                self.run_event(self.bench_time(), "log", &format!("{level:?}: {text}"));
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

    fn bench_time(&self) -> Option<u64> {
        self.active
            .as_ref()
            .and_then(|a| a.first_mcu_us.map(|_| a.last_mcu_us))
    }

    fn on_state(&mut self, state: BenchState, reason: Reason) {
        self.mcu_state = Some((state, reason));
        match state {
            BenchState::EStopLatched => self.estop_latched = true,
            BenchState::Disarmed if reason == Reason::EStopReset => self.estop_latched = false,
            _ => {}
        }
        let text = format!("MCU state {state:?} ({reason:?})");
        self.run_event(self.bench_time(), "state", &text);
        let Some(active) = &mut self.active else {
            return;
        };
        match state {
            BenchState::Running => active.phase = Phase::Running,
            BenchState::SafeState | BenchState::EStopLatched | BenchState::Disarmed
                if active.phase == Phase::Running =>
            {
                active.terminal = Some(reason);
                active.ending_since.get_or_insert_with(Instant::now);
            }
            _ => {}
        }
    }

    fn on_telemetry(&mut self, t: &Telemetry, received: Instant) {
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
        active.last_telemetry = received;
        active.first_mcu_us.get_or_insert(t.mcu_time_us);
        active.last_mcu_us = t.mcu_time_us;
        active.acc.push(t);
        let host_rx_us = received
            .saturating_duration_since(active.started)
            .as_micros() as u64;
        if let Err(e) = active.writer.write(&SampleRow::new(t, host_rx_us)) {
            tracing::error!(run = active.id, "cannot write samples: {e}");
        }
        active.batch.push(ObservedSample {
            telemetry: *t,
            host_rx_us,
        });
        if active.batch.len() >= OBSERVER_BATCH {
            active.flush_observers();
        }
        if self.bus.receiver_count() > 0 {
            let _ = self
                .bus
                .send(DaemonEvent::Sample(LiveSample::new(active.id, t)));
        }
        let elapsed_s = active.elapsed_s();
        if elapsed_s + 1e-6 >= active.plan.duration_s {
            active.ending_since.get_or_insert_with(Instant::now);
        }
        while active
            .timed_faults
            .front()
            .is_some_and(|(at_s, _)| *at_s <= elapsed_s)
        {
            if let Some((at_s, fault)) = active.timed_faults.pop_front() {
                let id = active.id;
                let link = self.link.clone();
                tokio::spawn(async move {
                    let cmd = HostToMcu::Emulator(EmulatorCommand::InjectFault(fault));
                    if let Err(e) = link.send(cmd).await {
                        tracing::warn!(run = id, "fault at {at_s} s not sent: {e}");
                    }
                });
                let text = format!("fault injected at {at_s} s: {fault:?}");
                self.run_event(Some(t.mcu_time_us), "fault", &text);
                return;
            }
        }
    }

    /// The run's final state and reason for the MCU's end-of-run `reason`.
    fn end_of_run(&self, reason: Reason) -> (RunState, Option<String>) {
        let (abort, estop, fault) = self.active.as_ref().map_or((false, false, None), |a| {
            (a.abort_requested, a.estop_requested, a.fault)
        });
        match reason {
            Reason::TrajectoryDone => (RunState::Completed, None),
            Reason::HostAbort | Reason::HostStop if abort => {
                (RunState::Aborted, Some("aborted by the operator".into()))
            }
            Reason::EStop => (
                RunState::Failed,
                Some(if estop {
                    "e-stop (operator)".into()
                } else {
                    "e-stop".into()
                }),
            ),
            other => (RunState::Failed, Some(reason_text(other, fault))),
        }
    }

    async fn on_tick(&mut self) {
        if let Some(active) = &mut self.active {
            active.flush_observers();
            if active.last_link_report.elapsed() >= Duration::from_millis(100) {
                active.last_link_report = Instant::now();
                let health = self.link.health();
                let bench = active.first_mcu_us.map(|_| active.last_mcu_us);
                for o in &mut active.observers {
                    o.on_link(bench, &health);
                }
            }
            let ended_quietly = active
                .ending_since
                .is_some_and(|since| since.elapsed() >= END_GRACE);
            let silent = active.last_telemetry.elapsed() >= TELEMETRY_SILENCE;
            if ended_quietly {
                let (state, why) = match active.terminal {
                    Some(reason) => self.end_of_run(reason),
                    None => (RunState::Completed, None),
                };
                self.run_event(
                    self.bench_time(),
                    "run",
                    "no end-of-run report from the MCU; closed after the trajectory's end",
                );
                self.finish(state, why);
            } else if silent {
                self.finish(
                    RunState::Failed,
                    Some("no telemetry from the bench for 5 s".into()),
                );
            }
        }
    }

    /// Start the next queued run when the bench is connected and free.
    async fn start_next_if_idle(&mut self) {
        if self.active.is_none()
            && self.connected
            && !self.estop_latched
            && let Some(next) = self.queue.pop_front()
        {
            self.start(next).await;
        }
    }

    // ----- starting and finishing ---------------------------------------

    async fn start(&mut self, q: Queued) {
        let started_at = now_rfc3339();
        if let Err(e) = self.store.set_running(q.id, &started_at) {
            tracing::error!(run = q.id, "cannot record the start: {e}");
        }
        self.broadcast_state(q.id, RunState::Running, None);
        let writer = match SampleWriter::create(&self.store.samples_path(q.id)) {
            Ok(w) => w,
            Err(e) => {
                let outcome = self.outcome_without_samples(
                    RunState::Failed,
                    &format!("cannot create the samples file: {e}"),
                );
                self.record_outcome(q.id, &outcome);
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
        let timed_faults = q.plan.faults_timed.iter().copied().collect();
        self.active = Some(ActiveRun {
            id: q.id,
            request: q.request,
            plan: q.plan,
            phase: Phase::Starting,
            acc: MetricsAccumulator::default(),
            writer,
            started: Instant::now(),
            first_mcu_us: None,
            last_mcu_us: 0,
            link_at_start: self.link.health().counters,
            observers,
            batch: Vec::new(),
            timed_faults,
            abort_requested: false,
            estop_requested: false,
            last_telemetry: Instant::now(),
            last_link_report: Instant::now(),
            ending_since: None,
            terminal: None,
            fault: None,
            mcu_reported_samples: None,
            stream: None,
        });
        self.run_event(None, "run", "started on the bench");
        let plan = match &self.active {
            Some(a) => a.plan.clone(),
            None => return,
        };
        if let Err(why) = self.send_plan(&plan).await {
            self.run_event(None, "run", &why);
            self.finish(RunState::Failed, Some(why));
        }
    }

    /// Send the run's set-up, `Arm` and `Start` (see [`RunPlan`]).
    async fn send_plan(&mut self, plan: &RunPlan) -> Result<(), String> {
        let mut pending_stream = None;
        let virtual_bench = self.link.health().firmware.is_some_and(|f| f.is_virtual);
        let configure = HostToMcu::Configure(plan.configure);
        match self.link.request(configure.clone()).await {
            // Armed after the previous run, or in the safe state after a
            // fault: `Stop` brings it back to Disarmed.
            Ok(Reply::Nack(ErrorCode::BadState)) => {
                self.expect_ack("Stop", HostToMcu::Stop).await?;
                self.expect_ack("Configure", configure).await?;
            }
            Ok(Reply::Ack) => {}
            Ok(other) => return Err(format!("the bench refused Configure: {other:?}")),
            Err(e) => return Err(format!("Configure: {e}")),
        }
        if virtual_bench {
            // Faults of an earlier run (link faults survive `ResetPlant`).
            // A still-faulty link may lose the answer: try a few times.
            let clear =
                HostToMcu::Emulator(EmulatorCommand::InjectFault(FaultInjection::ClearFaults));
            let mut cleared = Err(String::new());
            for _ in 0..3 {
                cleared = self.expect_ack("ClearFaults", clear.clone()).await;
                if cleared.is_ok() {
                    break;
                }
            }
            cleared?;
            self.expect_ack("SetPlant", HostToMcu::Emulator(plan.set_plant))
                .await?;
            let reset = EmulatorCommand::ResetPlant { seed: plan.seed };
            self.expect_ack("ResetPlant", HostToMcu::Emulator(reset))
                .await?;
        }
        match &plan.trajectory {
            PlannedTrajectory::Parametric(t) => {
                self.expect_ack("SetTrajectory", HostToMcu::SetTrajectory(*t))
                    .await?;
            }
            PlannedTrajectory::Points { points, duration_s } => {
                pending_stream = Some(self.send_points(points, *duration_s).await?);
            }
        }
        if virtual_bench {
            for f in &plan.faults_before_arm {
                let cmd = HostToMcu::Emulator(EmulatorCommand::InjectFault(*f));
                self.expect_ack("InjectFault", cmd).await?;
            }
        }
        self.expect_ack("Arm", HostToMcu::Arm).await?;
        self.expect_ack("Start", HostToMcu::Start).await?;
        if let Some((rest, next, window)) = pending_stream
            && (next as usize) < rest.len()
            && let Some(a) = self.active.as_mut()
        {
            a.stream = Some(tokio::spawn(stream_points(
                self.link.clone(),
                rest,
                next,
                window,
            )));
        }
        if virtual_bench {
            for f in &plan.faults_after_start {
                let cmd = HostToMcu::Emulator(EmulatorCommand::InjectFault(*f));
                self.link.send(cmd).await.map_err(|e| e.to_string())?;
                self.run_event(None, "fault", &format!("fault injected: {f:?}"));
            }
        }
        Ok(())
    }

    async fn expect_ack(&mut self, what: &str, msg: HostToMcu) -> Result<(), String> {
        match self.link.request(msg).await {
            Ok(Reply::Ack) => Ok(()),
            Ok(Reply::Nack(code)) => Err(format!("the bench refused {what}: {code:?}")),
            Ok(Reply::ChunkAck { .. }) => Err(format!("unexpected ChunkAck to {what}")),
            Err(e) => Err(format!("{what}: {e}")),
        }
    }

    /// Send a point table in chunks, one chunk per `ChunkAck`, as far as the
    /// MCU's table takes it; returns the points and where the MCU is, for
    /// [`stream_points`] to send the rest during the run.
    async fn send_points(
        &mut self,
        points: &[ankle_protocol::TrajPoint],
        duration_s: f32,
    ) -> Result<(Vec<ankle_protocol::TrajPoint>, u32, u16), String> {
        let total_points = u32::try_from(points.len()).map_err(|_| "too many points".to_owned())?;
        let begin = HostToMcu::BeginPoints {
            total_points,
            duration_s,
        };
        let (mut next, mut window) = self.chunk_reply("BeginPoints", begin).await?;
        while (next as usize) < points.len() && window > 0 {
            let start = next as usize;
            let n = POINTS_PER_CHUNK
                .min(usize::from(window))
                .min(points.len() - start);
            let chunk = heapless::Vec::from_slice(&points[start..start + n])
                .map_err(|_| "chunk larger than POINTS_PER_CHUNK".to_owned())?;
            let msg = HostToMcu::PointsChunk {
                offset: next,
                points: chunk,
            };
            let (after, w) = self.chunk_reply("PointsChunk", msg).await?;
            if after != next + n as u32 {
                return Err(format!(
                    "the bench took points up to {after}, expected {}",
                    next + n as u32
                ));
            }
            next = after;
            window = w;
        }
        Ok((points.to_vec(), next, window))
    }

    async fn chunk_reply(&mut self, what: &str, msg: HostToMcu) -> Result<(u32, u16), String> {
        match self.link.request(msg).await {
            Ok(Reply::ChunkAck {
                next_offset,
                window,
            }) => Ok((next_offset, window)),
            Ok(Reply::Nack(code)) => Err(format!("the bench refused {what}: {code:?}")),
            Ok(Reply::Ack) => Err(format!("unexpected Ack to {what}")),
            Err(e) => Err(format!("{what}: {e}")),
        }
    }

    fn finish(&mut self, state: RunState, reason: Option<String>) {
        let Some(mut active) = self.active.take() else {
            return;
        };
        if let Some(stream) = active.stream.take() {
            stream.abort();
        }
        active.flush_observers();
        if let Err(e) = active.writer.flush() {
            tracing::error!(run = active.id, "cannot flush samples: {e}");
        }
        let link_now = self.link.health().counters;
        let analysis = active.acc.finish();
        let metrics = RunMetricsView {
            corrupted_frames: link_now
                .corrupted_frames()
                .saturating_sub(active.link_at_start.corrupted_frames()),
            dropped_frames: link_now
                .frames_missing
                .saturating_sub(active.link_at_start.frames_missing),
            mcu_reported_samples: active.mcu_reported_samples,
            analysis,
        };
        let injected = !active.plan.faults_before_arm.is_empty()
            || !active.plan.faults_after_start.is_empty()
            || !active.plan.faults_timed.is_empty();
        if injected && self.connected {
            // Stop corrupting the link now rather than at the next run's set-up.
            let link = self.link.clone();
            tokio::spawn(async move {
                let clear =
                    HostToMcu::Emulator(EmulatorCommand::InjectFault(FaultInjection::ClearFaults));
                let _ = link.send(clear).await;
            });
        }
        let measurements = evaluate(&metrics, &active.plan.limits);
        let outcome = RunOutcome {
            verdict: verdict(state, &measurements),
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
        self.record_outcome(active.id, &outcome);
    }

    fn record_outcome(&mut self, id: i64, outcome: &RunOutcome) {
        if let Err(e) = self.store.finish_run(id, outcome) {
            tracing::error!(run = id, "cannot record the end of the run: {e}");
        }
        tracing::info!(
            run = id,
            state = outcome.state.as_str(),
            verdict = outcome.verdict.as_str(),
            reason = outcome.reason.as_deref().unwrap_or(""),
            "run ended"
        );
        self.broadcast_state(id, outcome.state, outcome.reason.clone());
    }

    fn outcome_without_samples(&self, state: RunState, reason: &str) -> RunOutcome {
        let analysis = MetricsAccumulator::default().finish();
        RunOutcome {
            state,
            metrics: RunMetricsView {
                analysis,
                corrupted_frames: 0,
                dropped_frames: 0,
                mcu_reported_samples: None,
            },
            measurements: Vec::new(),
            verdict: super::model::Verdict::Fail,
            reason: Some(reason.to_owned()),
        }
    }

    // ----- events --------------------------------------------------------

    fn broadcast_state(&self, run_id: i64, state: RunState, reason: Option<String>) {
        let _ = self.bus.send(DaemonEvent::RunState {
            run_id,
            state,
            reason,
        });
    }

    fn bus_event(&self, bench_time_us: Option<u64>, text: String) {
        let _ = self.bus.send(DaemonEvent::Bench {
            run_id: self.active.as_ref().map(|a| a.id),
            bench_time_us,
            text,
        });
    }

    /// Record an event in the current run's log (if any) and publish it.
    fn run_event(&mut self, bench_time_us: Option<u64>, kind: &str, text: &str) {
        self.bus_event(bench_time_us, text.to_owned());
        let Some(active) = &mut self.active else {
            return;
        };
        active.flush_observers();
        for o in &mut active.observers {
            o.on_event(bench_time_us, text);
        }
        let event = RunEvent {
            at: now_rfc3339(),
            bench_time_us,
            kind: kind.to_owned(),
            text: text.to_owned(),
        };
        if let Err(e) = self.store.append_event(active.id, &event) {
            tracing::error!(run = active.id, "cannot record an event: {e}");
        }
    }
}

fn reason_text(reason: Reason, fault: Option<(Reason, i32)>) -> String {
    let detail = fault
        .filter(|(r, _)| *r == reason)
        .map(|(_, d)| d)
        .unwrap_or(0);
    match reason {
        Reason::HeartbeatLost => "heartbeat lost (MCU watchdog)".into(),
        Reason::AngleLimit => format!("limit: angle ({:.3}°)", f64::from(detail) / 1000.0),
        Reason::PressureLimit => format!("limit: pressure ({detail} kPa)"),
        Reason::ForceLimit => format!("limit: force ({:.2} N)", f64::from(detail) / 100.0),
        Reason::SensorFault => "fault: sensor".into(),
        Reason::InternalFault => "fault: MCU internal".into(),
        Reason::McuReset => "MCU reset".into(),
        Reason::ConfigInvalid => "configuration rejected by the MCU".into(),
        Reason::HostAbort => "aborted (host)".into(),
        Reason::HostStop => "stopped (host)".into(),
        other => format!("{other:?}"),
    }
}
