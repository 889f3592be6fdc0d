//! A run's samples in the formats the field's own tools open:
//!
//! * [`parquet`]: one typed, compressed table per run (or per suite, with
//!   run columns) for pandas, polars, DuckDB, Spark;
//! * [`mcap`]: the run as MCAP channels for Foxglove and ROS 2 tooling.
//!
//! Both take the one row type of the samples, [`SampleRow`] — the columns,
//! names and units of the samples CSV — so every format says the same.
//! Both write as rows arrive and hold at most one row group / chunk, so a
//! caller can stream them into a file or an HTTP body.

pub mod mcap;
pub mod parquet;
pub use ankle_analysis::SampleRow;

/// What can go wrong writing a record.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// Writing the sink failed.
    #[error("writing the record: {0}")]
    Io(#[from] std::io::Error),
    /// The Parquet encoder refused.
    #[error("parquet: {0}")]
    Parquet(#[from] ::parquet::errors::ParquetError),
    /// Arrow refused a batch (a column of the wrong length or type).
    #[error("arrow: {0}")]
    Arrow(#[from] arrow_schema::ArrowError),
    /// The MCAP writer refused.
    #[error("mcap: {0}")]
    Mcap(#[from] ::mcap::McapError),
    /// A message could not be encoded as JSON.
    #[error("json: {0}")]
    Json(#[from] serde_json::Error),
    /// The writer was used against its kind (a run's row in a suite's table).
    #[error("{0}")]
    Usage(&'static str),
}
