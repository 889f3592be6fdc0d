//! The run manager's handle: what the HTTP layer calls (submit, abort,
//! e-stop, e-stop reset, the bench view) and the errors it gets. The actor
//! behind it is [`super::actor`]; the bench sequencing of a run is
//! [`super::sequence`], its ending and record [`super::finish`].
//!
//! One bench, one run at a time, the queue in the store (the lab's with
//! PostgreSQL: runs for any bench of a profile go to the first free one).
//! Submissions are recorded by the HTTP layer and wake the manager
//! ([`ManagerHandle::wake`]). States: `queued → running →
//! completed | failed | aborted | interrupted` (`interrupted`: the daemon
//! shut down before or during the run, or — given by the store at the next
//! start — it stopped without finishing it).

use std::sync::{Arc, Mutex};

use tokio::sync::{Notify, mpsc, oneshot};

use super::actor::BenchActor;
use super::commands::Command;
pub use super::commands::{BenchView, ManagerError};
pub use super::plan::Planning;
pub use super::queue::QUEUE_RECHECK;
use crate::events::EventBus;
use crate::link::LinkEvent;
use crate::observer::ObserverFactory;
use crate::store::Store;
use crate::store::disk::DiskGuard;

/// Handle to the run manager (cheap to clone).
#[derive(Debug, Clone)]
pub struct ManagerHandle {
    commands: mpsc::Sender<Command>,
    view: Arc<Mutex<BenchView>>,
    wake: Arc<Notify>,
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

    /// The queue changed (a run was recorded queued, a lease went): the
    /// manager looks at it when the bench is free.
    pub fn wake(&self) {
        self.wake.notify_one();
    }

    /// The wake-up the lab's notifications ring too.
    pub fn wake_handle(&self) -> Arc<Notify> {
        self.wake.clone()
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

    /// The daemon is stopping: no run starts any more, every queued run is
    /// recorded `interrupted`, a running run is aborted on the bench (safe
    /// state) and recorded `interrupted` with everything it sent until then.
    pub async fn shutdown(&self) -> Result<(), ManagerError> {
        self.call(|reply| Command::Shutdown { reply }).await
    }

    /// Snapshot of the bench as the manager sees it.
    pub fn view(&self) -> BenchView {
        self.view.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }
}

/// Start the run manager.
pub fn spawn_manager(
    store: Arc<Store>,
    link: crate::link::LinkHandle,
    link_events: mpsc::Receiver<LinkEvent>,
    bus: EventBus,
    observers: Vec<ObserverFactory>,
    disk: Arc<DiskGuard>,
    planning: Planning,
) -> ManagerHandle {
    let (commands, command_rx) = mpsc::channel(64);
    let actor = BenchActor::new(store, link, link_events, bus, observers, disk, planning);
    let (view, wake) = (actor.view(), actor.wake());
    tokio::spawn(actor.run(command_rx));
    ManagerHandle {
        commands,
        view,
        wake,
    }
}
