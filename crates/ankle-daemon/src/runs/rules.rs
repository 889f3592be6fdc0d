//! The rules a run ends by, shared by the actor and the run's end: how
//! long it waits for the MCU, the MCU's reasons and faults in words, and the
//! run's sample period.

use std::time::Duration;

use ankle_protocol::{Configure, FaultText, Reason};

use crate::link::FirmwareInfo;

/// How long after the trajectory's end (or a terminal MCU state) a run
/// waits for the MCU's `RunFinished` before it is closed without it.
pub const END_GRACE: Duration = Duration::from_millis(1500);
/// A running run that receives no telemetry for this long fails.
/// A running run that receives no telemetry for this long fails — judged
/// on the arrival stamps the link thread puts on the frames as they come
/// off the wire, once every frame the link has handed over is taken.
pub const TELEMETRY_SILENCE: Duration = Duration::from_secs(5);
/// How long the silence must last with the link's deliveries taken at
/// every tick before it is declared: the link thread's own backlog (frames
/// it holds while the channel is full) reaches the channel meanwhile. A
/// silent bench thus fails within `TELEMETRY_SILENCE + SILENCE_CONFIRM`
/// (plus a tick); one that stops answering at all is lost far sooner
/// ([`crate::link::LOST_AFTER`]).
pub const SILENCE_CONFIRM: Duration = Duration::from_millis(500);

/// The MCU's end-of-run or state-change reason in words.
pub(super) fn reason_text(reason: Reason) -> String {
    match reason {
        Reason::HeartbeatLost => "heartbeat lost (MCU watchdog)".into(),
        Reason::AngleLimit => "limit: angle".into(),
        Reason::PressureLimit => "limit: pressure".into(),
        Reason::ForceLimit => "limit: force".into(),
        Reason::SensorFault => "fault: sensor".into(),
        Reason::InternalFault => "fault: MCU internal".into(),
        Reason::McuReset => "MCU reset".into(),
        Reason::ConfigInvalid => "configuration rejected by the MCU".into(),
        Reason::HostAbort => "aborted (host)".into(),
        Reason::HostStop => "stopped (host)".into(),
        Reason::EStop => "e-stop".into(),
        Reason::EStopReset => "e-stop reset".into(),
        other => format!("{other:?}"),
    }
}

/// A `Fault` in words: its reason and what its detail means (the
/// protocol's [`FaultText`], the table both ends share).
pub fn fault_words(reason: Reason, detail: i32) -> String {
    FaultText { reason, detail }.to_string()
}

/// The run's sample period, µs: the configured one (control period ×
/// telemetry divider), or the MCU's declared highest rate if that is slower.
pub(super) fn sample_period_us(configure: &Configure, firmware: Option<&FirmwareInfo>) -> u64 {
    let configured =
        u64::from(configure.control_period_us) * u64::from(configure.telemetry_divider);
    let declared = firmware
        .map(|f| f.max_telemetry_hz)
        .filter(|hz| *hz > 0)
        .map_or(0, |hz| 1_000_000 / u64::from(hz));
    configured.max(declared)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fault_details_are_in_words() {
        assert_eq!(
            fault_words(
                Reason::SensorFault,
                ankle_protocol::fault_detail::SENSOR_FORCE_INVALID
            ),
            "sensor fault: force reading invalid"
        );
        assert!(fault_words(Reason::AngleLimit, 31_250).contains("31.250°"));
        assert!(fault_words(Reason::HeartbeatLost, 95).contains("95 ms"));
    }
}
