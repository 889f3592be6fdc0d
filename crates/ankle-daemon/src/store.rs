//! Durable run records: an SQLite database `<data-dir>/ankle.sqlite3` holds
//! every run (request, state, timestamps, metrics, measurements, verdict,
//! reason) and its event log; the telemetry samples of run `N` are in
//! `<data-dir>/runs/N.csv`, one row per sample, flushed as they arrive.
//!
//! At open, a run still marked `running` (or `queued`) is from a daemon that
//! stopped without finishing it: it is marked `interrupted`, its metrics are
//! recomputed from the samples it left, and nothing recorded is dropped.

use std::fs::{self, File};
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};
use std::time::{Duration, Instant};

use ankle_analysis::MetricsAccumulator;
use ankle_protocol::Telemetry;
use rusqlite::{Connection, OptionalExtension, params};
use serde::{Deserialize, Serialize};

pub mod disk;

use crate::runs::model::{
    Measurement, Run, RunEvent, RunMetricsView, RunPage, RunRequest, RunState, Verdict,
};

/// Errors of the record store.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// SQLite failed.
    #[error("database: {0}")]
    Sql(#[from] rusqlite::Error),
    /// A file under the data directory could not be read or written.
    #[error("file: {0}")]
    Io(#[from] std::io::Error),
    /// A samples file could not be written or parsed.
    #[error("samples csv: {0}")]
    Csv(#[from] csv::Error),
    /// A stored JSON column could not be (de)serialised.
    #[error("stored json: {0}")]
    Json(#[from] serde_json::Error),
    /// A stored value is not one the daemon writes.
    #[error("corrupt record: {0}")]
    Corrupt(String),
}

const SCHEMA: &str = "
CREATE TABLE IF NOT EXISTS runs (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    state TEXT NOT NULL,
    request TEXT NOT NULL,
    created_at TEXT NOT NULL,
    started_at TEXT,
    finished_at TEXT,
    metrics TEXT,
    measurements TEXT,
    verdict TEXT,
    reason TEXT
);
CREATE TABLE IF NOT EXISTS run_events (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    run_id INTEGER NOT NULL REFERENCES runs(id),
    at TEXT NOT NULL,
    bench_time_us INTEGER,
    kind TEXT NOT NULL,
    text TEXT NOT NULL
);
CREATE INDEX IF NOT EXISTS run_events_by_run ON run_events(run_id, id);
";

/// The record store (thread-safe; calls are short and synchronous).
#[derive(Debug)]
pub struct Store {
    conn: Mutex<Connection>,
    data_dir: PathBuf,
}

/// The final record of a run.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// Final state.
    pub state: RunState,
    /// Metrics.
    pub metrics: RunMetricsView,
    /// Measurements with their limits.
    pub measurements: Vec<Measurement>,
    /// Verdict.
    pub verdict: Verdict,
    /// Reason of a failure, abort or interruption.
    pub reason: Option<String>,
}

/// Host time now, RFC 3339 with milliseconds.
pub fn now_rfc3339() -> String {
    chrono::Utc::now().to_rfc3339_opts(chrono::SecondsFormat::Millis, true)
}

impl Store {
    /// Open (or create) the store under `data_dir` and mark runs left
    /// running by a previous daemon as `interrupted`.
    pub fn open(data_dir: &Path) -> Result<Self, StoreError> {
        fs::create_dir_all(data_dir.join("runs"))?;
        let conn = Connection::open(data_dir.join("ankle.sqlite3"))?;
        conn.pragma_update(None, "journal_mode", "WAL")?;
        conn.pragma_update(None, "synchronous", "NORMAL")?;
        conn.execute_batch(SCHEMA)?;
        let store = Self {
            conn: Mutex::new(conn),
            data_dir: data_dir.to_owned(),
        };
        store.mark_interrupted()?;
        Ok(store)
    }

    /// The data directory.
    pub fn data_dir(&self) -> &Path {
        &self.data_dir
    }

    /// Path of the samples CSV of run `id`.
    pub fn samples_path(&self, id: i64) -> PathBuf {
        self.data_dir.join("runs").join(format!("{id}.csv"))
    }

    /// Path of the rerun recording of run `id` (written by a recorder, if any).
    pub fn recording_path(&self, id: i64) -> PathBuf {
        self.data_dir.join("runs").join(format!("{id}.rrd"))
    }

    fn conn(&self) -> MutexGuard<'_, Connection> {
        // A poisoned lock only means another thread panicked mid-call; the
        // connection itself is still usable.
        self.conn.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Record a new queued run; returns its id.
    pub fn insert_run(&self, request: &RunRequest, created_at: &str) -> Result<i64, StoreError> {
        let conn = self.conn();
        conn.execute(
            "INSERT INTO runs (state, request, created_at) VALUES (?1, ?2, ?3)",
            params![
                RunState::Queued.as_str(),
                serde_json::to_string(request)?,
                created_at
            ],
        )?;
        Ok(conn.last_insert_rowid())
    }

    /// Mark run `id` as running from `started_at`.
    pub fn set_running(&self, id: i64, started_at: &str) -> Result<(), StoreError> {
        self.conn().execute(
            "UPDATE runs SET state = ?2, started_at = ?3 WHERE id = ?1",
            params![id, RunState::Running.as_str(), started_at],
        )?;
        Ok(())
    }

    /// Store the final record of run `id`.
    pub fn finish_run(&self, id: i64, outcome: &RunOutcome) -> Result<(), StoreError> {
        self.conn().execute(
            "UPDATE runs SET state = ?2, finished_at = ?3, metrics = ?4, measurements = ?5,
             verdict = ?6, reason = ?7 WHERE id = ?1",
            params![
                id,
                outcome.state.as_str(),
                now_rfc3339(),
                serde_json::to_string(&outcome.metrics)?,
                serde_json::to_string(&outcome.measurements)?,
                outcome.verdict.as_str(),
                outcome.reason,
            ],
        )?;
        Ok(())
    }

    /// Append an entry to run `id`'s event log.
    pub fn append_event(&self, id: i64, event: &RunEvent) -> Result<(), StoreError> {
        self.conn().execute(
            "INSERT INTO run_events (run_id, at, bench_time_us, kind, text) VALUES (?1, ?2, ?3, ?4, ?5)",
            params![
                id,
                event.at,
                event.bench_time_us.map(|t| t as i64),
                event.kind,
                event.text
            ],
        )?;
        Ok(())
    }

    /// Append entries to run `id`'s event log, in one transaction.
    pub fn append_events(&self, id: i64, events: &[RunEvent]) -> Result<(), StoreError> {
        let mut conn = self.conn();
        let tx = conn.transaction()?;
        {
            let mut insert = tx.prepare_cached(
                "INSERT INTO run_events (run_id, at, bench_time_us, kind, text) VALUES (?1, ?2, ?3, ?4, ?5)",
            )?;
            for event in events {
                insert.execute(params![
                    id,
                    event.at,
                    event.bench_time_us.map(|t| t as i64),
                    event.kind,
                    event.text
                ])?;
            }
        }
        tx.commit()?;
        Ok(())
    }

    /// Run `id`, if it exists.
    pub fn get_run(&self, id: i64) -> Result<Option<Run>, StoreError> {
        let conn = self.conn();
        let row = conn
            .query_row(
                "SELECT id, state, request, created_at, started_at, finished_at, metrics,
                 measurements, verdict, reason FROM runs WHERE id = ?1",
                params![id],
                StoredRun::from_row,
            )
            .optional()?;
        match row {
            Some(stored) => {
                let events = Self::events(&conn, id)?;
                Ok(Some(stored.into_run(events)?))
            }
            None => Ok(None),
        }
    }

    /// A page of runs, newest first (`page` from 1).
    pub fn list_runs(&self, page: u64, per_page: u64) -> Result<RunPage, StoreError> {
        let conn = self.conn();
        let total: i64 = conn.query_row("SELECT COUNT(*) FROM runs", [], |r| r.get(0))?;
        let offset = page.saturating_sub(1).saturating_mul(per_page);
        let mut stmt = conn.prepare(
            "SELECT id, state, request, created_at, started_at, finished_at, metrics,
             measurements, verdict, reason FROM runs ORDER BY id DESC LIMIT ?1 OFFSET ?2",
        )?;
        let stored = stmt
            .query_map(
                params![clamp_i64(per_page), clamp_i64(offset)],
                StoredRun::from_row,
            )?
            .collect::<Result<Vec<_>, _>>()?;
        let mut runs = Vec::with_capacity(stored.len());
        for s in stored {
            let events = Self::events(&conn, s.id)?;
            runs.push(s.into_run(events)?);
        }
        Ok(RunPage {
            runs,
            total: total.max(0) as u64,
            page,
            per_page,
        })
    }

    fn events(conn: &Connection, id: i64) -> Result<Vec<RunEvent>, StoreError> {
        let mut stmt = conn.prepare(
            "SELECT at, bench_time_us, kind, text FROM run_events WHERE run_id = ?1 ORDER BY id",
        )?;
        let rows = stmt.query_map(params![id], |r| {
            Ok(RunEvent {
                at: r.get(0)?,
                bench_time_us: r.get::<_, Option<i64>>(1)?.map(|t| t.max(0) as u64),
                kind: r.get(2)?,
                text: r.get(3)?,
            })
        })?;
        Ok(rows.collect::<Result<Vec<_>, _>>()?)
    }

    /// Ids of runs that are queued (in submission order).
    pub fn queued_run_ids(&self) -> Result<Vec<i64>, StoreError> {
        let conn = self.conn();
        let mut stmt = conn.prepare("SELECT id FROM runs WHERE state = 'queued' ORDER BY id")?;
        let ids = stmt.query_map([], |r| r.get(0))?;
        Ok(ids.collect::<Result<Vec<_>, _>>()?)
    }

    /// Retention: delete every finished run but the newest `keep` — its
    /// samples CSV and recording first, then its rows (run and event log)
    /// in one transaction; a run whose files cannot be removed keeps its
    /// rows. Queued and running runs are never deleted. Returns the ids
    /// deleted.
    pub fn prune_finished(&self, keep: u64) -> Result<Vec<i64>, StoreError> {
        let ids: Vec<i64> = {
            let conn = self.conn();
            let mut stmt = conn.prepare(
                "SELECT id FROM runs WHERE state NOT IN (?1, ?2) ORDER BY id DESC LIMIT -1 OFFSET ?3",
            )?;
            stmt.query_map(
                params![
                    RunState::Queued.as_str(),
                    RunState::Running.as_str(),
                    clamp_i64(keep)
                ],
                |r| r.get(0),
            )?
            .collect::<Result<_, _>>()?
        };
        let mut deleted = Vec::with_capacity(ids.len());
        for id in ids {
            let files = [self.samples_path(id), self.recording_path(id)];
            let removed = files.iter().try_for_each(|f| match fs::remove_file(f) {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(e),
                _ => Ok(()),
            });
            if let Err(e) = removed {
                tracing::warn!(run = id, error = %e, "retention: cannot remove the run's files; its record stays");
                continue;
            }
            let mut conn = self.conn();
            let tx = conn.transaction()?;
            tx.execute("DELETE FROM run_events WHERE run_id = ?1", params![id])?;
            tx.execute("DELETE FROM runs WHERE id = ?1", params![id])?;
            tx.commit()?;
            deleted.push(id);
        }
        Ok(deleted)
    }

    fn mark_interrupted(&self) -> Result<(), StoreError> {
        let runs: Vec<(i64, String)> = {
            let conn = self.conn();
            let mut stmt =
                conn.prepare("SELECT id, state FROM runs WHERE state IN ('running', 'queued')")?;
            let rows = stmt.query_map([], |r| Ok((r.get(0)?, r.get(1)?)))?;
            rows.collect::<Result<Vec<_>, _>>()?
        };
        for (id, state) in runs {
            truncate_partial_row(&self.samples_path(id))?;
            let metrics = self.metrics_from_samples(id)?;
            let reason = if state == "running" {
                "interrupted: the daemon stopped during the run"
            } else {
                "interrupted: the daemon stopped before the run started"
            };
            let outcome = RunOutcome {
                state: RunState::Interrupted,
                metrics,
                measurements: Vec::new(),
                verdict: Verdict::Fail,
                reason: Some(reason.into()),
            };
            self.finish_run(id, &outcome)?;
            self.append_event(
                id,
                &RunEvent {
                    at: now_rfc3339(),
                    bench_time_us: None,
                    kind: "run".into(),
                    text: format!("was {state}; marked interrupted at daemon start"),
                },
            )?;
        }
        Ok(())
    }

    /// Recompute a run's metrics from its samples file (for interrupted runs).
    pub fn metrics_from_samples(&self, id: i64) -> Result<RunMetricsView, StoreError> {
        let mut acc = MetricsAccumulator::default();
        let path = self.samples_path(id);
        if path.exists() {
            let mut reader = csv::Reader::from_path(&path)?;
            for row in reader.deserialize::<SampleRow>() {
                match row {
                    Ok(row) => acc.push(&row.telemetry()),
                    // A row cut short by a crash ends the usable data.
                    Err(_) => break,
                }
            }
        }
        let analysis = acc.finish();
        Ok(RunMetricsView {
            dropped_frames: analysis.sequence.missing_samples,
            accounting: ankle_analysis::AccountingStats {
                samples: analysis.samples,
                missing_samples: analysis.sequence.missing_samples,
                ..Default::default()
            },
            analysis,
            corrupted_frames: 0,
            mcu_reported_samples: None,
        })
    }
}

/// Cut a samples file after its last complete row (a crash may have left
/// half a row), so the file and the metrics recomputed from it agree.
fn truncate_partial_row(path: &Path) -> Result<(), StoreError> {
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

fn clamp_i64(v: u64) -> i64 {
    i64::try_from(v).unwrap_or(i64::MAX)
}

struct StoredRun {
    id: i64,
    state: String,
    request: String,
    created_at: String,
    started_at: Option<String>,
    finished_at: Option<String>,
    metrics: Option<String>,
    measurements: Option<String>,
    verdict: Option<String>,
    reason: Option<String>,
}

impl StoredRun {
    fn from_row(r: &rusqlite::Row<'_>) -> rusqlite::Result<Self> {
        Ok(Self {
            id: r.get(0)?,
            state: r.get(1)?,
            request: r.get(2)?,
            created_at: r.get(3)?,
            started_at: r.get(4)?,
            finished_at: r.get(5)?,
            metrics: r.get(6)?,
            measurements: r.get(7)?,
            verdict: r.get(8)?,
            reason: r.get(9)?,
        })
    }

    fn into_run(self, events: Vec<RunEvent>) -> Result<Run, StoreError> {
        let state = RunState::parse(&self.state)
            .ok_or_else(|| StoreError::Corrupt(format!("run state {:?}", self.state)))?;
        let verdict = match self.verdict.as_deref() {
            None => None,
            Some("pass") => Some(Verdict::Pass),
            Some("fail") => Some(Verdict::Fail),
            Some(other) => return Err(StoreError::Corrupt(format!("verdict {other:?}"))),
        };
        Ok(Run {
            id: self.id,
            state,
            request: serde_json::from_str(&self.request)?,
            created_at: self.created_at,
            started_at: self.started_at,
            finished_at: self.finished_at,
            progress: None,
            metrics: self
                .metrics
                .as_deref()
                .map(serde_json::from_str)
                .transpose()?,
            measurements: self
                .measurements
                .as_deref()
                .map(serde_json::from_str)
                .transpose()?
                .unwrap_or_default(),
            verdict,
            reason: self.reason,
            events,
        })
    }
}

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::runs::model::TrajectoryRequest;

    fn request() -> RunRequest {
        RunRequest {
            profile: "multi-pma-4".into(),
            trajectory: TrajectoryRequest::Sine {
                amplitude_deg: 20.0,
                omega_rad_s: 1.0,
                offset_deg: 0.0,
                duration_s: 12.0,
            },
            load_kg: Some(3.0),
            seed: Some(1),
            gains: None,
            controller: None,
            limits: Default::default(),
            faults: Vec::new(),
        }
    }

    fn telemetry(i: u32) -> Telemetry {
        Telemetry {
            mcu_time_us: u64::from(i) * 1000,
            sample_seq: i,
            encoder_counts: i as i32,
            desired_angle_mdeg: 1000,
            ..Telemetry::default()
        }
    }

    #[test]
    fn a_running_run_is_interrupted_at_reopen_and_keeps_its_samples() -> anyhow::Result<()> {
        let dir = tempfile::tempdir()?;
        let id = {
            let store = Store::open(dir.path())?;
            let id = store.insert_run(&request(), &now_rfc3339())?;
            store.set_running(id, &now_rfc3339())?;
            let mut w = SampleWriter::create(&store.samples_path(id))?;
            for i in 0..10 {
                w.write(&SampleRow::new(&telemetry(i), u64::from(i)))?;
            }
            w.flush()?;
            // A crash in the middle of a row.
            use std::io::Write as _;
            let mut f = fs::OpenOptions::new()
                .append(true)
                .open(store.samples_path(id))?;
            f.write_all(b"123,45")?;
            id
        };
        let store = Store::open(dir.path())?;
        let run = store
            .get_run(id)?
            .ok_or_else(|| anyhow::anyhow!("run gone"))?;
        assert_eq!(run.state, RunState::Interrupted);
        assert_eq!(run.request, request());
        assert_eq!(run.metrics.map(|m| m.analysis.samples), Some(10));
        let text = fs::read_to_string(store.samples_path(id))?;
        assert_eq!(text.lines().count(), 11, "header and the 10 complete rows");
        assert_eq!(run.verdict, Some(Verdict::Fail));
        Ok(())
    }

    #[test]
    fn sample_rows_round_trip_to_telemetry() {
        let t = telemetry(7);
        assert_eq!(SampleRow::new(&t, 5).telemetry(), t);
    }

    #[test]
    fn runs_are_paged_newest_first() -> anyhow::Result<()> {
        let dir = tempfile::tempdir()?;
        let store = Store::open(dir.path())?;
        for _ in 0..5 {
            store.insert_run(&request(), &now_rfc3339())?;
        }
        let page = store.list_runs(2, 2)?;
        assert_eq!(page.total, 5);
        let ids: Vec<i64> = page.runs.iter().map(|r| r.id).collect();
        assert_eq!(ids, vec![3, 2]);
        Ok(())
    }

    #[test]
    fn retention_deletes_files_and_rows_of_old_finished_runs_only() -> anyhow::Result<()> {
        let dir = tempfile::tempdir()?;
        let store = Store::open(dir.path())?;
        let ids: Vec<i64> = (0..5)
            .map(|_| store.insert_run(&request(), &now_rfc3339()))
            .collect::<Result<_, _>>()?;
        for &id in &ids[..4] {
            fs::write(store.samples_path(id), "")?;
            fs::write(store.recording_path(id), "rrd")?;
            store.append_event(
                id,
                &RunEvent {
                    at: now_rfc3339(),
                    bench_time_us: None,
                    kind: "run".into(),
                    text: "t".into(),
                },
            )?;
            let outcome = RunOutcome {
                state: RunState::Completed,
                metrics: store.metrics_from_samples(id)?,
                measurements: Vec::new(),
                verdict: Verdict::Pass,
                reason: None,
            };
            store.finish_run(id, &outcome)?;
        }
        // ids[4] stays queued.
        let deleted = store.prune_finished(2)?;
        assert_eq!(deleted, vec![ids[1], ids[0]]);
        for &id in &ids[..2] {
            assert!(store.get_run(id)?.is_none());
            assert!(!store.samples_path(id).exists());
            assert!(!store.recording_path(id).exists());
        }
        for &id in &ids[2..] {
            assert!(store.get_run(id)?.is_some());
        }
        assert!(store.samples_path(ids[3]).exists());
        let orphans: i64 = store.conn().query_row(
            "SELECT COUNT(*) FROM run_events WHERE run_id NOT IN (SELECT id FROM runs)",
            [],
            |r| r.get(0),
        )?;
        assert_eq!(orphans, 0);
        Ok(())
    }
}
