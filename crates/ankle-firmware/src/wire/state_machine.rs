//! The MCU's state machine, stated once: which command each supervisor
//! state accepts, what it answers and where it goes.
//!
//! [`TABLE`] is the specification; [`crate::Controller`] and [`super::Mcu`]
//! implement it, and the tests drive random command sequences through the
//! [`super::Mcu`] and check every answer and transition against it.
//! `protocol/SPEC.md` §6 holds [`render_markdown`]'s output verbatim (a
//! test compares them), so the document cannot drift from the code.
//!
//! Rules outside the table (checked in the same tests):
//! * **Handshake.** Until a `Hello` with the MCU's protocol version and schema
//!   fingerprint succeeds, the MCU sends nothing and answers nothing but
//!   `Hello` (and `EStop`, which it always obeys and acknowledges: it only
//!   makes the bench safer). After a refused `Hello` every other command is
//!   answered `Nack(NoHandshake)` until a matching `Hello`. No telemetry flows
//!   before the handshake.
//! * **One answer per command.** Every command gets exactly one `Ack { seq }`
//!   or `Nack { seq, code }`, except `BeginPoints` / `PointsChunk`, whose
//!   acceptance is `ChunkAck { seq, .. }`, and `Hello`, whose acceptance is
//!   `HelloReply`. A state change caused by a command follows its answer as
//!   a `State` message.
//! * **E-stop latch.** In `EStopLatched` every command but `EStop`,
//!   `EStopReset`, `Heartbeat` and `Hello` is refused `Nack(EStopLatched)`.
//! * **Preconditions** (in this order, after the state check): `SetTrajectory`,
//!   `BeginPoints`, `Arm`: a valid `Configure` (`NotConfigured`); `Arm`: a
//!   trajectory (`NoTrajectory`), and a point table complete or filling the
//!   MCU's buffer (`NoTrajectory`); `Start`: a trajectory (`NoTrajectory`).
//!   Message contents: `Configure` → `BadConfig`; trajectories and chunks →
//!   `BadTrajectory`, `ChunkOutOfOrder`, `TableFull`.
//! * **A run consumes its trajectory**: after the end, a stop, an abort, a
//!   fault or an e-stop the host sends a new one before the next `Arm`.
//! * **Emulator commands** (`Emulator(..)`) are answered by the platform:
//!   a virtual bench accepts them in the states its plant allows
//!   (`ResetPlant` only while not Armed/Running/Stopping), real hardware
//!   answers `Nack(NotVirtual)`.
//! * **MCU reset** (power-up, watchdog, or the emulator's `McuReset`): Disarmed,
//!   not configured, MCU time and sample sequence from 0, the envelope
//!   sequence from 0, handshake required again; the first frame is
//!   `State { Disarmed, McuReset }`.

use ankle_protocol::BenchState;

/// A host command, as the state machine sees it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Cmd {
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
    /// `Heartbeat`.
    Heartbeat,
    /// `EStop`.
    EStop,
    /// `EStopReset`.
    EStopReset,
}

impl Cmd {
    /// Every command, in the table's column order.
    pub const ALL: [Cmd; 11] = [
        Cmd::Configure,
        Cmd::SetTrajectory,
        Cmd::BeginPoints,
        Cmd::PointsChunk,
        Cmd::Arm,
        Cmd::Start,
        Cmd::Stop,
        Cmd::Abort,
        Cmd::Heartbeat,
        Cmd::EStop,
        Cmd::EStopReset,
    ];

    /// The message's name on the wire.
    pub const fn name(self) -> &'static str {
        match self {
            Cmd::Configure => "Configure",
            Cmd::SetTrajectory => "SetTrajectory",
            Cmd::BeginPoints => "BeginPoints",
            Cmd::PointsChunk => "PointsChunk",
            Cmd::Arm => "Arm",
            Cmd::Start => "Start",
            Cmd::Stop => "Stop",
            Cmd::Abort => "Abort",
            Cmd::Heartbeat => "Heartbeat",
            Cmd::EStop => "EStop",
            Cmd::EStopReset => "EStopReset",
        }
    }
}

/// What a state does with a command (when its preconditions hold).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rule {
    /// Accepted; the state does not change.
    Stay,
    /// Accepted; the supervisor goes to this state (a `State` message follows the answer).
    Go(BenchState),
    /// Refused with `Nack(BadState)`.
    BadState,
    /// Refused with `Nack(EStopLatched)`.
    Latched,
}

/// Every supervisor state, in the table's row order.
pub const STATES: [BenchState; 6] = [
    BenchState::Disarmed,
    BenchState::Armed,
    BenchState::Running,
    BenchState::Stopping,
    BenchState::SafeState,
    BenchState::EStopLatched,
];

use BenchState::{Armed, Disarmed, EStopLatched, Running, SafeState, Stopping};
use Rule::{BadState, Go, Latched, Stay};

/// The table: `TABLE[state][command]`, rows in [`STATES`] order, columns in
/// [`Cmd::ALL`] order.
pub const TABLE: [[Rule; 11]; 6] = [
    // Configure SetTraj  BeginPts PtsChunk Arm        Start        Stop           Abort          Heartbeat EStop              EStopReset
    /* Disarmed */
    [
        Stay,
        Stay,
        Stay,
        Stay,
        Go(Armed),
        BadState,
        BadState,
        BadState,
        Stay,
        Go(EStopLatched),
        BadState,
    ],
    /* Armed */
    [
        BadState,
        BadState,
        BadState,
        BadState,
        BadState,
        Go(Running),
        Go(Disarmed),
        Go(SafeState),
        Stay,
        Go(EStopLatched),
        BadState,
    ],
    /* Running */
    [
        BadState,
        BadState,
        BadState,
        Stay,
        BadState,
        BadState,
        Go(Stopping),
        Go(SafeState),
        Stay,
        Go(EStopLatched),
        BadState,
    ],
    /* Stopping */
    [
        BadState,
        BadState,
        BadState,
        Stay,
        BadState,
        BadState,
        BadState,
        Go(SafeState),
        Stay,
        Go(EStopLatched),
        BadState,
    ],
    /* SafeState */
    [
        BadState,
        BadState,
        BadState,
        BadState,
        BadState,
        BadState,
        Go(Disarmed),
        BadState,
        Stay,
        Go(EStopLatched),
        BadState,
    ],
    /* EStopLatched */
    [
        Latched,
        Latched,
        Latched,
        Latched,
        Latched,
        Latched,
        Latched,
        Latched,
        Stay,
        Stay,
        Go(Disarmed),
    ],
];

/// The rule for `cmd` in `state`.
pub const fn rule(state: BenchState, cmd: Cmd) -> Rule {
    TABLE[state as usize][cmd as usize]
}

// The row and column orders are the enums' discriminants.
const _: () = {
    let mut i = 0;
    while i < STATES.len() {
        assert!(STATES[i] as usize == i);
        i += 1;
    }
    let mut j = 0;
    while j < Cmd::ALL.len() {
        assert!(Cmd::ALL[j] as usize == j);
        j += 1;
    }
};

/// Transitions the MCU makes on its own (no command), for the document.
pub const SPONTANEOUS: [(&str, &str, &str); 4] = [
    (
        "Running",
        "Armed",
        "trajectory done (`RunFinished(TrajectoryDone)`; the trajectory is used up)",
    ),
    (
        "Stopping",
        "Armed",
        "the stop ramp reached 0° (`RunFinished(HostStop)`)",
    ),
    (
        "Armed, Running, Stopping",
        "SafeState",
        "a fault: limit, implausible sensor, heartbeat lost, internal (`Fault`, then `State`; a run ends with `RunFinished(<fault>)`)",
    ),
    ("any", "EStopLatched", "the board's hardware e-stop input"),
];

/// The state machine as the Markdown of SPEC.md §6 (generated: edit the
/// table here, then paste; a test checks that the SPEC holds it verbatim).
pub fn render_markdown(out: &mut impl core::fmt::Write) -> core::fmt::Result {
    out.write_str("| state \\ command |")?;
    for c in Cmd::ALL {
        write!(out, " {} |", c.name())?;
    }
    out.write_str("\n|---|")?;
    for _ in Cmd::ALL {
        out.write_str("---|")?;
    }
    out.write_str("\n")?;
    for s in STATES {
        write!(out, "| **{s:?}** |")?;
        for c in Cmd::ALL {
            match rule(s, c) {
                Stay => out.write_str(" Ack |")?,
                Go(to) => write!(out, " Ack → {to:?} |")?,
                BadState => out.write_str(" Nack(BadState) |")?,
                Latched => out.write_str(" Nack(EStopLatched) |")?,
            }
        }
        out.write_str("\n")?;
    }
    out.write_str("\nWithout a command:\n\n")?;
    for (from, to, why) in SPONTANEOUS {
        writeln!(out, "- {from} → {to}: {why}")?;
    }
    Ok(())
}
