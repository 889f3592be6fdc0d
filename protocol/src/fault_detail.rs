//! What [`crate::Fault::detail`] means, per [`Reason`], and its words.
//!
//! For the limit reasons the detail is a measurement (angle in millidegrees,
//! pressure in kPa, force in centinewtons, ms since the last heartbeat); for
//! [`Reason::SensorFault`] and [`Reason::InternalFault`] it is one of the codes
//! below. Both ends use these constants: the firmware when it reports a fault,
//! the host when it turns a fault into a run's reason.

use core::fmt;

use crate::Reason;

/// [`Reason::SensorFault`]: the force reading is NaN or infinite.
pub const SENSOR_FORCE_INVALID: i32 = 1;
/// [`Reason::SensorFault`]: side A pressure NaN, infinite or below −0.1 MPa.
pub const SENSOR_PRESSURE_A_INVALID: i32 = 2;
/// [`Reason::SensorFault`]: side B pressure NaN, infinite or below −0.1 MPa.
pub const SENSOR_PRESSURE_B_INVALID: i32 = 3;
/// [`Reason::SensorFault`]: the encoder moved implausibly fast between two periods.
pub const SENSOR_ENCODER_JUMP: i32 = 4;
/// [`Reason::InternalFault`]: the MCU clock went backwards.
pub const INTERNAL_CLOCK_BACKWARDS: i32 = 1;
/// [`Reason::InternalFault`]: the point table ran dry (the host did not stream
/// vertices in time).
pub const INTERNAL_TABLE_UNDERRUN: i32 = 2;

/// A fault in words: `FaultText { reason, detail }` displays e.g.
/// "sensor fault: encoder jump" or "angle limit at 41.200°".
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FaultText {
    /// The fault's reason.
    pub reason: Reason,
    /// The fault's detail.
    pub detail: i32,
}

impl fmt::Display for FaultText {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let d = self.detail;
        match self.reason {
            Reason::AngleLimit => write!(f, "angle limit at {:.3}°", f64::from(d) / 1000.0),
            Reason::PressureLimit => {
                write!(f, "pressure limit at {:.3} MPa", f64::from(d) / 1000.0)
            }
            Reason::ForceLimit => write!(f, "force limit at {:.2} N", f64::from(d) / 100.0),
            Reason::HeartbeatLost => write!(f, "heartbeat lost ({d} ms without one)"),
            Reason::SensorFault => f.write_str(match d {
                SENSOR_FORCE_INVALID => "sensor fault: force reading invalid",
                SENSOR_PRESSURE_A_INVALID => "sensor fault: side A pressure invalid",
                SENSOR_PRESSURE_B_INVALID => "sensor fault: side B pressure invalid",
                SENSOR_ENCODER_JUMP => "sensor fault: encoder jump",
                _ => "sensor fault (unknown detail)",
            }),
            Reason::InternalFault => f.write_str(match d {
                INTERNAL_CLOCK_BACKWARDS => "MCU internal fault: clock went backwards",
                INTERNAL_TABLE_UNDERRUN => {
                    "MCU internal fault: point table underrun (points not streamed in time)"
                }
                _ => "MCU internal fault (unknown detail)",
            }),
            other => write!(f, "{other:?} (detail {d})"),
        }
    }
}
