//! One telemetry sample, one shape: [`SampleRow`].

use ankle_protocol::{Telemetry, deg_to_counts, deg_to_mdeg, n_to_cn};
use serde::{Deserialize, Serialize};

/// One telemetry sample as every consumer of samples sees it: the daemon's
/// samples CSV (`GET /runs/{id}/samples`), `ankle-emulator simulate --csv`,
/// the live `sample` event of `GET /events`, and the metrics of this crate.
///
/// Named columns, each in SI or in the unit its name states (`_us`
/// microseconds, `_deg` degrees, `_n` newtons, `_kpa` kilopascal gauge,
/// `_permille` per mille). The CSV columns are the fields, in this order
/// (the `csv` crate writes them from `serde`; see [`crate::samples_csv`]
/// for the file around them).
///
/// # How to use it
/// * From the wire: [`SampleRow::from_telemetry`]`(&t)` — the one place a
///   protocol [`Telemetry`] becomes a row. It fills every column the
///   telemetry carries and leaves the others `None`.
/// * What only some producers know is added with the builders:
///   [`SampleRow::with_host_rx_us`] (the daemon: when the frame arrived) and
///   [`SampleRow::with_plant_truth`] (an emulator: the plant's true forces).
///   A column a producer cannot know is empty in its CSV (`null` in JSON).
/// * Back to the wire: [`SampleRow::telemetry`] gives the exact `Telemetry`
///   the row was made from (the angles, set point and force are printed in
///   shortest round-trip form, so a CSV row read back is bit-identical).
///
/// Adding a telemetry field end to end: a field of `Telemetry` (protocol),
/// a field here and its line in `from_telemetry`/`telemetry`; every writer
/// and reader follows.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct SampleRow {
    /// Host receive time, µs since the run started on the host (the daemon
    /// only; empty offline).
    pub host_rx_us: Option<u64>,
    /// MCU clock at the sample, µs since the MCU started.
    pub mcu_time_us: u64,
    /// Telemetry sample sequence number.
    pub sample_seq: u32,
    /// Desired angle θd, degrees.
    pub desired_deg: f64,
    /// Measured angle θ (from the encoder), degrees.
    pub angle_deg: f64,
    /// Angle error e = θd − θ, degrees.
    pub error_deg: f64,
    /// Force transducer F_A − F_B, newtons.
    pub force_n: f64,
    /// Pressure of side A's recruited PMAs, kPa gauge.
    pub pressure_a_kpa: u16,
    /// Pressure of side B's recruited PMAs, kPa gauge.
    pub pressure_b_kpa: u16,
    /// Valve states: bit i = PMA i of side A open, bit 4 + i = PMA i of side B.
    pub valve_mask: u8,
    /// PMAs recruited on side A, n_A.
    pub recruited_a: u8,
    /// PMAs recruited on side B, n_B.
    pub recruited_b: u8,
    /// PWM duty of side A, per mille.
    pub duty_a_permille: u16,
    /// PWM duty of side B, per mille.
    pub duty_b_permille: u16,
    /// State flags (`ankle_protocol::StateFlags` bits).
    pub flags: u8,
    /// Plant truth (an emulator only): tendon force of side A, the sum over
    /// its recruited PMAs (eq 13, 16), N.
    pub tendon_force_a_n: Option<f64>,
    /// Plant truth: tendon force of side B, N.
    pub tendon_force_b_n: Option<f64>,
    /// Plant truth: most force side A's recruited PMAs could give at supply
    /// pressure, n · F(ε, p_supply) (eq 13, 16, 17; Fig. 8–10), N.
    pub max_force_a_n: Option<f64>,
    /// Plant truth: the same for side B, N.
    pub max_force_b_n: Option<f64>,
}

/// The plant's true forces at one sample (what only an emulator knows).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlantTruthColumns {
    /// Tendon force of side A and B, N.
    pub tendon_force_n: [f64; 2],
    /// Most force of the recruited PMAs of side A and B at supply pressure, N.
    pub max_force_n: [f64; 2],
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

    /// The row with the host receive time, µs since the run started.
    pub fn with_host_rx_us(mut self, host_rx_us: u64) -> Self {
        self.host_rx_us = Some(host_rx_us);
        self
    }

    /// The row with the plant's true forces.
    pub fn with_plant_truth(mut self, truth: &PlantTruthColumns) -> Self {
        self.tendon_force_a_n = Some(truth.tendon_force_n[0]);
        self.tendon_force_b_n = Some(truth.tendon_force_n[1]);
        self.max_force_a_n = Some(truth.max_force_n[0]);
        self.max_force_b_n = Some(truth.max_force_n[1]);
        self
    }

    /// The telemetry sample the row was made from (the inverse of
    /// [`SampleRow::from_telemetry`]: counts, millidegrees and centinewtons
    /// are recovered exactly from the degrees and newtons).
    pub fn telemetry(&self) -> Telemetry {
        Telemetry {
            mcu_time_us: self.mcu_time_us,
            sample_seq: self.sample_seq,
            encoder_counts: deg_to_counts(self.angle_deg),
            desired_angle_mdeg: deg_to_mdeg(self.desired_deg),
            force_cn: n_to_cn(self.force_n),
            pressure_a_kpa: self.pressure_a_kpa,
            pressure_b_kpa: self.pressure_b_kpa,
            valve_mask: self.valve_mask,
            recruited_a: self.recruited_a,
            recruited_b: self.recruited_b,
            duty_a_permille: self.duty_a_permille,
            duty_b_permille: self.duty_b_permille,
            flags: self.flags,
        }
    }

    /// Side A pressure, MPa gauge.
    pub fn pressure_a_mpa(&self) -> f64 {
        f64::from(self.pressure_a_kpa) / 1000.0
    }

    /// Side B pressure, MPa gauge.
    pub fn pressure_b_mpa(&self) -> f64 {
        f64::from(self.pressure_b_kpa) / 1000.0
    }
}

impl From<&Telemetry> for SampleRow {
    fn from(t: &Telemetry) -> Self {
        Self::from_telemetry(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn telemetry(i: i32) -> Telemetry {
        Telemetry {
            mcu_time_us: 1_000 * i as u64,
            sample_seq: i as u32,
            encoder_counts: -5_000 + 37 * i,
            desired_angle_mdeg: -12_345 + 7 * i,
            force_cn: -98_765 + 13 * i,
            pressure_a_kpa: 400,
            pressure_b_kpa: 123,
            valve_mask: 0x31,
            recruited_a: 2,
            recruited_b: 1,
            duty_a_permille: 500,
            duty_b_permille: 1000,
            flags: 3,
        }
    }

    #[test]
    fn telemetry_round_trips_through_the_row_and_its_text() {
        for i in 0..2000 {
            let t = telemetry(i);
            let row = SampleRow::from_telemetry(&t);
            assert_eq!(row.telemetry(), t);
            // The CSV prints floats in shortest round-trip form.
            let back: f64 = row.angle_deg.to_string().parse().unwrap();
            assert_eq!(back.to_bits(), row.angle_deg.to_bits());
        }
    }
}
