//! The per-sample CSV of `simulate`: the samples CSV of `ankle-analysis`
//! (one [`SampleRow`] per telemetry sample of the run, the same columns as
//! the daemon's `GET /runs/{id}/samples`), with the plant-truth columns
//! filled in and the host column empty.

use std::io::Write;

use ankle_analysis::{RunInputs, SampleRow, SamplesCsvError, SamplesCsvWriter};
use ankle_protocol::Telemetry;

use crate::offline::simulate::PlantTruth;

/// Writes telemetry samples as rows of the samples CSV. Values are printed
/// in Rust's shortest round-trip form, so the bytes depend only on the
/// samples.
#[derive(Debug)]
pub struct SampleCsv<W: Write> {
    writer: SamplesCsvWriter<W>,
}

impl<W: Write> SampleCsv<W> {
    /// A samples CSV on `sink`, its header naming the run's inputs `run`.
    pub fn new(sink: W, run: Option<&RunInputs>) -> Result<Self, SamplesCsvError> {
        Ok(Self {
            writer: SamplesCsvWriter::new(sink, run)?,
        })
    }

    /// One row for `t` (plant columns empty).
    pub fn write(&mut self, t: &Telemetry) -> Result<(), SamplesCsvError> {
        self.writer.write(&SampleRow::from_telemetry(t))
    }

    /// One row for `t` with the plant's true forces at that sample.
    pub fn write_with_truth(
        &mut self,
        t: &Telemetry,
        truth: Option<&PlantTruth>,
    ) -> Result<(), SamplesCsvError> {
        let row = SampleRow::from_telemetry(t);
        self.writer
            .write(&truth.map_or(row, |p| row.with_plant_truth(p)))
    }

    /// Flush and return the sink.
    pub fn finish(self) -> Result<W, SamplesCsvError> {
        self.writer.into_inner()
    }
}
