//! The per-sample CSV of `simulate` (one row per telemetry sample of the run).

use std::io::Write;

use ankle_protocol::Telemetry;

use crate::offline::simulate::PlantTruth;

/// Column names, in order: the telemetry sample, then the plant's true
/// per-side forces (empty when not known).
pub const CSV_HEADER: [&str; 18] = [
    "time_s",
    "mcu_time_us",
    "desired_deg",
    "actual_deg",
    "error_deg",
    "force_n",
    "pressure_a_mpa",
    "pressure_b_mpa",
    "n_a",
    "n_b",
    "duty_a_permille",
    "duty_b_permille",
    "valve_mask",
    "flags",
    "tendon_force_a_n",
    "tendon_force_b_n",
    "max_force_a_n",
    "max_force_b_n",
];

/// Writes telemetry samples as CSV rows; `time_s` is relative to the first
/// sample. Values are printed in Rust's shortest round-trip form, so the
/// bytes depend only on the samples.
#[derive(Debug)]
pub struct SampleCsv<W: Write> {
    writer: csv::Writer<W>,
    first_time_us: Option<u64>,
}

impl<W: Write> SampleCsv<W> {
    /// A CSV writer on `sink`, header written.
    pub fn new(sink: W) -> csv::Result<Self> {
        let mut writer = csv::Writer::from_writer(sink);
        writer.write_record(CSV_HEADER)?;
        Ok(Self {
            writer,
            first_time_us: None,
        })
    }

    /// One row for `t` (plant columns empty).
    pub fn write(&mut self, t: &Telemetry) -> csv::Result<()> {
        self.write_with_truth(t, None)
    }

    /// One row for `t` with the plant's true forces at that sample.
    pub fn write_with_truth(
        &mut self,
        t: &Telemetry,
        truth: Option<&PlantTruth>,
    ) -> csv::Result<()> {
        let plant = |v: Option<f64>| v.map_or_else(String::new, |v| v.to_string());
        let first = *self.first_time_us.get_or_insert(t.mcu_time_us);
        let time_s = t.mcu_time_us.saturating_sub(first) as f64 * 1e-6;
        self.writer.write_record([
            time_s.to_string(),
            t.mcu_time_us.to_string(),
            t.desired_deg().to_string(),
            t.angle_deg().to_string(),
            t.error_deg().to_string(),
            t.force_n().to_string(),
            t.pressure_a_mpa().to_string(),
            t.pressure_b_mpa().to_string(),
            t.recruited_a.to_string(),
            t.recruited_b.to_string(),
            t.duty_a_permille.to_string(),
            t.duty_b_permille.to_string(),
            t.valve_mask.to_string(),
            t.flags.to_string(),
            plant(truth.map(|p| p.tendon_force_n[0])),
            plant(truth.map(|p| p.tendon_force_n[1])),
            plant(truth.map(|p| p.max_force_n[0])),
            plant(truth.map(|p| p.max_force_n[1])),
        ])
    }

    /// Flush and return the sink.
    pub fn finish(self) -> Result<W, std::io::Error> {
        self.writer
            .into_inner()
            .map_err(|e| std::io::Error::other(e.to_string()))
    }
}
