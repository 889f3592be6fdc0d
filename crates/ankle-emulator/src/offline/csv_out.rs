//! The per-sample CSV of `simulate` (one row per telemetry sample of the run).

use std::io::Write;

use ankle_protocol::Telemetry;

/// Column names, in order.
pub const CSV_HEADER: [&str; 14] = [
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

    /// One row for `t`.
    pub fn write(&mut self, t: &Telemetry) -> csv::Result<()> {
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
        ])
    }

    /// Flush and return the sink.
    pub fn finish(self) -> Result<W, std::io::Error> {
        self.writer
            .into_inner()
            .map_err(|e| std::io::Error::other(e.to_string()))
    }
}
