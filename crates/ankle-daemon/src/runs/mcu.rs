//! What the run manager knows of the MCU: whether it is connected, the
//! state it last reported, its e-stop latch, and whether it must be brought
//! back to a known state (after a run that ended abnormally) before the
//! next run is claimed.

use ankle_protocol::{BenchState, Reason, StateFlags};

use super::commands::BenchView;

/// The MCU as the actor follows it (see the module documentation).
#[derive(Debug, Default)]
pub(super) struct McuTracker {
    connected: bool,
    /// The last state and reason the MCU reported (or an acknowledged
    /// command implies), while connected.
    state: Option<(BenchState, Reason)>,
    estop_latched: bool,
    /// Whether `estop_latched` reflects the connected MCU yet.
    latch_known: bool,
    /// A run (this id) ended abnormally: the MCU is to be brought back to
    /// a known state before the next claim.
    resync_due: Option<i64>,
}

impl McuTracker {
    /// The link is up: the latch is to be learnt again.
    pub(super) fn on_connected(&mut self) {
        self.connected = true;
        self.latch_known = false;
    }

    /// The link is down: nothing is known of the MCU's state.
    pub(super) fn on_disconnected(&mut self) {
        self.connected = false;
        self.state = None;
    }

    pub(super) fn connected(&self) -> bool {
        self.connected
    }

    /// Connected and not latched: a run may start.
    pub(super) fn can_start(&self) -> bool {
        self.connected && !self.estop_latched
    }

    /// A state change the MCU reported.
    pub(super) fn on_state(&mut self, state: BenchState, reason: Reason) {
        self.state = Some((state, reason));
        match state {
            BenchState::EStopLatched => self.estop_latched = true,
            BenchState::Disarmed if reason == Reason::EStopReset => self.estop_latched = false,
            _ => {}
        }
    }

    /// A sample's flags. After a (re)connect the latch is learnt from the
    /// first sample; from then on from the state changes (a sample queued
    /// before an `EStopReset` must not latch it again).
    pub(super) fn on_telemetry_flags(&mut self, flags: StateFlags) {
        if !self.latch_known {
            self.estop_latched = flags.contains(StateFlags::ESTOP_LATCHED);
            self.latch_known = true;
        }
    }

    /// `EStop` acknowledged: the MCU is latched (its state change follows).
    pub(super) fn estop_acknowledged(&mut self) {
        self.estop_latched = true;
        self.state = Some((BenchState::EStopLatched, Reason::EStop));
    }

    /// `EStopReset` acknowledged: the MCU is Disarmed (its state change follows).
    pub(super) fn estop_reset_acknowledged(&mut self) {
        self.estop_latched = false;
        self.state = Some((BenchState::Disarmed, Reason::EStopReset));
    }

    /// The state the MCU last reported, if any.
    pub(super) fn state(&self) -> Option<BenchState> {
        self.state.map(|(s, _)| s)
    }

    /// The MCU said it is in its safe state (or latched).
    pub(super) fn is_safe(&self) -> bool {
        matches!(
            self.state(),
            Some(BenchState::SafeState | BenchState::EStopLatched)
        )
    }

    /// Run `id` ended abnormally: bring the MCU back before the next claim.
    pub(super) fn resync_after(&mut self, id: i64) {
        self.resync_due = Some(id);
    }

    /// The run after whose abnormal end the MCU is still to be brought back.
    pub(super) fn resync_due(&self) -> Option<i64> {
        self.resync_due
    }

    /// The MCU was brought back to a known state.
    pub(super) fn resynced(&mut self) {
        self.resync_due = None;
    }

    /// Its part of the bench's view.
    pub(super) fn fill_view(&self, v: &mut BenchView) {
        v.mcu_state = self.state.map(|(s, _)| format!("{s:?}"));
        v.mcu_state_reason = self.state.map(|(_, r)| format!("{r:?}"));
        v.estop_latched = self.estop_latched;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_latch_is_learnt_from_the_first_sample_then_from_state_changes() {
        let mut mcu = McuTracker::default();
        mcu.on_connected();
        mcu.on_telemetry_flags(StateFlags(StateFlags::ESTOP_LATCHED));
        assert!(!mcu.can_start());
        mcu.estop_reset_acknowledged();
        // A sample queued before the reset does not latch it again.
        mcu.on_telemetry_flags(StateFlags(StateFlags::ESTOP_LATCHED));
        assert!(mcu.can_start());
        mcu.on_state(BenchState::EStopLatched, Reason::EStop);
        assert!(!mcu.can_start() && mcu.is_safe());
        mcu.on_state(BenchState::Disarmed, Reason::EStopReset);
        assert!(mcu.can_start());
        // After a reconnect the next sample says again.
        mcu.on_disconnected();
        assert_eq!((mcu.connected(), mcu.state()), (false, None));
        mcu.on_connected();
        mcu.on_telemetry_flags(StateFlags(StateFlags::ESTOP_LATCHED));
        assert!(!mcu.can_start());
    }

    #[test]
    fn a_resync_is_due_until_done() {
        let mut mcu = McuTracker::default();
        assert_eq!(mcu.resync_due(), None);
        mcu.resync_after(7);
        assert_eq!(mcu.resync_due(), Some(7));
        mcu.resynced();
        assert_eq!(mcu.resync_due(), None);
    }
}
