//! `samples.parquet` of a run and of a suite, from the samples files.

use std::path::PathBuf;

use ankle_records::RecordError;
use ankle_records::parquet::{ParquetSamples, RunKey};

use super::{BodyWriter, read_rows};

/// A run's table from its samples file (`running`: the file is still
/// growing; the table holds what was written so far).
pub fn write_run(out: &mut BodyWriter, samples: PathBuf, running: bool) -> Result<(), RecordError> {
    let mut table = ParquetSamples::new(out)?;
    for row in read_rows(&samples, running)? {
        table.push(&row?)?;
    }
    table.finish()?;
    Ok(())
}

/// One member of a suite's table: whose rows, from which file.
#[derive(Debug, Clone)]
pub struct SuiteMember {
    /// The run columns of its rows.
    pub key: RunKey,
    /// Its samples file.
    pub samples: PathBuf,
    /// Whether it is still running.
    pub running: bool,
}

/// A suite's table: every member's rows, in suite order, after their run
/// columns.
pub fn write_suite(out: &mut BodyWriter, members: Vec<SuiteMember>) -> Result<(), RecordError> {
    let mut table = ParquetSamples::with_run_columns(out)?;
    for m in &members {
        for row in read_rows(&m.samples, m.running)? {
            table.push_for(&m.key, &row?)?;
        }
    }
    table.finish()?;
    Ok(())
}
