//! The samples CSV: [`SampleRow`]s under a comment header that names the
//! schema and the run's replay inputs.
//!
//! ```text
//! # ankle-hil samples v2
//! # run: {"profile":"multi-pma-4","controller":"paper","gains":"simulation","seed":1,…}
//! host_rx_us,mcu_time_us,sample_seq,desired_deg,angle_deg,…
//! 1234,5000000,0,0,0.036,…
//! ```
//!
//! The first line is [`SCHEMA_LINE`] (the schema version of [`SampleRow`],
//! [`SCHEMA_VERSION`]); the second, when the writer knows them, the run's
//! inputs ([`RunInputs`], JSON after [`RUN_LINE_PREFIX`]); then the header
//! row and one row per sample. The header row is written even for a run
//! without samples. Readers skip every line starting with `#`
//! ([`reader`]), so any CSV tool reads the file with `comment='#'`.

use std::io::{BufRead, Read, Write};

use serde::{Deserialize, Serialize};

use crate::row::SampleRow;

/// Schema version of [`SampleRow`] as written in the CSV (v1 was the
/// daemon's and the emulator's two unversioned layouts).
pub const SCHEMA_VERSION: u32 = 2;
/// The first line of a samples CSV.
pub const SCHEMA_LINE: &str = "# ankle-hil samples v2";
/// The prefix of the run-inputs line (`# run: {json}`).
pub const RUN_LINE_PREFIX: &str = "# run: ";

/// What a run was made from — enough to replay it (`ankle-emulator
/// simulate` of the same profile, controller, gains, seed, load and
/// trajectory gives the same samples). Every field is optional: a writer
/// fills what it knows.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RunInputs {
    /// Bench profile name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub profile: Option<String>,
    /// Control law (`paper` or `model`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller: Option<String>,
    /// Gain set (`simulation` or `experiment`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gains: Option<String>,
    /// Seed of the plant's noise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// Load mass m2 of the plant, kg.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub load_kg: Option<f64>,
    /// The trajectory as its producer states it (the run request's JSON
    /// object, or `simulate`'s `--trajectory` text).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trajectory: Option<serde_json::Value>,
    /// Run length, s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration_s: Option<f64>,
    /// Telemetry period, µs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub telemetry_period_us: Option<u32>,
}

/// What can go wrong writing or reading a samples CSV.
#[derive(Debug, thiserror::Error)]
pub enum SamplesCsvError {
    /// The sink or source failed.
    #[error("samples CSV I/O: {0}")]
    Io(#[from] std::io::Error),
    /// A row could not be written or read.
    #[error("samples CSV: {0}")]
    Csv(#[from] csv::Error),
    /// The run-inputs line is not valid JSON of [`RunInputs`].
    #[error("samples CSV run line: {0}")]
    RunLine(#[from] serde_json::Error),
}

/// The column names of [`SampleRow`], in order (from its `serde` definition).
pub fn columns() -> Vec<String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let row = SampleRow::from_telemetry(&ankle_protocol::Telemetry::default());
    // Serialising to memory cannot fail for this plain struct.
    if w.serialize(row).is_err() {
        return Vec::new();
    }
    let bytes = w.into_inner().unwrap_or_default();
    let mut r = csv::Reader::from_reader(bytes.as_slice());
    r.headers()
        .map(|h| h.iter().map(str::to_owned).collect())
        .unwrap_or_default()
}

/// Writer of a samples CSV (see the module documentation).
#[derive(Debug)]
pub struct SamplesCsvWriter<W: Write> {
    writer: csv::Writer<W>,
}

impl<W: Write> SamplesCsvWriter<W> {
    /// Start a samples CSV on `sink`: the schema line, the run line when
    /// `run` is given, and the header row.
    pub fn new(mut sink: W, run: Option<&RunInputs>) -> Result<Self, SamplesCsvError> {
        writeln!(sink, "{SCHEMA_LINE}")?;
        if let Some(run) = run {
            writeln!(sink, "{RUN_LINE_PREFIX}{}", serde_json::to_string(run)?)?;
        }
        let mut writer = csv::WriterBuilder::new()
            .has_headers(false)
            .from_writer(sink);
        writer.write_record(columns())?;
        Ok(Self { writer })
    }

    /// Append one row.
    pub fn write(&mut self, row: &SampleRow) -> Result<(), SamplesCsvError> {
        Ok(self.writer.serialize(row)?)
    }

    /// Write everything buffered to the sink.
    pub fn flush(&mut self) -> Result<(), SamplesCsvError> {
        Ok(self.writer.flush()?)
    }

    /// Flush and return the sink.
    pub fn into_inner(self) -> Result<W, SamplesCsvError> {
        self.writer
            .into_inner()
            .map_err(|e| SamplesCsvError::Io(std::io::Error::other(e.to_string())))
    }
}

/// A CSV reader of a samples file that skips the `#` lines; deserialize
/// [`SampleRow`]s from it (`reader.deserialize::<SampleRow>()`).
pub fn reader<R: Read>(source: R) -> csv::Reader<R> {
    csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .from_reader(source)
}

/// The comment header of a samples CSV.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SamplesHeader {
    /// Schema version (`None` for a file without a schema line: v1).
    pub schema_version: Option<u32>,
    /// The run's inputs, when the file names them.
    pub run: Option<RunInputs>,
}

/// Read the `#` lines at the start of a samples CSV.
pub fn read_header(source: impl BufRead) -> Result<SamplesHeader, SamplesCsvError> {
    let mut header = SamplesHeader::default();
    for line in source.lines() {
        let line = line?;
        let Some(comment) = line.strip_prefix('#') else {
            break;
        };
        if let Some(v) = comment.trim().strip_prefix("ankle-hil samples v") {
            header.schema_version = v.trim().parse().ok();
        } else if let Some(json) = line.strip_prefix(RUN_LINE_PREFIX) {
            header.run = Some(serde_json::from_str(json)?);
        }
    }
    Ok(header)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_rows_and_run_line_round_trip() {
        let run = RunInputs {
            profile: Some("s-pma".into()),
            seed: Some(3),
            trajectory: Some(serde_json::json!("sine:20:1")),
            ..RunInputs::default()
        };
        let mut w = SamplesCsvWriter::new(Vec::new(), Some(&run)).unwrap();
        let mut t = ankle_protocol::Telemetry {
            encoder_counts: 123,
            ..Default::default()
        };
        let rows: Vec<SampleRow> = (0..3)
            .map(|i| {
                t.sample_seq = i;
                SampleRow::from_telemetry(&t).with_host_rx_us(u64::from(i) * 7)
            })
            .collect();
        rows.iter().for_each(|r| w.write(r).unwrap());
        let bytes = w.into_inner().unwrap();
        let text = String::from_utf8(bytes.clone()).unwrap();
        assert!(text.starts_with("# ankle-hil samples v2\n# run: {\"profile\":\"s-pma\""));
        let head = read_header(bytes.as_slice()).unwrap();
        assert_eq!(head.schema_version, Some(SCHEMA_VERSION));
        assert_eq!(head.run, Some(run));
        let back: Vec<SampleRow> = reader(bytes.as_slice())
            .deserialize()
            .collect::<Result<_, _>>()
            .unwrap();
        assert_eq!(back, rows);
    }

    #[test]
    fn a_run_without_samples_still_has_its_header_row() {
        let w = SamplesCsvWriter::new(Vec::new(), None).unwrap();
        let text = String::from_utf8(w.into_inner().unwrap()).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], SCHEMA_LINE);
        assert_eq!(lines[1].split(',').collect::<Vec<_>>(), columns());
        assert!(columns().iter().any(|c| c == "pressure_a_kpa"));
    }
}
