//! The samples of a run: one CSV row per telemetry sample (raw fields as
//! received, host receive time, derived values in engineering units),
//! flushed as they arrive, and the recovery of a file a crash cut short.

use std::fs::{self, File};
use std::io::BufWriter;
use std::path::Path;
use std::time::{Duration, Instant};

use ankle_protocol::Telemetry;
use serde::{Deserialize, Serialize};

use super::StoreError;

/// One row of a run's samples CSV: the raw telemetry fields as received,
/// the host receive time, and the derived values in engineering units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SampleRow {
    /// Host receive time, µs since the run started on the host.
    pub host_rx_us: u64,
    /// MCU time, µs.
    pub mcu_time_us: u64,
    /// Telemetry sample sequence.
    pub sample_seq: u32,
    /// Encoder counts.
    pub encoder_counts: i32,
    /// Desired angle, millidegrees.
    pub desired_angle_mdeg: i32,
    /// Force transducer, centinewtons.
    pub force_cn: i32,
    /// Side A pressure, kPa gauge.
    pub pressure_a_kpa: u16,
    /// Side B pressure, kPa gauge.
    pub pressure_b_kpa: u16,
    /// Valve bitmask.
    pub valve_mask: u8,
    /// Recruited PMAs, side A.
    pub recruited_a: u8,
    /// Recruited PMAs, side B.
    pub recruited_b: u8,
    /// Duty side A, per mille.
    pub duty_a_permille: u16,
    /// Duty side B, per mille.
    pub duty_b_permille: u16,
    /// State flags.
    pub flags: u8,
    /// Measured angle, degrees.
    pub angle_deg: f64,
    /// Desired angle, degrees.
    pub desired_deg: f64,
    /// Angle error θd − θ, degrees.
    pub error_deg: f64,
    /// Force F_A − F_B, newtons.
    pub force_n: f64,
}

impl SampleRow {
    /// The row of sample `t` received `host_rx_us` after the run started.
    pub fn new(t: &Telemetry, host_rx_us: u64) -> Self {
        Self {
            host_rx_us,
            mcu_time_us: t.mcu_time_us,
            sample_seq: t.sample_seq,
            encoder_counts: t.encoder_counts,
            desired_angle_mdeg: t.desired_angle_mdeg,
            force_cn: t.force_cn,
            pressure_a_kpa: t.pressure_a_kpa,
            pressure_b_kpa: t.pressure_b_kpa,
            valve_mask: t.valve_mask,
            recruited_a: t.recruited_a,
            recruited_b: t.recruited_b,
            duty_a_permille: t.duty_a_permille,
            duty_b_permille: t.duty_b_permille,
            flags: t.flags,
            angle_deg: t.angle_deg(),
            desired_deg: t.desired_deg(),
            error_deg: t.error_deg(),
            force_n: t.force_n(),
        }
    }

    /// The telemetry sample the row was made from.
    pub fn telemetry(&self) -> Telemetry {
        Telemetry {
            mcu_time_us: self.mcu_time_us,
            sample_seq: self.sample_seq,
            encoder_counts: self.encoder_counts,
            desired_angle_mdeg: self.desired_angle_mdeg,
            force_cn: self.force_cn,
            pressure_a_kpa: self.pressure_a_kpa,
            pressure_b_kpa: self.pressure_b_kpa,
            valve_mask: self.valve_mask,
            recruited_a: self.recruited_a,
            recruited_b: self.recruited_b,
            duty_a_permille: self.duty_a_permille,
            duty_b_permille: self.duty_b_permille,
            flags: self.flags,
        }
    }
}

/// Writer of one run's samples CSV; flushes at least every 100 ms so a
/// crash loses at most the last moment of data.
#[derive(Debug)]
pub struct SampleWriter {
    writer: csv::Writer<BufWriter<File>>,
    last_flush: Instant,
}

impl SampleWriter {
    /// Create (truncate) the samples file at `path`.
    pub fn create(path: &Path) -> Result<Self, StoreError> {
        let file = File::create(path)?;
        Ok(Self {
            writer: csv::Writer::from_writer(BufWriter::new(file)),
            last_flush: Instant::now(),
        })
    }

    /// Append one row.
    pub fn write(&mut self, row: &SampleRow) -> Result<(), StoreError> {
        self.writer.serialize(row)?;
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
