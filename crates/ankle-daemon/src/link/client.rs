//! The typed host client of the bench: one method per command, each
//! returning the reply that command gets — `()` for an `Ack`, a
//! [`ChunkWindow`] for a `ChunkAck` — or a [`BenchError`] (refused with a
//! `Nack` code, or the link failed). The shape of postcard-rpc's host
//! client: the reply kind is in the method's type, so a caller can never
//! receive a reply it did not ask for; the link routes each answer to the
//! command it answers by sequence number and turns an answer of the wrong
//! kind into [`LinkError::WrongReply`] (see [`super::Waiter`]).

use ankle_protocol::{
    Configure, EmulatorCommand, ErrorCode, FaultInjection, HostToMcu, POINTS_PER_CHUNK, TrajPoint,
    Trajectory,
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

/// Which command a [`BenchError`] is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CommandName {
    /// `Configure`.
    Configure,
    /// `SetTrajectory`.
    SetTrajectory,
    /// `BeginPoints`.
    BeginPoints,
    /// `PointsChunk`.
    PointsChunk,
    /// `Arm`.
    Arm,
    /// `Start`.
    Start,
    /// `Stop`.
    Stop,
    /// `Abort`.
    Abort,
    /// `EStop`.
    EStop,
    /// `EStopReset`.
    EStopReset,
    /// An emulator command (virtual bench only).
    Emulator,
}

impl std::fmt::Display for CommandName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        std::fmt::Debug::fmt(self, f)
    }
}

/// Why a command did not succeed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{command}: {cause}")]
pub struct BenchError {
    /// The command.
    pub command: CommandName,
    /// What went wrong.
    pub cause: LinkError,
}

impl BenchError {
    /// The `Nack` code, when the MCU refused the command.
    pub fn refused(&self) -> Option<ErrorCode> {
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

    async fn ack(&self, command: CommandName, msg: HostToMcu) -> Result<(), BenchError> {
        self.link
            .request_ack(msg)
            .await
            .map_err(|cause| BenchError { command, cause })
    }

    async fn chunk(&self, command: CommandName, msg: HostToMcu) -> Result<ChunkWindow, BenchError> {
        self.link
            .request_chunk(msg)
            .await
            .map_err(|cause| BenchError { command, cause })
    }

    /// `Configure` → `Ack`.
    pub async fn configure(&self, configure: Configure) -> Result<(), BenchError> {
        self.ack(CommandName::Configure, HostToMcu::Configure(configure))
            .await
    }

    /// `SetTrajectory` → `Ack`.
    pub async fn set_trajectory(&self, trajectory: Trajectory) -> Result<(), BenchError> {
        self.ack(
            CommandName::SetTrajectory,
            HostToMcu::SetTrajectory(trajectory),
        )
        .await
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
        self.chunk(CommandName::BeginPoints, msg).await
    }

    /// `PointsChunk` (at most [`POINTS_PER_CHUNK`] points) → `ChunkAck`.
    pub async fn points_chunk(
        &self,
        offset: u32,
        points: &[TrajPoint],
    ) -> Result<ChunkWindow, BenchError> {
        let points = heapless::Vec::from_slice(&points[..points.len().min(POINTS_PER_CHUNK)])
            .map_err(|_| BenchError {
                command: CommandName::PointsChunk,
                cause: LinkError::Encode,
            })?;
        self.chunk(
            CommandName::PointsChunk,
            HostToMcu::PointsChunk { offset, points },
        )
        .await
    }

    /// `Arm` → `Ack`.
    pub async fn arm(&self) -> Result<(), BenchError> {
        self.ack(CommandName::Arm, HostToMcu::Arm).await
    }

    /// `Start` → `Ack`.
    pub async fn start(&self) -> Result<(), BenchError> {
        self.ack(CommandName::Start, HostToMcu::Start).await
    }

    /// `Stop` → `Ack`.
    pub async fn stop(&self) -> Result<(), BenchError> {
        self.ack(CommandName::Stop, HostToMcu::Stop).await
    }

    /// `Abort` → `Ack`.
    pub async fn abort(&self) -> Result<(), BenchError> {
        self.ack(CommandName::Abort, HostToMcu::Abort).await
    }

    /// `EStop` → `Ack`.
    pub async fn estop(&self) -> Result<(), BenchError> {
        self.ack(CommandName::EStop, HostToMcu::EStop).await
    }

    /// `EStopReset` → `Ack`.
    pub async fn estop_reset(&self) -> Result<(), BenchError> {
        self.ack(CommandName::EStopReset, HostToMcu::EStopReset)
            .await
    }

    /// An emulator command → `Ack` (a real MCU answers `Nack(NotVirtual)`).
    pub async fn emulator(&self, command: EmulatorCommand) -> Result<(), BenchError> {
        self.ack(CommandName::Emulator, HostToMcu::Emulator(command))
            .await
    }

    /// Inject a fault into the virtual bench.
    pub async fn inject_fault(&self, fault: FaultInjection) -> Result<(), BenchError> {
        self.emulator(EmulatorCommand::InjectFault(fault)).await
    }
}
