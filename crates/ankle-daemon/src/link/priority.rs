//! Scheduling priority of the threads that keep the MCU's watchdog fed.
//!
//! The heartbeat must leave the host every [`super::HEARTBEAT_PERIOD`]
//! whatever else the machine does; the MCU's watchdog (90 ms by default)
//! trips otherwise, and it is right to. Measured on a 2-core machine with
//! `wrk` and compilers saturating both cores, a link thread under the normal
//! time-sharing policy sat idle-but-runnable for 20–940 ms after its timer
//! expired (its lock waits and its own work were < 2 ms), so the fix is the
//! scheduler's: the link thread runs under `SCHED_FIFO` at
//! [`LINK_RT_PRIORITY`] (it sleeps between bounded bursts of work: a read of
//! at most 4 KiB, a heartbeat, a command), and a realtime emulator child at
//! [`EMULATOR_RT_PRIORITY`] (its reader thread must see the heartbeats in
//! time, or the virtual MCU's watchdog trips for the emulator's own stall).
//! The kernel's real-time throttling (`sched_rt_runtime_us`, 95 % by
//! default) still bounds what a runaway real-time thread could take.
//!
//! Where the policy is refused (no `CAP_SYS_NICE`, a container without an
//! RT budget) the thread stays at the normal policy: that is logged, and
//! `/bench` shows it in `link.scheduling`.

use serde::Serialize;
use thread_priority::{
    RealtimeThreadSchedulePolicy, ThreadPriority, ThreadPriorityValue, ThreadSchedulePolicy,
    set_thread_priority_and_policy, thread_native_id,
};
use utoipa::ToSchema;

/// `SCHED_FIFO` priority of the daemon's link thread (1..=99; kernel IRQ
/// threads run at 50, above it).
pub const LINK_RT_PRIORITY: u8 = 40;
/// `SCHED_FIFO` priority of a realtime emulator child (the virtual MCU):
/// below the link, so on one free core the heartbeat goes first.
pub const EMULATOR_RT_PRIORITY: u8 = 30;

/// How a thread is scheduled.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, ToSchema)]
#[serde(tag = "policy", rename_all = "snake_case")]
pub enum Scheduling {
    /// Real-time, first-in first-out, at this priority.
    Fifo {
        /// `SCHED_FIFO` priority (1..=99).
        priority: u8,
    },
    /// The normal time-sharing policy.
    Normal {
        /// Why not real-time (the OS refused it, or it was not asked for).
        reason: String,
    },
}

impl Default for Scheduling {
    fn default() -> Self {
        Self::Normal {
            reason: "not set yet".into(),
        }
    }
}

impl std::fmt::Display for Scheduling {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Fifo { priority } => write!(f, "SCHED_FIFO {priority}"),
            Self::Normal { reason } => write!(f, "normal ({reason})"),
        }
    }
}

/// Put the calling thread under `SCHED_FIFO` at `priority`; on refusal it
/// keeps its policy and the answer says why.
pub fn raise_current_thread(priority: u8) -> Scheduling {
    let value = match ThreadPriorityValue::try_from(priority) {
        Ok(v) => v,
        Err(e) => {
            return Scheduling::Normal {
                reason: format!("priority {priority}: {e}"),
            };
        }
    };
    match set_thread_priority_and_policy(
        thread_native_id(),
        ThreadPriority::Crossplatform(value),
        ThreadSchedulePolicy::Realtime(RealtimeThreadSchedulePolicy::Fifo),
    ) {
        Ok(()) => Scheduling::Fifo { priority },
        Err(e) => Scheduling::Normal {
            reason: format!("SCHED_FIFO {priority} refused: {e}"),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_impossible_priority_is_refused_and_says_why() {
        // 100 is beyond the crate's (and Linux's) 1..=99.
        match raise_current_thread(100) {
            Scheduling::Normal { reason } => assert!(reason.contains("100"), "{reason}"),
            other => panic!("expected a refusal, got {other:?}"),
        }
    }

    #[test]
    fn scheduling_serializes_with_its_policy_named() {
        let fifo = serde_json::to_value(Scheduling::Fifo { priority: 40 }).expect("json");
        assert_eq!(fifo, serde_json::json!({"policy": "fifo", "priority": 40}));
        let normal = serde_json::to_value(Scheduling::Normal { reason: "x".into() }).expect("json");
        assert_eq!(
            normal,
            serde_json::json!({"policy": "normal", "reason": "x"})
        );
    }
}
