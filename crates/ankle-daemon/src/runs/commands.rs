//! What the run manager's handle ([`super::manager`]) and its actor
//! ([`super::actor`]) say to each other: the commands, the refusals, and the
//! view of the bench the actor publishes.

use ankle_protocol::ErrorCode;
use serde::Serialize;
use tokio::sync::oneshot;
use utoipa::ToSchema;

use crate::link::{BenchError, LinkError};
use crate::record::{Progress, RunState};
use crate::store::StoreError;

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
    /// The run is running on another bench of the lab.
    #[error("run {0} is running on bench {1}: abort it through that bench's daemon")]
    OnOtherBench(i64, String),
    /// The bench is not connected.
    #[error("the bench is not connected")]
    NotConnected,
    /// The link failed to deliver the command.
    #[error("link: {0}")]
    Link(LinkError),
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

impl From<BenchError> for ManagerError {
    fn from(e: BenchError) -> Self {
        match e.cause {
            LinkError::Refused(code) => Self::Refused(code),
            cause => Self::Link(cause),
        }
    }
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

/// A command of the handle to the actor, with the channel of its answer.
pub(super) enum Command {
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
    Shutdown {
        reply: oneshot::Sender<Result<(), ManagerError>>,
    },
}

impl std::fmt::Debug for Command {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Command")
    }
}
