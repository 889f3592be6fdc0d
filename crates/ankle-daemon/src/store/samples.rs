//! The samples of a run: the samples CSV of `ankle-analysis` (one
//! [`SampleRow`] per telemetry sample, under the schema line and the run's
//! inputs), flushed as they arrive, and the recovery of a file a crash cut
//! short.

use std::fs::{self, File};
use std::io::BufWriter;
use std::path::Path;
use std::time::{Duration, Instant};

use ankle_analysis::{RunInputs, SampleRow, SamplesCsvWriter};

use super::StoreError;

/// Writer of one run's samples CSV; flushes at least every 100 ms so a
/// crash loses at most the last moment of data.
#[derive(Debug)]
pub struct SampleWriter {
    writer: SamplesCsvWriter<BufWriter<File>>,
    last_flush: Instant,
}

impl SampleWriter {
    /// Create (truncate) the samples file at `path`, its header naming the
    /// run's inputs `run`.
    pub fn create(path: &Path, run: &RunInputs) -> Result<Self, StoreError> {
        let file = File::create(path)?;
        Ok(Self {
            writer: SamplesCsvWriter::new(BufWriter::new(file), Some(run))?,
            last_flush: Instant::now(),
        })
    }

    /// Append one row.
    pub fn write(&mut self, row: &SampleRow) -> Result<(), StoreError> {
        self.writer.write(row)?;
        if self.last_flush.elapsed() >= Duration::from_millis(100) {
            self.flush()?;
        }
        Ok(())
    }

    /// Write everything buffered to the file.
    pub fn flush(&mut self) -> Result<(), StoreError> {
        self.writer.flush()?;
        self.last_flush = Instant::now();
        Ok(())
    }
}

/// Cut a samples file after its last complete row (a crash may have left
/// half a row), so the file and the metrics recomputed from it agree.
pub fn truncate_partial_row(path: &Path) -> Result<(), StoreError> {
    let Ok(bytes) = fs::read(path) else {
        return Ok(());
    };
    let complete = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    if complete < bytes.len() {
        let file = fs::OpenOptions::new().write(true).open(path)?;
        file.set_len(complete as u64)?;
    }
    Ok(())
}
