//! A run's samples as Parquet: one column per [`SampleRow`] field, same
//! names, same units, typed (unsigned integers stay unsigned integers of the
//! same width, the columns a producer cannot know are nullable), zstd
//! compressed, written by row group as rows arrive — a sink sees each row
//! group as soon as it is full, and memory stays at one row group.
//!
//! A suite's table ([`ParquetSamples::with_run_columns`]) is the same
//! columns after three that say whose row it is: `run_id`, `entry` (the
//! suite entry's name) and `bench_id`.

use std::io::Write;
use std::sync::Arc;

use arrow_array::builder::{
    Float64Builder, Int64Builder, StringBuilder, UInt8Builder, UInt16Builder, UInt32Builder,
    UInt64Builder,
};
use arrow_array::{ArrayRef, RecordBatch};
use arrow_schema::{DataType, Field, Schema, SchemaRef};
use parquet::arrow::ArrowWriter;
use parquet::basic::{Compression, Encoding, ZstdLevel};
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use parquet::schema::types::ColumnPath;

use crate::{RecordError, SampleRow};

/// Rows per Arrow batch handed to the Parquet writer.
const BATCH_ROWS: usize = 8 * 1024;
/// Rows per Parquet row group (about a minute of samples at 1 kHz).
pub const ROW_GROUP_ROWS: usize = 64 * 1024;
/// The zstd level (3: zstd's own default; higher levels cost time for a few %).
const ZSTD_LEVEL: i32 = 3;
/// Key of the file's key/value metadata naming the row schema.
pub const SCHEMA_KEY: &str = "ankle-hil.samples";
/// Its value: the schema of [`SampleRow`] the columns follow.
pub const SCHEMA_VALUE: &str = "samples v2";

/// The sample columns, in [`SampleRow`]'s field order: name, Arrow type,
/// nullable.
pub const SAMPLE_COLUMNS: [(&str, DataType, bool); 19] = [
    ("host_rx_us", DataType::UInt64, true),
    ("mcu_time_us", DataType::UInt64, false),
    ("sample_seq", DataType::UInt32, false),
    ("desired_deg", DataType::Float64, false),
    ("angle_deg", DataType::Float64, false),
    ("error_deg", DataType::Float64, false),
    ("force_n", DataType::Float64, false),
    ("pressure_a_kpa", DataType::UInt16, false),
    ("pressure_b_kpa", DataType::UInt16, false),
    ("valve_mask", DataType::UInt8, false),
    ("recruited_a", DataType::UInt8, false),
    ("recruited_b", DataType::UInt8, false),
    ("duty_a_permille", DataType::UInt16, false),
    ("duty_b_permille", DataType::UInt16, false),
    ("flags", DataType::UInt8, false),
    ("tendon_force_a_n", DataType::Float64, true),
    ("tendon_force_b_n", DataType::Float64, true),
    ("max_force_a_n", DataType::Float64, true),
    ("max_force_b_n", DataType::Float64, true),
];

/// The leading columns of a suite's table.
pub const RUN_COLUMNS: [(&str, DataType, bool); 3] = [
    ("run_id", DataType::Int64, false),
    ("entry", DataType::Utf8, false),
    ("bench_id", DataType::Utf8, true),
];

/// Whose rows follow, in a suite's table.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunKey {
    /// The run.
    pub run_id: i64,
    /// The suite entry's name.
    pub entry: String,
    /// The bench that ran it.
    pub bench_id: Option<String>,
}

/// The Arrow schema of a run's table (`with_run`: of a suite's table).
pub fn schema(with_run: bool) -> SchemaRef {
    let run = RUN_COLUMNS.iter().filter(|_| with_run);
    let fields: Vec<Field> = run
        .chain(SAMPLE_COLUMNS.iter())
        .map(|(name, ty, nullable)| Field::new(*name, ty.clone(), *nullable))
        .collect();
    Arc::new(Schema::new(fields))
}

/// The writer's settings: zstd; the clock and sequence columns
/// delta-encoded (they step by one period or one), the floats split by byte
/// stream (what compresses measured values best), the small integers
/// dictionary-encoded (parquet's default).
fn properties(with_run: bool) -> WriterProperties {
    let mut props = WriterProperties::builder()
        .set_compression(Compression::ZSTD(
            ZstdLevel::try_new(ZSTD_LEVEL).unwrap_or_default(),
        ))
        .set_max_row_group_row_count(Some(ROW_GROUP_ROWS))
        .set_created_by(format!("ankle-records {}", env!("CARGO_PKG_VERSION")))
        .set_key_value_metadata(Some(vec![KeyValue::new(
            SCHEMA_KEY.to_owned(),
            SCHEMA_VALUE.to_owned(),
        )]));
    for (name, ty, _) in SAMPLE_COLUMNS
        .iter()
        .chain(RUN_COLUMNS.iter().filter(|_| with_run))
    {
        let col = ColumnPath::from(*name);
        let encoding = match ty {
            DataType::UInt64 | DataType::UInt32 | DataType::Int64 => Encoding::DELTA_BINARY_PACKED,
            DataType::Float64 => Encoding::BYTE_STREAM_SPLIT,
            _ => continue,
        };
        props = props
            .set_column_dictionary_enabled(col.clone(), false)
            .set_column_encoding(col, encoding);
    }
    props.build()
}

/// One builder per column, for the rows of the next batch.
#[derive(Debug, Default)]
struct Columns {
    run_id: Int64Builder,
    entry: StringBuilder,
    bench_id: StringBuilder,
    host_rx_us: UInt64Builder,
    mcu_time_us: UInt64Builder,
    sample_seq: UInt32Builder,
    desired_deg: Float64Builder,
    angle_deg: Float64Builder,
    error_deg: Float64Builder,
    force_n: Float64Builder,
    pressure_a_kpa: UInt16Builder,
    pressure_b_kpa: UInt16Builder,
    valve_mask: UInt8Builder,
    recruited_a: UInt8Builder,
    recruited_b: UInt8Builder,
    duty_a_permille: UInt16Builder,
    duty_b_permille: UInt16Builder,
    flags: UInt8Builder,
    tendon_force_a_n: Float64Builder,
    tendon_force_b_n: Float64Builder,
    max_force_a_n: Float64Builder,
    max_force_b_n: Float64Builder,
    rows: usize,
}

impl Columns {
    fn push(&mut self, run: Option<&RunKey>, r: &SampleRow) {
        if let Some(run) = run {
            self.run_id.append_value(run.run_id);
            self.entry.append_value(&run.entry);
            self.bench_id.append_option(run.bench_id.as_deref());
        }
        self.host_rx_us.append_option(r.host_rx_us);
        self.mcu_time_us.append_value(r.mcu_time_us);
        self.sample_seq.append_value(r.sample_seq);
        self.desired_deg.append_value(r.desired_deg);
        self.angle_deg.append_value(r.angle_deg);
        self.error_deg.append_value(r.error_deg);
        self.force_n.append_value(r.force_n);
        self.pressure_a_kpa.append_value(r.pressure_a_kpa);
        self.pressure_b_kpa.append_value(r.pressure_b_kpa);
        self.valve_mask.append_value(r.valve_mask);
        self.recruited_a.append_value(r.recruited_a);
        self.recruited_b.append_value(r.recruited_b);
        self.duty_a_permille.append_value(r.duty_a_permille);
        self.duty_b_permille.append_value(r.duty_b_permille);
        self.flags.append_value(r.flags);
        self.tendon_force_a_n.append_option(r.tendon_force_a_n);
        self.tendon_force_b_n.append_option(r.tendon_force_b_n);
        self.max_force_a_n.append_option(r.max_force_a_n);
        self.max_force_b_n.append_option(r.max_force_b_n);
        self.rows += 1;
    }

    /// The buffered rows as arrays, in the schema's order; the builders
    /// start over.
    fn take(&mut self, with_run: bool) -> Vec<ArrayRef> {
        self.rows = 0;
        let mut out: Vec<ArrayRef> = Vec::with_capacity(22);
        if with_run {
            out.push(Arc::new(self.run_id.finish()));
            out.push(Arc::new(self.entry.finish()));
            out.push(Arc::new(self.bench_id.finish()));
        }
        out.push(Arc::new(self.host_rx_us.finish()));
        out.push(Arc::new(self.mcu_time_us.finish()));
        out.push(Arc::new(self.sample_seq.finish()));
        out.push(Arc::new(self.desired_deg.finish()));
        out.push(Arc::new(self.angle_deg.finish()));
        out.push(Arc::new(self.error_deg.finish()));
        out.push(Arc::new(self.force_n.finish()));
        out.push(Arc::new(self.pressure_a_kpa.finish()));
        out.push(Arc::new(self.pressure_b_kpa.finish()));
        out.push(Arc::new(self.valve_mask.finish()));
        out.push(Arc::new(self.recruited_a.finish()));
        out.push(Arc::new(self.recruited_b.finish()));
        out.push(Arc::new(self.duty_a_permille.finish()));
        out.push(Arc::new(self.duty_b_permille.finish()));
        out.push(Arc::new(self.flags.finish()));
        out.push(Arc::new(self.tendon_force_a_n.finish()));
        out.push(Arc::new(self.tendon_force_b_n.finish()));
        out.push(Arc::new(self.max_force_a_n.finish()));
        out.push(Arc::new(self.max_force_b_n.finish()));
        out
    }
}

/// Writes sample rows as a Parquet file on `W`.
pub struct ParquetSamples<W: Write + Send> {
    writer: ArrowWriter<W>,
    schema: SchemaRef,
    with_run: bool,
    columns: Columns,
    rows: u64,
}

impl<W: Write + Send> std::fmt::Debug for ParquetSamples<W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ParquetSamples")
            .field("with_run", &self.with_run)
            .field("rows", &self.rows)
            .finish_non_exhaustive()
    }
}

impl<W: Write + Send> ParquetSamples<W> {
    /// A run's table on `sink`.
    pub fn new(sink: W) -> Result<Self, RecordError> {
        Self::create(sink, false)
    }

    /// A suite's table on `sink` (rows pushed with [`Self::push_for`]).
    pub fn with_run_columns(sink: W) -> Result<Self, RecordError> {
        Self::create(sink, true)
    }

    fn create(sink: W, with_run: bool) -> Result<Self, RecordError> {
        let schema = schema(with_run);
        let writer = ArrowWriter::try_new(sink, schema.clone(), Some(properties(with_run)))?;
        Ok(Self {
            writer,
            schema,
            with_run,
            columns: Columns::default(),
            rows: 0,
        })
    }

    /// Append one row of a run's table.
    pub fn push(&mut self, row: &SampleRow) -> Result<(), RecordError> {
        if self.with_run {
            return Err(RecordError::Usage(
                "a suite's table needs the run of each row",
            ));
        }
        self.columns.push(None, row);
        self.after_push()
    }

    /// Append one row of a suite's table, belonging to `run`.
    pub fn push_for(&mut self, run: &RunKey, row: &SampleRow) -> Result<(), RecordError> {
        if !self.with_run {
            return Err(RecordError::Usage("a run's table has no run columns"));
        }
        self.columns.push(Some(run), row);
        self.after_push()
    }

    fn after_push(&mut self) -> Result<(), RecordError> {
        self.rows += 1;
        if self.columns.rows >= BATCH_ROWS {
            self.write_batch()?;
        }
        Ok(())
    }

    fn write_batch(&mut self) -> Result<(), RecordError> {
        if self.columns.rows == 0 {
            return Ok(());
        }
        let batch = RecordBatch::try_new(self.schema.clone(), self.columns.take(self.with_run))?;
        self.writer.write(&batch)?;
        Ok(())
    }

    /// Rows pushed so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Write the last rows and the footer; the sink back.
    pub fn finish(mut self) -> Result<W, RecordError> {
        self.write_batch()?;
        // Flushes the open row group, writes the footer once.
        Ok(self.writer.into_inner()?)
    }
}
