//! The typed host client of the bench: one method per command, each
//! returning the reply that command gets — `()` for an `Ack`, a
//! [`ChunkWindow`] for a `ChunkAck` — or a [`BenchError`] (refused with a
//! `Nack` code, or the link failed). The shape of postcard-rpc's host
//! client: the reply kind is in the method's type, so a caller can never
//! receive a reply it did not ask for; the link routes each answer to the
//! command it answers by sequence number and turns an answer of the wrong
//! kind into [`LinkError::WrongReply`] (see [`super::Waiter`]). Which reply
//! each command gets, and which state refuses it, is the protocol's command
//! table (`ankle_protocol::contract`): what the table refuses in the state
//! the MCU last reported ([`super::tracked`]) is refused here and not sent.

use ankle_protocol::{
    BenchState, CommandKind, Configure, EmulatorCommand, ErrorCode, FaultInjection, HostToMcu,
    POINTS_PER_CHUNK, TrajPoint, Trajectory,
};

use super::{LinkError, LinkHandle, LinkHealth};

/// Point-table flow control: the MCU's answer to `BeginPoints` / `PointsChunk`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ChunkWindow {
    /// Next point index the MCU expects.
    pub next_offset: u32,
    /// Points the host may send beyond `next_offset`.
    pub window: u16,
}

/// Why a command did not succeed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{command}: {cause}{}", refused_here(.refused_locally))]
pub struct BenchError {
    /// The command.
    pub command: CommandKind,
    /// What went wrong.
    pub cause: LinkError,
    /// `Some(state)`: refused by the host before sending — the MCU is in
    /// `state` (as it last said), where the protocol's state table refuses
    /// the command with the code of `cause` (protocol/SPEC.md §6.1).
    pub refused_locally: Option<BenchState>,
}

fn refused_here(state: &Option<BenchState>) -> String {
    state.map_or_else(String::new, |s| {
        format!(" (refused by the host, not sent: the MCU is {s:?}, where the protocol's state table refuses it)")
    })
}

impl BenchError {
    /// The `Nack` code, when the MCU refused the command.
    pub fn nack_code(&self) -> Option<ErrorCode> {
        match self.cause {
            LinkError::Refused(code) => Some(code),
            _ => None,
        }
    }
}

/// The bench's commands, typed (cheap to clone).
#[derive(Debug, Clone)]
pub struct BenchClient {
    link: LinkHandle,
}

impl BenchClient {
    /// A client over `link`.
    pub fn new(link: LinkHandle) -> Self {
        Self { link }
    }

    /// Snapshot of the link's state and counters.
    pub fn health(&self) -> LinkHealth {
        self.link.health()
    }

    /// Whether the connected MCU is the virtual one (accepts emulator commands).
    pub fn is_virtual(&self) -> bool {
        self.link.health().firmware.is_some_and(|f| f.is_virtual)
    }

    /// The state of the MCU as the host was told it (`None`: unknown).
    pub fn mcu_state(&self) -> Option<BenchState> {
        self.link.tracked.get()
    }

    /// What the protocol's table refuses in the state the host knows is
    /// refused here, named, and not sent. Safety commands (`Abort`,
    /// `EStop`) always go to the MCU: a stale view never holds back a safe
    /// state.
    fn check(&self, command: CommandKind) -> Result<(), BenchError> {
        if matches!(command, CommandKind::Abort | CommandKind::EStop) {
            return Ok(());
        }
        match self.link.tracked.forbids(command) {
            Some((state, code)) => Err(BenchError {
                command,
                cause: LinkError::Refused(code),
                refused_locally: Some(state),
            }),
            None => Ok(()),
        }
    }

    async fn ack(&self, msg: HostToMcu) -> Result<(), BenchError> {
        let command = msg.kind();
        self.check(command)?;
        self.link
            .request_ack(msg)
            .await
            .map_err(|cause| BenchError {
                command,
                cause,
                refused_locally: None,
            })
    }

    async fn chunk(&self, msg: HostToMcu) -> Result<ChunkWindow, BenchError> {
        let command = msg.kind();
        self.check(command)?;
        self.link
            .request_chunk(msg)
            .await
            .map_err(|cause| BenchError {
                command,
                cause,
                refused_locally: None,
            })
    }

    /// `Configure` → `Ack`.
    pub async fn configure(&self, configure: Configure) -> Result<(), BenchError> {
        self.ack(HostToMcu::Configure(configure)).await
    }

    /// `SetTrajectory` → `Ack`.
    pub async fn set_trajectory(&self, trajectory: Trajectory) -> Result<(), BenchError> {
        self.ack(HostToMcu::SetTrajectory(trajectory)).await
    }

    /// `BeginPoints` → `ChunkAck`.
    pub async fn begin_points(
        &self,
        total_points: u32,
        duration_s: f32,
    ) -> Result<ChunkWindow, BenchError> {
        let msg = HostToMcu::BeginPoints {
            total_points,
            duration_s,
        };
        self.chunk(msg).await
    }

    /// `PointsChunk` (at most [`POINTS_PER_CHUNK`] points) → `ChunkAck`.
    pub async fn points_chunk(
        &self,
        offset: u32,
        points: &[TrajPoint],
    ) -> Result<ChunkWindow, BenchError> {
        let points = heapless::Vec::from_slice(&points[..points.len().min(POINTS_PER_CHUNK)])
            .map_err(|_| BenchError {
                command: CommandKind::PointsChunk,
                cause: LinkError::Encode,
                refused_locally: None,
            })?;
        self.chunk(HostToMcu::PointsChunk { offset, points }).await
    }

    /// `Arm` → `Ack`.
    pub async fn arm(&self) -> Result<(), BenchError> {
        self.ack(HostToMcu::Arm).await
    }

    /// `Start` → `Ack`.
    pub async fn start(&self) -> Result<(), BenchError> {
        self.ack(HostToMcu::Start).await
    }

    /// `Stop` → `Ack`.
    pub async fn stop(&self) -> Result<(), BenchError> {
        self.ack(HostToMcu::Stop).await
    }

    /// `Abort` → `Ack`.
    pub async fn abort(&self) -> Result<(), BenchError> {
        self.ack(HostToMcu::Abort).await
    }

    /// `EStop` → `Ack`.
    pub async fn estop(&self) -> Result<(), BenchError> {
        self.ack(HostToMcu::EStop).await
    }

    /// `EStopReset` → `Ack`.
    pub async fn estop_reset(&self) -> Result<(), BenchError> {
        self.ack(HostToMcu::EStopReset).await
    }

    /// An emulator command → `Ack` (a real MCU answers `Nack(NotVirtual)`).
    pub async fn emulator(&self, command: EmulatorCommand) -> Result<(), BenchError> {
        self.ack(HostToMcu::Emulator(command)).await
    }

    /// Inject a fault into the virtual bench.
    pub async fn inject_fault(&self, fault: FaultInjection) -> Result<(), BenchError> {
        self.emulator(EmulatorCommand::InjectFault(fault)).await
    }
}
