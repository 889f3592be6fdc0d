//! A run's samples CSV as the daemon writes it (`GET /runs/{id}/samples`):
//! optional `# key: value` comment lines first (a `# run: {json}` line
//! carries the run's replay inputs), then one row per telemetry sample with
//! the raw telemetry fields by name (other columns are ignored).

use std::io::{BufRead, BufReader, Read};
use std::path::Path;

use ankle_protocol::Telemetry;
use serde::Deserialize;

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

/// The raw telemetry columns of a samples row.
#[derive(Debug, Deserialize)]
struct RawRow {
    mcu_time_us: u64,
    sample_seq: u32,
    encoder_counts: i32,
    desired_angle_mdeg: i32,
    force_cn: i32,
    pressure_a_kpa: u16,
    pressure_b_kpa: u16,
    valve_mask: u8,
    recruited_a: u8,
    recruited_b: u8,
    duty_a_permille: u16,
    duty_b_permille: u16,
    flags: u8,
}

impl From<RawRow> for Telemetry {
    fn from(r: RawRow) -> Self {
        Telemetry {
            mcu_time_us: r.mcu_time_us,
            sample_seq: r.sample_seq,
            encoder_counts: r.encoder_counts,
            desired_angle_mdeg: r.desired_angle_mdeg,
            force_cn: r.force_cn,
            pressure_a_kpa: r.pressure_a_kpa,
            pressure_b_kpa: r.pressure_b_kpa,
            valve_mask: r.valve_mask,
            recruited_a: r.recruited_a,
            recruited_b: r.recruited_b,
            duty_a_permille: r.duty_a_permille,
            duty_b_permille: r.duty_b_permille,
            flags: r.flags,
        }
    }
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
        for row in csv.deserialize::<RawRow>() {
            let row = row.map_err(|e| RunFileError::Csv {
                file: file.to_owned(),
                reason: e.to_string(),
            })?;
            samples.push(row.into());
        }
        Ok(Self { run, samples })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_run_line_and_the_raw_columns() {
        let text = "# run: {\"profile\":\"multi-pma-4\"}\n\
            host_rx_us,mcu_time_us,sample_seq,encoder_counts,desired_angle_mdeg,force_cn,pressure_a_kpa,pressure_b_kpa,valve_mask,recruited_a,recruited_b,duty_a_permille,duty_b_permille,flags,angle_deg\n\
            5,1000,1,10,0,0,12,0,1,1,1,500,0,3,0.36\n\
            6,2000,2,11,0,0,13,0,0,1,1,500,0,3,0.396\n";
        let f = RunFile::read("t.csv", text.as_bytes()).expect("read");
        assert_eq!(f.run.expect("run")["profile"], "multi-pma-4");
        assert_eq!(f.samples.len(), 2);
        assert_eq!(f.samples[1].encoder_counts, 11);
        assert_eq!(f.samples[0].valve_mask, 1);
        let bad = RunFile::read("t.csv", "mcu_time_us\nx\n".as_bytes()).expect_err("bad row");
        assert!(bad.to_string().contains("t.csv"), "{bad}");
    }
}
