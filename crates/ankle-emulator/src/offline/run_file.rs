//! A run's samples CSV as the daemon writes it (`GET /runs/{id}/samples`):
//! optional `# key: value` comment lines first (a `# run: {json}` line
//! carries the run's replay inputs), then one row per telemetry sample with
//! the columns of `ankle_analysis::SampleRow` (the schema every samples CSV
//! shares), each turned back into its telemetry sample exactly.

use std::io::{BufRead, BufReader, Read};
use std::path::Path;

use ankle_analysis::SampleRow;
use ankle_protocol::Telemetry;

/// Why a run file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum RunFileError {
    /// I/O.
    #[error("reading {file}: {source}")]
    Read {
        /// The file.
        file: String,
        /// The error.
        source: std::io::Error,
    },
    /// A row that is not a telemetry sample.
    #[error("{file}: {reason}")]
    Csv {
        /// The file.
        file: String,
        /// The parser's message (with the line).
        reason: String,
    },
    /// The `# run:` line is not the JSON expected.
    #[error("{file}: the `# run:` line: {reason}")]
    RunLine {
        /// The file.
        file: String,
        /// Why.
        reason: String,
    },
}

/// A run file, read.
#[derive(Debug, Clone, Default)]
pub struct RunFile {
    /// The `# run:` JSON, if the file has one.
    pub run: Option<serde_json::Value>,
    /// The samples, in file order.
    pub samples: Vec<Telemetry>,
}

impl RunFile {
    /// Reads the run file at `path`.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, RunFileError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        // The daemon keeps its samples zstd-compressed; older files are plain.
        let f = ankle_analysis::samples_file::open(path).map_err(|source| RunFileError::Read {
            file: file.clone(),
            source,
        })?;
        Self::read(&file, f)
    }

    /// Reads a run file from `reader`; `file` names it in errors.
    pub fn read(file: &str, reader: impl Read) -> Result<Self, RunFileError> {
        let mut reader = BufReader::new(reader);
        let mut run = None;
        let mut header = String::new();
        loop {
            header.clear();
            let n = reader
                .read_line(&mut header)
                .map_err(|source| RunFileError::Read {
                    file: file.to_owned(),
                    source,
                })?;
            if n == 0 || !header.starts_with('#') {
                break;
            }
            if let Some(json) = header.trim_end().strip_prefix("# run:") {
                run =
                    Some(
                        serde_json::from_str(json.trim()).map_err(|e| RunFileError::RunLine {
                            file: file.to_owned(),
                            reason: e.to_string(),
                        })?,
                    );
            }
        }
        let rest = header.as_bytes().chain(reader);
        let mut csv = csv::Reader::from_reader(rest);
        let mut samples = Vec::new();
        for row in csv.deserialize::<SampleRow>() {
            let row = row.map_err(|e| RunFileError::Csv {
                file: file.to_owned(),
                reason: e.to_string(),
            })?;
            samples.push(row.telemetry());
        }
        Ok(Self { run, samples })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_run_line_and_the_samples_rows_exactly() {
        let telemetry = |k: u32| Telemetry {
            mcu_time_us: 1000 * u64::from(k),
            sample_seq: k,
            encoder_counts: 10 + k as i32,
            desired_angle_mdeg: -1234,
            force_cn: 5678,
            pressure_a_kpa: 12,
            pressure_b_kpa: 0,
            valve_mask: 1,
            recruited_a: 1,
            recruited_b: 1,
            duty_a_permille: 500,
            duty_b_permille: 0,
            flags: 3,
        };
        let run = ankle_analysis::RunInputs {
            profile: Some("multi-pma-4".into()),
            ..ankle_analysis::RunInputs::default()
        };
        let mut w =
            ankle_analysis::samples_csv::SamplesCsvWriter::new(Vec::new(), Some(&run)).expect("w");
        for k in 1..=2 {
            w.write(&SampleRow::from_telemetry(&telemetry(k)))
                .expect("row");
        }
        let text = w.into_inner().expect("csv");
        let f = RunFile::read("t.csv", text.as_slice()).expect("read");
        assert_eq!(f.run.expect("run")["profile"], "multi-pma-4");
        assert_eq!(f.samples, vec![telemetry(1), telemetry(2)]);
        let bad = RunFile::read("t.csv", "mcu_time_us\nx\n".as_bytes()).expect_err("bad row");
        assert!(bad.to_string().contains("t.csv"), "{bad}");
    }
}
