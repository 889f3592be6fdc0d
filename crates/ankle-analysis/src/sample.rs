//! One telemetry sample in the units the metrics are computed in.

/// A telemetry sample reduced to what the metrics need, in engineering units.
///
/// Built from a protocol `Telemetry` by [`Sample::from_telemetry`]; tests and
/// tools that already have engineering values can build it directly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// MCU time of the sample, µs.
    pub mcu_time_us: u64,
    /// Telemetry sample sequence number (counts every sample the MCU produced).
    pub seq: u32,
    /// Desired angle θd, degrees.
    pub desired_deg: f64,
    /// Measured angle θ (from the encoder), degrees.
    pub actual_deg: f64,
    /// PMAs recruited on side A.
    pub n_a: u8,
    /// PMAs recruited on side B.
    pub n_b: u8,
}

impl Sample {
    /// Angle error e = θd − θ, degrees (the paper's Fig. 7(b), Fig. 15).
    pub fn error_deg(&self) -> f64 {
        self.desired_deg - self.actual_deg
    }
}

impl Sample {
    /// The metrics' view of a protocol telemetry sample: angles from the
    /// encoder counts and the millidegree set point, exactly as
    /// [`ankle_protocol::Telemetry::angle_deg`] and `desired_deg` give them.
    pub fn from_telemetry(t: &ankle_protocol::Telemetry) -> Self {
        Self {
            mcu_time_us: t.mcu_time_us,
            seq: t.sample_seq,
            desired_deg: t.desired_deg(),
            actual_deg: t.angle_deg(),
            n_a: t.recruited_a,
            n_b: t.recruited_b,
        }
    }
}
