//! The one place where the core's SI samples become the wire's integers
//! (millidegrees, centinewtons, kPa, per mille).

use ankle_protocol::{self as proto, Telemetry};

use crate::controller::ControlSample;

/// The telemetry sample of one control period.
pub fn telemetry(s: &ControlSample) -> Telemetry {
    Telemetry {
        mcu_time_us: s.mcu_time_us,
        sample_seq: s.sample_seq,
        encoder_counts: s.encoder_counts,
        desired_angle_mdeg: proto::deg_to_mdeg(f64::from(s.desired_angle_deg)),
        force_cn: proto::n_to_cn(f64::from(s.force_n)),
        pressure_a_kpa: proto::mpa_to_kpa(f64::from(s.pressure_a_mpa)),
        pressure_b_kpa: proto::mpa_to_kpa(f64::from(s.pressure_b_mpa)),
        valve_mask: s.valve_mask(),
        recruited_a: s.recruited_a,
        recruited_b: s.recruited_b,
        duty_a_permille: s.duty_a_permille,
        duty_b_permille: s.duty_b_permille,
        flags: s.flags,
    }
}
