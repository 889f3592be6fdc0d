//! `simulate --parquet FILE` and `--mcap FILE`: the run's samples in the
//! formats of `ankle-records`, from the same rows as the CSV (plant truth
//! included), written as the run goes.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use ankle_protocol::Telemetry;
use ankle_records::mcap::{EventMessage, McapRun};
use ankle_records::parquet::ParquetSamples;
use ankle_records::{RecordError, SampleRow};

use crate::offline::simulate::PlantTruth;

/// The files `simulate` was asked for, open.
#[derive(Debug, Default)]
pub struct RecordFiles {
    parquet: Option<ParquetSamples<BufWriter<File>>>,
    mcap: Option<McapRun<BufWriter<File>>>,
    first_time_us: Option<u64>,
    last_time_us: Option<u64>,
    error: Option<RecordError>,
}

impl RecordFiles {
    /// Create the files asked for; `inputs` goes into the MCAP's metadata.
    pub fn create(
        parquet: Option<&Path>,
        mcap: Option<&Path>,
        inputs: &BTreeMap<String, String>,
    ) -> Result<Self, RecordError> {
        let open = |p: &Path| File::create(p).map(BufWriter::new);
        Ok(Self {
            parquet: parquet
                .map(open)
                .transpose()?
                .map(ParquetSamples::new)
                .transpose()?,
            mcap: mcap
                .map(open)
                .transpose()?
                .map(|f| McapRun::new(f, inputs))
                .transpose()?,
            ..Self::default()
        })
    }

    /// One sample with the plant's truth; the first error is kept for
    /// [`Self::finish`] and later samples are dropped.
    pub fn push(&mut self, t: &Telemetry, truth: &PlantTruth) {
        if self.error.is_some() || (self.parquet.is_none() && self.mcap.is_none()) {
            return;
        }
        let row = SampleRow::from_telemetry(t).with_plant_truth(truth);
        self.first_time_us.get_or_insert(t.mcu_time_us);
        self.last_time_us = Some(t.mcu_time_us);
        if let Err(e) = self.write(&row) {
            self.error = Some(e);
        }
    }

    fn write(&mut self, row: &SampleRow) -> Result<(), RecordError> {
        if let Some(p) = self.parquet.as_mut() {
            p.push(row)?;
        }
        if let Some(m) = self.mcap.as_mut() {
            m.push(row)?;
        }
        Ok(())
    }

    /// Write the run's end (its faults and finish reason, at the last
    /// sample's MCU time, on the MCAP's events) and close the files.
    pub fn finish(self, faults: &[String], finish_reason: &str) -> Result<(), RecordError> {
        if let Some(e) = self.error {
            return Err(e);
        }
        if let Some(p) = self.parquet {
            p.finish()?.flush()?;
        }
        if let Some(mut m) = self.mcap {
            let at = self.last_time_us.or(self.first_time_us).unwrap_or(0);
            for fault in faults {
                m.event(&EventMessage {
                    mcu_time_us: at,
                    kind: "fault",
                    text: fault,
                    at: None,
                })?;
            }
            m.event(&EventMessage {
                mcu_time_us: at,
                kind: "run",
                text: &format!("finished: {finish_reason}"),
                at: None,
            })?;
            m.finish()?.flush()?;
        }
        Ok(())
    }
}
