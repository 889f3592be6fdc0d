//! The MCU's state as the host has been told it, followed by the session
//! in the order the MCU's frames arrive: every `State` message, the state
//! the telemetry flags show, and — the moment an answer comes — the
//! transition the protocol's table gives an accepted command
//! (`ankle_protocol::contract::rule`), so that a command sent right after
//! another's `Ack` already meets the state that `Ack` led to.
//!
//! [`super::BenchClient`] consults it before sending: what the table
//! refuses in the state the host knows is refused locally, named, and never
//! sent (the MCU would refuse it). While the state is unknown (a new
//! session, an ambiguous or contradicted report) nothing is refused locally.
//! Shared lock-free with the client (one atomic byte).

use std::sync::Arc;
use std::sync::atomic::{AtomicU8, Ordering};

use ankle_protocol::contract::{Rule, STATES, rule};
use ankle_protocol::{BenchState, CommandKind, ErrorCode, McuToHost, StateFlags};

const UNKNOWN: u8 = u8::MAX;

/// The tracked state (cheap to clone; clones share it).
#[derive(Debug, Clone)]
pub(crate) struct TrackedState(Arc<AtomicU8>);

impl Default for TrackedState {
    fn default() -> Self {
        Self(Arc::new(AtomicU8::new(UNKNOWN)))
    }
}

impl TrackedState {
    /// The state the host knows, `None` while unknown.
    pub(crate) fn get(&self) -> Option<BenchState> {
        let v = self.0.load(Ordering::Acquire);
        STATES.into_iter().find(|s| *s as u8 == v)
    }

    pub(crate) fn set(&self, state: Option<BenchState>) {
        self.0
            .store(state.map_or(UNKNOWN, |s| s as u8), Ordering::Release);
    }

    /// A message from the MCU, in the order received.
    pub(crate) fn follow(&self, msg: &McuToHost) {
        self.set(after_message(self.get(), msg));
    }

    /// The MCU answered `command`: accepted (`Ok`) or refused with a code.
    pub(crate) fn answered(&self, command: CommandKind, answer: Result<(), ErrorCode>) {
        self.set(after_answer(self.get(), command, answer));
    }

    /// Whether the table refuses `command` in the state the host knows: that
    /// state and the MCU's would-be code.
    pub(crate) fn forbids(&self, command: CommandKind) -> Option<(BenchState, ErrorCode)> {
        let state = self.get()?;
        match rule(state, command) {
            Rule::Refuse(code) => Some((state, code)),
            Rule::Stay | Rule::Go(..) | Rule::Platform => None,
        }
    }
}

/// The state after `msg`, from `current`.
pub(crate) fn after_message(current: Option<BenchState>, msg: &McuToHost) -> Option<BenchState> {
    match msg {
        McuToHost::State(change) => Some(change.state),
        McuToHost::Telemetry(t) => from_flags(current, t.flags),
        _ => current,
    }
}

/// The state the telemetry flags show. `ARMED` without `RUNNING` is Armed
/// or Stopping: the one already known stays; otherwise unknown.
pub(crate) fn from_flags(current: Option<BenchState>, flags: u8) -> Option<BenchState> {
    let f = StateFlags(flags);
    if f.contains(StateFlags::ESTOP_LATCHED) {
        Some(BenchState::EStopLatched)
    } else if f.contains(StateFlags::SAFE_STATE) {
        Some(BenchState::SafeState)
    } else if f.contains(StateFlags::RUNNING) {
        Some(BenchState::Running)
    } else if f.contains(StateFlags::ARMED) {
        match current {
            Some(s @ (BenchState::Armed | BenchState::Stopping)) => Some(s),
            _ => None,
        }
    } else {
        Some(BenchState::Disarmed)
    }
}

/// The state after the MCU's answer to `command`.
pub(crate) fn after_answer(
    current: Option<BenchState>,
    command: CommandKind,
    answer: Result<(), ErrorCode>,
) -> Option<BenchState> {
    match answer {
        // EStop latches from every state, known or not.
        Ok(()) if command == CommandKind::EStop => Some(BenchState::EStopLatched),
        Ok(()) => match rule(current?, command) {
            Rule::Go(to, _) => Some(to),
            Rule::Stay | Rule::Platform => current,
            // Accepted where the table refuses: we were wrong.
            Rule::Refuse(_) => None,
        },
        Err(ErrorCode::EStopLatched) => Some(BenchState::EStopLatched),
        // The state machine refused what we thought it takes, or the
        // handshake is gone: we do not know.
        Err(ErrorCode::BadState | ErrorCode::NoHandshake) => match current {
            Some(s) if matches!(rule(s, command), Rule::Refuse(ErrorCode::BadState)) => current,
            _ => None,
        },
        // Preconditions and contents change nothing.
        Err(_) => current,
    }
}
