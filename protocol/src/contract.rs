//! The contract between host and MCU, stated once and executed where it is
//! stated: the command table ([`CommandKind`], one line per command naming
//! its request and its reply, after postcard-rpc's `endpoints!` table) and
//! the MCU's state machine as data ([`rule`]) and as the one function that
//! decides what the MCU does with a command ([`decide`]) or with an event of
//! its own ([`on_event`]).
//!
//! Every MCU executes these functions — the firmware's `wire::Mcu` (the
//! virtual bench, the PIL and the STM32F103 binaries), the e2e tests' fake
//! MCU — and the daemon's `BenchClient` consults [`rule`] to refuse locally
//! what the table forbids. `protocol/SPEC.md` §4.2 and §6.1 hold
//! [`render_reply_table`] and [`render_state_machine`] verbatim (a test
//! compares them).
//!
//! What the functions decide is the *contract*: state, answer kind, refusal
//! code of the state and preconditions, the `State` message and its reason,
//! whether a run starts or ends. What they cannot see — the contents of a
//! `Configure`, a trajectory or a chunk — the executor checks after an
//! [`Verdict::Accept`], refusing with the content's code (`BadConfig`,
//! `BadTrajectory`, `ChunkOutOfOrder`, `Busy`, `TableFull`) and changing
//! nothing; so the precedence of refusals is fixed: handshake, e-stop latch,
//! state, configuration, trajectory, content ([`PRECEDENCE`]).

use crate::messages::{BenchState, EmulatorCommand, ErrorCode, HostToMcu, Reason, StateChange};
use crate::version::check_handshake;

/// The kind of reply that accepts a command (a refusal is always `Nack`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Reply {
    /// `McuToHost::HelloReply` (it carries no `seq`: it answers the newest `Hello`).
    HelloReply,
    /// `McuToHost::Ack { seq }`.
    Ack,
    /// `McuToHost::ChunkAck { seq, next_offset, window }`.
    ChunkAck,
}

impl Reply {
    /// The reply's message name.
    pub const fn name(self) -> &'static str {
        match self {
            Reply::HelloReply => "HelloReply",
            Reply::Ack => "Ack",
            Reply::ChunkAck => "ChunkAck",
        }
    }
}

/// The command table: one line per command, `Kind => request pattern,
/// reply, [refusals of its content]`.
macro_rules! commands {
    ($($(#[$doc:meta])* $kind:ident => $pat:pat, $reply:ident, [$($content:ident),*];)*) => {
        /// Which host command a [`HostToMcu`] is (its table column).
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        #[repr(u8)]
        pub enum CommandKind {
            $($(#[$doc])* $kind,)*
        }

        impl CommandKind {
            /// Every command, in wire (variant index) order.
            pub const ALL: &'static [CommandKind] = &[$(CommandKind::$kind,)*];

            /// The message's name on the wire.
            pub const fn name(self) -> &'static str {
                match self {
                    $(CommandKind::$kind => stringify!($kind),)*
                }
            }

            /// The reply that accepts it.
            pub const fn reply(self) -> Reply {
                match self {
                    $(CommandKind::$kind => Reply::$reply,)*
                }
            }

            /// The codes the MCU refuses its *content* with (after the
            /// state machine accepted it; see [`PRECEDENCE`]).
            pub const fn content_refusals(self) -> &'static [ErrorCode] {
                match self {
                    $(CommandKind::$kind => &[$(ErrorCode::$content),*],)*
                }
            }
        }

        impl HostToMcu {
            /// Which command this is.
            pub const fn kind(&self) -> CommandKind {
                match self {
                    $($pat => CommandKind::$kind,)*
                }
            }
        }
    };
}

commands! {
    /// `Hello`: the handshake.
    Hello => HostToMcu::Hello { .. }, HelloReply, [VersionMismatch, FingerprintMismatch];
    /// `Configure`.
    Configure => HostToMcu::Configure(_), Ack, [BadConfig];
    /// `SetTrajectory`.
    SetTrajectory => HostToMcu::SetTrajectory(_), Ack, [BadTrajectory];
    /// `BeginPoints`.
    BeginPoints => HostToMcu::BeginPoints { .. }, ChunkAck, [BadTrajectory];
    /// `PointsChunk` (an empty one at `next_offset` is a poll of the window).
    PointsChunk => HostToMcu::PointsChunk { .. }, ChunkAck, [ChunkOutOfOrder, Busy, TableFull, BadTrajectory];
    /// `Arm`.
    Arm => HostToMcu::Arm, Ack, [BadTrajectory];
    /// `Start`.
    Start => HostToMcu::Start, Ack, [];
    /// `Stop`.
    Stop => HostToMcu::Stop, Ack, [];
    /// `Abort`.
    Abort => HostToMcu::Abort, Ack, [];
    /// `Heartbeat`.
    Heartbeat => HostToMcu::Heartbeat { .. }, Ack, [];
    /// `EStop`.
    EStop => HostToMcu::EStop, Ack, [];
    /// `EStopReset`.
    EStopReset => HostToMcu::EStopReset, Ack, [];
    /// `Emulator(..)`: answered by the platform.
    Emulator => HostToMcu::Emulator(_), Ack, [NotVirtual, BadConfig, BadState];
}

impl core::fmt::Display for CommandKind {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

// The table's order is the wire's variant order.
const _: () = {
    let mut i = 0;
    while i < CommandKind::ALL.len() {
        assert!(CommandKind::ALL[i] as usize == i);
        i += 1;
    }
};

/// Every supervisor state, in discriminant order (the table's rows).
pub const STATES: [BenchState; 6] = [
    BenchState::Disarmed,
    BenchState::Armed,
    BenchState::Running,
    BenchState::Stopping,
    BenchState::SafeState,
    BenchState::EStopLatched,
];

/// Rate at which a controlled stop (`Stop` while Running) ramps the desired
/// angle to 0°, degrees per second; at 0° the MCU is Armed
/// ([`McuEvent::StopRampDone`]).
pub const STOP_RAMP_RATE_DEG_S: f32 = 20.0;

/// What a state does with a command, before any precondition.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rule {
    /// Accepted; the state does not change (no `State` message).
    Stay,
    /// Accepted; the supervisor goes to this state for this reason (a
    /// `State` message follows the answer).
    Go(BenchState, Reason),
    /// Refused with this code.
    Refuse(ErrorCode),
    /// The platform answers (`Emulator(..)`: a virtual bench carries it
    /// out, real hardware answers `Nack(NotVirtual)`); [`decide`] refuses
    /// `ResetPlant` while Armed, Running or Stopping (`BadState`).
    Platform,
}

/// The state table: what `state` does with `command` (the handshake done).
pub const fn rule(state: BenchState, command: CommandKind) -> Rule {
    use BenchState::{Armed, Disarmed, EStopLatched, Running, SafeState, Stopping};
    use CommandKind as C;
    match (command, state) {
        (C::Hello | C::Heartbeat, _) => Rule::Stay,
        (C::Emulator, _) => Rule::Platform,
        (C::EStop, EStopLatched) => Rule::Stay,
        (C::EStop, _) => Rule::Go(EStopLatched, Reason::EStop),
        (C::EStopReset, EStopLatched) => Rule::Go(Disarmed, Reason::EStopReset),
        (C::EStopReset, _) => Rule::Refuse(ErrorCode::BadState),
        (_, EStopLatched) => Rule::Refuse(ErrorCode::EStopLatched),
        (C::Configure | C::SetTrajectory | C::BeginPoints, Disarmed) => Rule::Stay,
        (C::PointsChunk, Disarmed | Running | Stopping) => Rule::Stay,
        (C::Arm, Disarmed) => Rule::Go(Armed, Reason::HostCommand),
        (C::Start, Armed) => Rule::Go(Running, Reason::HostCommand),
        (C::Stop, Running) => Rule::Go(Stopping, Reason::HostStop),
        (C::Stop, Armed | SafeState) => Rule::Go(Disarmed, Reason::HostStop),
        (C::Abort, Armed | Running | Stopping) => Rule::Go(SafeState, Reason::HostAbort),
        _ => Rule::Refuse(ErrorCode::BadState),
    }
}

/// Where the link's handshake stands on the MCU.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Handshake {
    /// No `Hello` yet since the MCU started: it sends nothing and answers
    /// nothing but `Hello` (and obeys `EStop`).
    Pending,
    /// The last `Hello` matched.
    Done,
    /// The last `Hello` did not match: everything but `Hello` and `EStop`
    /// is refused `Nack(NoHandshake)` and no telemetry flows.
    Refused,
}

/// The trajectory the MCU holds, as the preconditions see it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Loaded {
    /// None (never set, or used up by a run).
    None,
    /// A parametric trajectory (`SetTrajectory`).
    Parametric,
    /// A point table (`BeginPoints`); `armable` once it is complete or
    /// fills the MCU's buffer (the rest streams during the run).
    Table {
        /// Whether `Arm` may take it.
        armable: bool,
    },
}

/// What the state machine sees of an MCU.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct McuView {
    /// The handshake.
    pub handshake: Handshake,
    /// The supervisor's state.
    pub state: BenchState,
    /// A valid `Configure` was accepted since the MCU started.
    pub configured: bool,
    /// The trajectory held.
    pub trajectory: Loaded,
    /// A run is in progress (from an accepted `Start` to its `RunFinished`).
    pub run_in_progress: bool,
}

impl McuView {
    /// An MCU at power-up or after a reset.
    pub const POWER_UP: McuView = McuView {
        handshake: Handshake::Pending,
        state: BenchState::Disarmed,
        configured: false,
        trajectory: Loaded::None,
        run_in_progress: false,
    };
}

/// What an accepted command or an event changes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Change {
    /// The `State` message sent (after the answer), when the state changes.
    pub state: Option<StateChange>,
    /// A run begins (an accepted `Start`).
    pub run_starts: bool,
    /// The run in progress ends: `RunFinished { reason: state.reason }`
    /// follows the `State` (after a virtual bench's `PlantReport`).
    pub run_ends: bool,
    /// The trajectory is used up (the host sends a new one before the next `Arm`).
    pub consumes_trajectory: bool,
}

impl Change {
    /// The view after this change (the executor updates `configured` and
    /// the trajectory's fill itself, from the content it accepted).
    pub const fn apply(&self, view: &McuView) -> McuView {
        let mut v = *view;
        if let Some(s) = self.state {
            v.state = s.state;
        }
        if self.run_starts {
            v.run_in_progress = true;
        }
        if self.run_ends {
            v.run_in_progress = false;
        }
        if self.consumes_trajectory {
            v.trajectory = Loaded::None;
        }
        v
    }
}

/// What the MCU does with one host command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Not answered at all (before the first successful handshake).
    Ignore,
    /// Refused: `Nack { seq, code }`; nothing changes.
    Refuse(ErrorCode),
    /// The handshake: `Hello` matched (`HelloReply`, handshake `Done`) or
    /// did not (`Nack(code)`, handshake `Refused`).
    Hello(Result<(), ErrorCode>),
    /// Accepted as far as the contract sees — the executor still checks the
    /// content, and on a content error refuses with its code instead —
    /// answered with `reply`, then `change`.
    Accept {
        /// The answer.
        reply: Reply,
        /// What follows it.
        change: Change,
    },
    /// For the platform to answer (`Emulator(..)`).
    Platform,
}

/// The order in which refusals are decided when several apply (the first
/// that applies is the one answered).
pub const PRECEDENCE: [&str; 6] = [
    "`NoHandshake` (after a refused `Hello`; before any `Hello` nothing is answered)",
    "`EStopLatched` (the latch)",
    "`BadState` (the state table)",
    "`NotConfigured`",
    "`NoTrajectory`",
    "the content: `BadConfig`, `BadTrajectory`, `ChunkOutOfOrder`, `Busy`, `TableFull`",
];

/// The one function that decides what an MCU in `view` does with `msg`.
pub fn decide(view: &McuView, msg: &HostToMcu) -> Verdict {
    let command = msg.kind();
    if let HostToMcu::Hello {
        protocol_version,
        schema_fingerprint,
    } = msg
    {
        return Verdict::Hello(
            match check_handshake(*protocol_version, *schema_fingerprint) {
                Ok(()) => Ok(()),
                Err(e) if e.version_differs() => Err(ErrorCode::VersionMismatch),
                Err(_) => Err(ErrorCode::FingerprintMismatch),
            },
        );
    }
    match (view.handshake, command) {
        (Handshake::Done, _) | (_, CommandKind::EStop) => {}
        (Handshake::Pending, _) => return Verdict::Ignore,
        (Handshake::Refused, _) => return Verdict::Refuse(ErrorCode::NoHandshake),
    }
    match admit(view, command) {
        Ok(Some(change)) => Verdict::Accept {
            reply: command.reply(),
            change,
        },
        // The one state rule of the platform commands: the plant is not
        // reset under a bench that holds or drives it.
        Ok(None)
            if matches!(msg, HostToMcu::Emulator(EmulatorCommand::ResetPlant { .. }))
                && view.state.is_active() =>
        {
            Verdict::Refuse(ErrorCode::BadState)
        }
        Ok(None) => Verdict::Platform,
        Err(code) => Verdict::Refuse(code),
    }
}

/// The state table and the preconditions (everything of [`decide`] but the
/// handshake): the change an accepted `command` makes, `None` for a
/// platform command, or the refusal code.
pub const fn admit(view: &McuView, command: CommandKind) -> Result<Option<Change>, ErrorCode> {
    use CommandKind as C;
    let (to, reason) = match rule(view.state, command) {
        Rule::Refuse(code) => return Err(code),
        Rule::Platform => return Ok(None),
        Rule::Stay => (None, Reason::None),
        Rule::Go(to, reason) => (Some(to), reason),
    };
    match command {
        C::SetTrajectory | C::BeginPoints | C::PointsChunk | C::Arm if !view.configured => {
            return Err(ErrorCode::NotConfigured);
        }
        C::Arm
            if !matches!(
                view.trajectory,
                Loaded::Parametric | Loaded::Table { armable: true }
            ) =>
        {
            return Err(ErrorCode::NoTrajectory);
        }
        C::PointsChunk if !matches!(view.trajectory, Loaded::Table { .. }) => {
            return Err(ErrorCode::NoTrajectory);
        }
        C::Start if matches!(view.trajectory, Loaded::None) => {
            return Err(ErrorCode::NoTrajectory);
        }
        _ => {}
    }
    let state = match to {
        Some(state) => Some(StateChange { state, reason }),
        None => None,
    };
    let leaves_run = match to {
        Some(s) => !s.is_controlling(),
        None => false,
    };
    // Arm and Start keep the trajectory; leaving the run's states for the
    // safe state, the latch or Disarmed uses it up.
    let consumes = matches!(
        to,
        Some(BenchState::SafeState | BenchState::EStopLatched | BenchState::Disarmed)
    );
    Ok(Some(Change {
        state,
        run_starts: matches!(command, C::Start),
        run_ends: view.run_in_progress && leaves_run,
        consumes_trajectory: consumes,
    }))
}

/// Something the MCU notices on its own, in a control period.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum McuEvent {
    /// The trajectory reached its `duration_s`.
    TrajectoryDone,
    /// The stop ramp reached 0° ([`STOP_RAMP_RATE_DEG_S`]).
    StopRampDone,
    /// A fault: a limit, an implausible sensor, the heartbeat lost, an
    /// internal fault (clock backwards, point table underrun). Its reason.
    Fault(Reason),
    /// The board's hardware e-stop input.
    HardwareEStop,
}

/// The command-less transitions: what `event` changes in `view` (`None`:
/// nothing — the event does not apply in this state). A fault's `Fault`
/// message goes before the `State`.
pub const fn on_event(view: &McuView, event: McuEvent) -> Option<Change> {
    use BenchState::{Armed, EStopLatched, Running, SafeState, Stopping};
    let (to, reason) = match (event, view.state) {
        (McuEvent::TrajectoryDone, Running) => (Armed, Reason::TrajectoryDone),
        (McuEvent::StopRampDone, Stopping) => (Armed, Reason::HostStop),
        (McuEvent::Fault(reason), Armed | Running | Stopping) => (SafeState, reason),
        (McuEvent::HardwareEStop, s) if !matches!(s, EStopLatched) => (EStopLatched, Reason::EStop),
        _ => return None,
    };
    Some(Change {
        state: Some(StateChange { state: to, reason }),
        run_starts: false,
        run_ends: view.run_in_progress,
        consumes_trajectory: true,
    })
}

/// What the MCU sends at the end of a run, in this order (the optional ones
/// only where they apply).
pub const RUN_END_ORDER: [&str; 5] = [
    "`Fault { reason, detail }` (a fault only)",
    "`State { state, reason }`",
    "`PlantReport` (a virtual bench only)",
    "`Log(Info)` (the PIL firmware only: the instructions its control steps took)",
    "`RunFinished { samples, reason }` (the `State`'s reason)",
];

const fn rule_cell(
    state: BenchState,
    command: CommandKind,
) -> (&'static str, Option<(BenchState, Reason)>) {
    match rule(state, command) {
        Rule::Stay => (command.reply().name(), None),
        Rule::Go(to, reason) => (command.reply().name(), Some((to, reason))),
        Rule::Refuse(ErrorCode::BadState) => ("Nack(BadState)", None),
        Rule::Refuse(ErrorCode::EStopLatched) => ("Nack(EStopLatched)", None),
        Rule::Refuse(_) => ("Nack", None),
        Rule::Platform => ("platform", None),
    }
}

/// The columns of the state table (`Hello` and `Emulator` are rules of
/// their own, stated under the table).
const TABLE_COMMANDS: [CommandKind; 11] = [
    CommandKind::Configure,
    CommandKind::SetTrajectory,
    CommandKind::BeginPoints,
    CommandKind::PointsChunk,
    CommandKind::Arm,
    CommandKind::Start,
    CommandKind::Stop,
    CommandKind::Abort,
    CommandKind::Heartbeat,
    CommandKind::EStop,
    CommandKind::EStopReset,
];

/// The state machine as the Markdown of SPEC.md §6.1 (a test checks that
/// the SPEC holds it verbatim).
pub fn render_state_machine(out: &mut impl core::fmt::Write) -> core::fmt::Result {
    out.write_str("| state \\ command |")?;
    for c in TABLE_COMMANDS {
        write!(out, " {} |", c.name())?;
    }
    out.write_str("\n|---|")?;
    for _ in TABLE_COMMANDS {
        out.write_str("---|")?;
    }
    out.write_str("\n")?;
    for s in STATES {
        write!(out, "| **{s:?}** |")?;
        for c in TABLE_COMMANDS {
            match rule_cell(s, c) {
                (answer, None) => write!(out, " {answer} |")?,
                (answer, Some((to, reason))) => write!(out, " {answer} → {to:?} ({reason:?}) |")?,
            }
        }
        out.write_str("\n")?;
    }
    out.write_str(
        "\n`X → S (R)`: accepted with X, then `State { state: S, reason: R }`; a bare X: \
         accepted, no `State`. `Hello` is answered in every state (§6); `Emulator(..)` by the \
         platform in every state (§4.6).\n",
    )?;
    out.write_str("\nWithout a command (a run in progress ends with it):\n\n")?;
    let events: [(McuEvent, &str); 4] = [
        (McuEvent::TrajectoryDone, "trajectory done"),
        (McuEvent::StopRampDone, "the stop ramp reached 0°"),
        (
            McuEvent::Fault(Reason::AngleLimit),
            "a fault (reason R: a limit, `SensorFault`, `HeartbeatLost`, `InternalFault`)",
        ),
        (McuEvent::HardwareEStop, "the board's hardware e-stop input"),
    ];
    for (event, what) in events {
        out.write_str("- ")?;
        out.write_str(what)?;
        out.write_str(":")?;
        let mut first = true;
        for s in STATES {
            let view = McuView {
                state: s,
                ..McuView::POWER_UP
            };
            if let Some(Change {
                state: Some(change),
                ..
            }) = on_event(&view, event)
            {
                let reason = match event {
                    McuEvent::Fault(_) => "R",
                    _ => reason_name(change.reason),
                };
                write!(
                    out,
                    "{} {s:?} → {:?} ({reason})",
                    if first { "" } else { "," },
                    change.state
                )?;
                first = false;
            }
        }
        out.write_str("\n")?;
    }
    out.write_str("\nAt the end of a run the MCU sends, in this order: ")?;
    for (i, m) in RUN_END_ORDER.iter().enumerate() {
        write!(out, "{}{}. {m}", if i == 0 { "" } else { "; " }, i + 1)?;
    }
    out.write_str(".\n\nRefusals, when several apply, in this order: ")?;
    for (i, p) in PRECEDENCE.iter().enumerate() {
        write!(out, "{}{}. {p}", if i == 0 { "" } else { "; " }, i + 1)?;
    }
    out.write_str(".\n")
}

const fn reason_name(r: Reason) -> &'static str {
    match r {
        Reason::TrajectoryDone => "TrajectoryDone",
        Reason::HostStop => "HostStop",
        Reason::EStop => "EStop",
        _ => "?",
    }
}

/// The command table as the Markdown of SPEC.md §4.2's reply column (a
/// test checks that the SPEC holds it verbatim).
pub fn render_reply_table(out: &mut impl core::fmt::Write) -> core::fmt::Result {
    out.write_str(
        "| idx | command | accepted with | refused, by the state machine (§6.1) | refused, for its content |\n|---|---|---|---|---|\n",
    )?;
    for (i, c) in CommandKind::ALL.iter().enumerate() {
        write!(out, "| {i} | `{}` | `{}` | ", c.name(), c.reply().name())?;
        let mut codes: [Option<ErrorCode>; 4] = [None; 4];
        let mut n = 0;
        for s in STATES {
            let view = McuView {
                handshake: Handshake::Done,
                state: s,
                configured: false,
                trajectory: Loaded::None,
                run_in_progress: false,
            };
            for v in [
                view,
                McuView {
                    configured: true,
                    ..view
                },
            ] {
                if let Err(code) = admit(&v, *c)
                    && !codes[..n].contains(&Some(code))
                    && n < codes.len()
                {
                    codes[n] = Some(code);
                    n += 1;
                }
            }
        }
        if n == 0 {
            out.write_str("—")?;
        }
        for (k, code) in codes[..n].iter().flatten().enumerate() {
            write!(out, "{}`{code:?}`", if k == 0 { "" } else { ", " })?;
        }
        out.write_str(" | ")?;
        if c.content_refusals().is_empty() {
            out.write_str("—")?;
        }
        for (k, code) in c.content_refusals().iter().enumerate() {
            write!(out, "{}`{code:?}`", if k == 0 { "" } else { ", " })?;
        }
        out.write_str(" |\n")?;
    }
    out.write_str(
        "\nAfter a refused `Hello` every command but `Hello` and `EStop` is refused \
         `NoHandshake`; before any `Hello` nothing is answered but `Hello` and `EStop`.\n",
    )
}
