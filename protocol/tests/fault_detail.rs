//! Fault details in words.

use ankle_protocol::fault_detail::*;
use ankle_protocol::{FaultText, Reason};

#[test]
fn every_code_has_its_own_words() {
    let cases = [
        (Reason::SensorFault, SENSOR_ENCODER_JUMP, "encoder jump"),
        (Reason::SensorFault, SENSOR_FORCE_INVALID, "force reading"),
        (Reason::SensorFault, SENSOR_PRESSURE_A_INVALID, "side A"),
        (Reason::SensorFault, SENSOR_PRESSURE_B_INVALID, "side B"),
        (Reason::InternalFault, INTERNAL_TABLE_UNDERRUN, "underrun"),
        (Reason::InternalFault, INTERNAL_CLOCK_BACKWARDS, "clock"),
        (Reason::AngleLimit, 41_200, "41.200°"),
        (Reason::PressureLimit, 520, "0.520 MPa"),
        (Reason::ForceLimit, 123_456, "1234.56 N"),
        (Reason::HeartbeatLost, 95, "95 ms"),
    ];
    for (reason, detail, words) in cases {
        let text = FaultText { reason, detail }.to_string();
        assert!(text.contains(words), "{reason:?} {detail}: {text}");
    }
}
