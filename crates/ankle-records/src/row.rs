//! Interim copy of `ankle_analysis::SampleRow` (branch `rows`, issue 18)
//! until that branch is merged; then this file goes and `lib.rs` re-exports
//! the analysis crate's type. Same fields, same order, same units.

use ankle_protocol::Telemetry;
use serde::{Deserialize, Serialize};

/// One telemetry sample as every consumer of samples sees it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SampleRow {
    /// Host receive time, µs since the run started on the host.
    pub host_rx_us: Option<u64>,
    /// MCU clock at the sample, µs.
    pub mcu_time_us: u64,
    /// Telemetry sample sequence number.
    pub sample_seq: u32,
    /// Desired angle θd, degrees.
    pub desired_deg: f64,
    /// Measured angle θ, degrees.
    pub angle_deg: f64,
    /// Angle error θd − θ, degrees.
    pub error_deg: f64,
    /// Force transducer F_A − F_B, newtons.
    pub force_n: f64,
    /// Pressure of side A, kPa gauge.
    pub pressure_a_kpa: u16,
    /// Pressure of side B, kPa gauge.
    pub pressure_b_kpa: u16,
    /// Valve bitmask.
    pub valve_mask: u8,
    /// PMAs recruited on side A.
    pub recruited_a: u8,
    /// PMAs recruited on side B.
    pub recruited_b: u8,
    /// PWM duty of side A, per mille.
    pub duty_a_permille: u16,
    /// PWM duty of side B, per mille.
    pub duty_b_permille: u16,
    /// State flags.
    pub flags: u8,
    /// Plant truth: tendon force of side A, N.
    pub tendon_force_a_n: Option<f64>,
    /// Plant truth: tendon force of side B, N.
    pub tendon_force_b_n: Option<f64>,
    /// Plant truth: most force of side A, N.
    pub max_force_a_n: Option<f64>,
    /// Plant truth: most force of side B, N.
    pub max_force_b_n: Option<f64>,
}

impl SampleRow {
    /// The row of a protocol telemetry sample (host and plant columns empty).
    pub fn from_telemetry(t: &Telemetry) -> Self {
        Self {
            host_rx_us: None,
            mcu_time_us: t.mcu_time_us,
            sample_seq: t.sample_seq,
            desired_deg: t.desired_deg(),
            angle_deg: t.angle_deg(),
            error_deg: t.error_deg(),
            force_n: t.force_n(),
            pressure_a_kpa: t.pressure_a_kpa,
            pressure_b_kpa: t.pressure_b_kpa,
            valve_mask: t.valve_mask,
            recruited_a: t.recruited_a,
            recruited_b: t.recruited_b,
            duty_a_permille: t.duty_a_permille,
            duty_b_permille: t.duty_b_permille,
            flags: t.flags,
            tendon_force_a_n: None,
            tendon_force_b_n: None,
            max_force_a_n: None,
            max_force_b_n: None,
        }
    }
}
