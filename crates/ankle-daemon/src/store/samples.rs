//! The samples of a run: the samples CSV of `ankle-analysis` (one
//! [`SampleRow`] per telemetry sample, under the schema line and the run's
//! inputs), kept as a zstd stream (`runs/<id>.csv.zst`) that is flushed as
//! samples arrive, and the recovery of a file a crash cut short.
//!
//! Why a compressed CSV and not Parquet as the kept form: the file must be
//! readable while it is written (`GET /runs/{id}/samples` and the Parquet
//! and MCAP of a running run read it, and a crash must leave every sample
//! up to the last flush), which a zstd stream flushed block by block is and
//! a Parquet file (its footer comes last) is not. At level 3 it takes
//! about as much as Parquet would (docs/records.md has the figures);
//! Parquet and MCAP are made from it on request.

use std::fs::{self, File};
use std::io::{BufRead, Write};
use std::path::Path;
use std::time::{Duration, Instant};

use ankle_analysis::samples_file::{self, ZSTD_LEVEL};
use ankle_analysis::{RunInputs, SampleRow, SamplesCsvWriter};

use super::StoreError;

type Encoder = zstd::stream::write::Encoder<'static, File>;

/// A complete zstd block is written at least this often …
pub const FLUSH_EVERY: Duration = Duration::from_millis(100);
/// … and after at most this many rows (a max-speed run writes thousands of
/// rows in 100 ms; a daemon killed then loses at most these). zstd's window
/// spans the blocks, so a short block costs little ratio (docs/records.md).
pub const FLUSH_ROWS: u32 = 512;

/// Writer of one run's samples file; ends a complete zstd block every
/// [`FLUSH_EVERY`] or [`FLUSH_ROWS`] rows, whichever comes first, so a
/// crash loses at most the last moment of data and readers see the samples
/// so far.
pub struct SampleWriter {
    writer: Option<SamplesCsvWriter<Encoder>>,
    last_flush: Instant,
    rows_since_flush: u32,
}

impl std::fmt::Debug for SampleWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SampleWriter")
            .field("open", &self.writer.is_some())
            .field("last_flush", &self.last_flush)
            .finish()
    }
}

fn closed() -> StoreError {
    StoreError::Io(std::io::Error::other("the samples file is already closed"))
}

impl SampleWriter {
    /// Create (truncate) the samples file at `path`, its header naming the
    /// run's inputs `run`.
    pub fn create(path: &Path, run: &RunInputs) -> Result<Self, StoreError> {
        let encoder = Encoder::new(File::create(path)?, ZSTD_LEVEL)?;
        Ok(Self {
            writer: Some(SamplesCsvWriter::new(encoder, Some(run))?),
            last_flush: Instant::now(),
            rows_since_flush: 0,
        })
    }

    /// Append one row.
    pub fn write(&mut self, row: &SampleRow) -> Result<(), StoreError> {
        self.writer.as_mut().ok_or_else(closed)?.write(row)?;
        self.rows_since_flush += 1;
        if self.rows_since_flush >= FLUSH_ROWS || self.last_flush.elapsed() >= FLUSH_EVERY {
            self.flush()?;
        }
        Ok(())
    }

    /// Write everything buffered to the file (as a complete zstd block).
    pub fn flush(&mut self) -> Result<(), StoreError> {
        if let Some(w) = self.writer.as_mut() {
            w.flush()?;
        }
        self.last_flush = Instant::now();
        self.rows_since_flush = 0;
        Ok(())
    }

    /// End the file: everything buffered, then the end of the zstd frame.
    /// Later writes fail; a second call does nothing.
    pub fn finish(&mut self) -> Result<(), StoreError> {
        if let Some(w) = self.writer.take() {
            w.into_inner()?.finish()?.flush()?;
        }
        Ok(())
    }
}

impl Drop for SampleWriter {
    fn drop(&mut self) {
        if let Err(e) = self.finish() {
            tracing::warn!("closing a samples file: {e}");
        }
    }
}

/// Cut a samples file after its last complete row (a crash may have left
/// half a row, and in a compressed file an unfinished frame), so the file
/// and the metrics recomputed from it agree. A compressed file is written
/// anew beside it (its complete rows, a finished frame) and renamed over it.
pub fn truncate_partial_row(path: &Path) -> Result<(), StoreError> {
    if !path.exists() {
        return Ok(());
    }
    if samples_file::is_zstd(path)? {
        return rewrite_complete_rows(path);
    }
    let bytes = fs::read(path)?;
    let complete = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    if complete < bytes.len() {
        let file = fs::OpenOptions::new().write(true).open(path)?;
        file.set_len(complete as u64)?;
    }
    Ok(())
}

fn rewrite_complete_rows(path: &Path) -> Result<(), StoreError> {
    let mut reader = samples_file::open(path)?;
    let tmp = path.with_extension("zst.repair");
    let mut out = Encoder::new(File::create(&tmp)?, ZSTD_LEVEL)?;
    let mut line = Vec::new();
    loop {
        line.clear();
        let n = reader.read_until(b'\n', &mut line)?;
        if n == 0 || line.last() != Some(&b'\n') {
            break;
        }
        out.write_all(&line)?;
    }
    out.finish()?.sync_all()?;
    fs::rename(&tmp, path)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read;

    fn text(path: &Path) -> String {
        let mut s = String::new();
        samples_file::open(path)
            .unwrap()
            .read_to_string(&mut s)
            .unwrap();
        s
    }

    #[test]
    fn the_file_is_readable_while_written_and_a_cut_one_is_repaired_to_whole_rows() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("1.csv.zst");
        let mut w = SampleWriter::create(&path, &RunInputs::default()).unwrap();
        let mut t = ankle_protocol::Telemetry::default();
        for i in 0..100 {
            t.sample_seq = i;
            w.write(&SampleRow::from_telemetry(&t)).unwrap();
        }
        w.flush().unwrap();
        // Running: the rows so far, from an unfinished frame.
        let so_far = text(&path);
        assert_eq!(so_far.lines().filter(|l| !l.starts_with('#')).count(), 101);
        // A crash in the middle of a block: the tail is garbage-free after repair.
        let bytes = fs::read(&path).unwrap();
        for i in 100..200 {
            t.sample_seq = i;
            w.write(&SampleRow::from_telemetry(&t)).unwrap();
        }
        w.flush().unwrap();
        let longer = fs::read(&path).unwrap();
        let cut = &longer[..bytes.len() + (longer.len() - bytes.len()) / 2];
        let crashed = dir.path().join("2.csv.zst");
        fs::write(&crashed, cut).unwrap();
        truncate_partial_row(&crashed).unwrap();
        let repaired = text(&crashed);
        assert!(repaired.ends_with('\n') && repaired.starts_with(&so_far));
        w.finish().unwrap();
        assert_eq!(
            text(&path).lines().filter(|l| !l.starts_with('#')).count(),
            201
        );
        assert!(w.write(&SampleRow::from_telemetry(&t)).is_err());
    }
}
