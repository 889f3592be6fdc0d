//! Durable run records: one store over two database engines — SQLite
//! (the default: the file `<data-dir>/ankle.sqlite3`, one bench) or
//! PostgreSQL (`--db postgres://…`, a lab of benches sharing one record and
//! one queue). Every run (request, state, timestamps, metrics,
//! measurements, verdict, reason, its bench, who submitted it, its suite,
//! where its files are) and its event log are rows; the telemetry samples
//! of run `N` are in `<data-dir>/runs/N.csv`, one row per sample, flushed
//! as they arrive ([`samples`]).
//!
//! **Why sqlx.** One async API over both engines (its `Any` driver: the
//! same query text, `$N` placeholders, runs on SQLite and PostgreSQL), so
//! the run manager never blocks a tokio worker on a database call; pools
//! with acquire timeouts instead of one mutex-guarded connection; its
//! migrator, which records what was applied and serialises concurrent
//! daemons on PostgreSQL with an advisory lock; and PostgreSQL's
//! LISTEN/NOTIFY through `PgListener`, the lab queue's wake-up
//! ([`crate::lab`]). No compile-time query macros: the build needs no
//! database. (rusqlite, used before, is SQLite only, synchronous, and its
//! `libsqlite3-sys` cannot be linked beside sqlx's.)
//!
//! At open, a run left `running` by a previous daemon of this bench (and,
//! with SQLite, a `queued` one) is marked `interrupted`, its metrics are
//! recomputed from the samples it left, and nothing recorded is dropped.
//! With PostgreSQL a queued run stays queued: it belongs to the lab.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::time::Duration;

use ankle_analysis::MetricsAccumulator;
use sqlx::any::{AnyPoolOptions, AnyRow};
use sqlx::{AnyConnection, AnyPool, Executor, Row};

pub mod disk;
pub mod lab;
pub mod pruning;
pub mod run_filter;
pub mod samples;
pub mod schema;
pub mod suites;
#[cfg(test)]
pub(crate) mod testdb;
#[cfg(test)]
mod tests;
pub mod twin;

pub use samples::SampleWriter;
pub use schema::Backend;

use crate::record::{
    Measurement, Run, RunEvent, RunEventKind, RunEventPage, RunEventSummary, RunMetricsView,
    RunPage, RunRequest, RunState, SUMMARY_LATEST_EVENTS, Verdict,
};

/// Errors of the record store.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// The database failed.
    #[error("database: {0}")]
    Sql(#[from] sqlx::Error),
    /// The schema could not be brought up to date.
    #[error("migrations: {0}")]
    Migrate(#[from] sqlx::migrate::MigrateError),
    /// A file under the data directory could not be read or written.
    #[error("file: {0}")]
    Io(#[from] std::io::Error),
    /// A samples file could not be written or parsed.
    #[error("samples csv: {0}")]
    Csv(#[from] csv::Error),
    /// A samples file could not be written or its header read.
    #[error("{0}")]
    Samples(#[from] ankle_analysis::SamplesCsvError),
    /// A stored JSON column could not be (de)serialised.
    #[error("stored json: {0}")]
    Json(#[from] serde_json::Error),
    /// A stored value is not one the daemon writes.
    #[error("corrupt record: {0}")]
    Corrupt(String),
    /// `--db` is not a URL of a supported engine.
    #[error("--db {0:?}: give sqlite://PATH or postgres://user@host:port/db")]
    BadUrl(String),
}

/// The record store (cheap to share: a connection pool).
#[derive(Debug, Clone)]
pub struct Store {
    pool: AnyPool,
    backend: Backend,
    url: String,
    data_dir: PathBuf,
    bench_id: String,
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

/// What [`Store::finish_run`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Finished {
    /// The outcome was recorded (false: the run had already ended, e.g.
    /// another daemon declared it interrupted).
    pub recorded: bool,
    /// The run was interrupted in a suite that re-queues: the new run.
    pub requeued: Option<i64>,
}

/// A new run for [`Store::insert_run`].
#[derive(Debug, Clone, Copy)]
pub struct NewRun<'a> {
    /// The validated request (defaults filled in).
    pub request: &'a RunRequest,
    /// The bench it must run on (`None`: any bench serving its profile).
    pub bench_id: Option<&'a str>,
    /// Its suite.
    pub suite_id: Option<i64>,
}

/// Where a run's files are and which bench holds them.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunFiles {
    /// The bench that ran it (`None` while queued for any bench).
    pub bench_id: Option<String>,
    /// Its samples CSV.
    pub samples: PathBuf,
    /// Its rerun recording.
    pub recording: PathBuf,
}

pub use crate::clock::{now_ms, now_rfc3339, rfc3339_of_ms};

/// Attempts of one suite entry at most (the first and two re-queues): a
/// run that keeps losing its bench ends the suite's entry as failed.
pub const MAX_ATTEMPTS: i64 = 3;

/// The notification channel of the lab queue (PostgreSQL).
pub const QUEUE_CHANNEL: &str = "ankle_runs";

/// The default `--db`: `<data-dir>/ankle.sqlite3`.
pub fn default_db_url(data_dir: &Path) -> Result<String, StoreError> {
    fs::create_dir_all(data_dir)?;
    let abs = fs::canonicalize(data_dir)?.join("ankle.sqlite3");
    let mut encoded = String::new();
    for c in abs.display().to_string().chars() {
        match c {
            '%' => encoded.push_str("%25"),
            '?' => encoded.push_str("%3F"),
            '#' => encoded.push_str("%23"),
            c => encoded.push(c),
        }
    }
    Ok(format!("sqlite://{encoded}"))
}

const RUN_COLUMNS: &str = "id, state, request, created_at, started_at, finished_at, metrics, \
     measurements, verdict, reason, bench_id, submitted_by, suite_id, events_folded";

impl Store {
    /// Open (or create) the store at `db_url` (see [`default_db_url`]) for
    /// the bench `bench_id` with its files under `data_dir`; bring the
    /// schema up to date and close what a previous daemon of this bench
    /// left open (see the module documentation).
    pub async fn open(db_url: &str, data_dir: &Path, bench_id: &str) -> Result<Self, StoreError> {
        let backend = Backend::of_url(db_url).ok_or_else(|| StoreError::BadUrl(db_url.into()))?;
        fs::create_dir_all(data_dir.join("runs"))?;
        let data_dir = fs::canonicalize(data_dir)?;
        sqlx::any::install_default_drivers();
        let pool = match backend {
            Backend::Sqlite => {
                let url = if db_url.contains('?') {
                    db_url.to_owned()
                } else {
                    format!("{db_url}?mode=rwc")
                };
                // One connection: calls are short and the file has one
                // writer (as the single guarded connection of before).
                AnyPoolOptions::new()
                    .max_connections(1)
                    .acquire_timeout(Duration::from_secs(30))
                    .after_connect(|conn, _| {
                        Box::pin(async move {
                            conn.execute("PRAGMA journal_mode = WAL").await?;
                            conn.execute("PRAGMA synchronous = NORMAL").await?;
                            Ok(())
                        })
                    })
                    .connect(&url)
                    .await?
            }
            Backend::Postgres => {
                AnyPoolOptions::new()
                    .max_connections(5)
                    .acquire_timeout(Duration::from_secs(10))
                    .connect(db_url)
                    .await?
            }
        };
        schema::migrator(backend).run(&pool).await?;
        let store = Self {
            pool,
            backend,
            url: db_url.to_owned(),
            data_dir,
            bench_id: bench_id.to_owned(),
        };
        store.interrupt_leftovers().await?;
        Ok(store)
    }

    /// A SQLite store in `data_dir` for bench `bench_id` (the default).
    pub async fn open_sqlite(data_dir: &Path, bench_id: &str) -> Result<Self, StoreError> {
        let url = default_db_url(data_dir)?;
        Self::open(&url, data_dir, bench_id).await
    }

    /// The engine.
    pub fn backend(&self) -> Backend {
        self.backend
    }

    /// Whether this is a lab's shared database (PostgreSQL): a run without
    /// a bench goes to the lab queue, queued runs outlive a daemon.
    pub fn is_lab(&self) -> bool {
        self.backend == Backend::Postgres
    }

    /// The database URL (for the PostgreSQL listener).
    pub(crate) fn url(&self) -> &str {
        &self.url
    }

    /// The pool (for the modules of the store).
    pub(crate) fn pool(&self) -> &AnyPool {
        &self.pool
    }

    /// This daemon's bench.
    pub fn bench_id(&self) -> &str {
        &self.bench_id
    }

    /// The data directory (absolute).
    pub fn data_dir(&self) -> &Path {
        &self.data_dir
    }

    /// Path of the samples CSV of run `id` made by this daemon: a zstd
    /// stream (`store::samples`; a run's recorded path may name an older,
    /// plain `.csv`, read the same way).
    pub fn samples_path(&self, id: i64) -> PathBuf {
        self.data_dir.join("runs").join(format!("{id}.csv.zst"))
    }

    /// Path of the rerun recording of run `id` made by this daemon (written
    /// by a recorder, if any): the `.rrd` as a zstd stream
    /// ([`ankle_rerun::recording_path`]).
    pub fn recording_path(&self, id: i64) -> PathBuf {
        ankle_rerun::recording_path(&self.data_dir, &id.to_string())
            .unwrap_or_else(|_| self.data_dir.join("runs").join(format!("{id}.rrd.zst")))
    }

    /// Record a new queued run; returns its id. The lab is not woken yet:
    /// the caller announces the run first, then calls [`Store::wake_lab`], so
    /// that nobody sees the run `running` before it was seen `queued`.
    pub async fn insert_run(&self, new: NewRun<'_>) -> Result<i64, StoreError> {
        let mut conn = self.pool.acquire().await?;
        insert_run_on(&mut conn, new).await
    }

    /// Wake the lab's daemons: new runs are queued (PostgreSQL `NOTIFY`;
    /// nothing with SQLite).
    pub async fn wake_lab(&self) -> Result<(), StoreError> {
        if self.is_lab() {
            self.notify_queue(&mut *self.pool.acquire().await?).await?;
        }
        Ok(())
    }

    /// Wake the lab's daemons (PostgreSQL; nothing with SQLite).
    pub(crate) async fn notify_queue(&self, conn: &mut AnyConnection) -> Result<(), StoreError> {
        if self.is_lab() {
            sqlx::query("SELECT pg_notify($1, '')")
                .bind(QUEUE_CHANNEL)
                .execute(&mut *conn)
                .await?;
        }
        Ok(())
    }

    /// Mark run `id` as running on this bench from `started_at`.
    pub async fn set_running(&self, id: i64, started_at: &str) -> Result<(), StoreError> {
        sqlx::query(
            "UPDATE runs SET state = $2, started_at = $3, bench_id = $4, samples_path = $5,
             recording_path = $6 WHERE id = $1",
        )
        .bind(id)
        .bind(RunState::Running.as_str())
        .bind(started_at)
        .bind(&self.bench_id)
        .bind(self.samples_path(id).display().to_string())
        .bind(self.recording_path(id).display().to_string())
        .execute(&self.pool)
        .await?;
        Ok(())
    }

    /// Store the final record of run `id`, unless it has already ended. An
    /// interrupted run of a suite that re-queues comes back as a new run
    /// (the same request, the entry's next attempt), in the same
    /// transaction.
    pub async fn finish_run(&self, id: i64, outcome: &RunOutcome) -> Result<Finished, StoreError> {
        let mut tx = self.pool.begin().await?;
        let updated = sqlx::query(
            "UPDATE runs SET state = $2, finished_at = $3, metrics = $4, measurements = $5,
             verdict = $6, reason = $7 WHERE id = $1 AND state IN ('queued', 'running')",
        )
        .bind(id)
        .bind(outcome.state.as_str())
        .bind(now_rfc3339())
        .bind(serde_json::to_string(&outcome.metrics)?)
        .bind(serde_json::to_string(&outcome.measurements)?)
        .bind(outcome.verdict.as_str())
        .bind(outcome.reason.clone())
        .execute(&mut *tx)
        .await?
        .rows_affected();
        if updated == 0 {
            tx.rollback().await?;
            return Ok(Finished {
                recorded: false,
                requeued: None,
            });
        }
        let requeued = if outcome.state == RunState::Interrupted {
            suites::requeue_on(&mut tx, id).await?
        } else {
            None
        };
        if requeued.is_some() {
            self.notify_queue(&mut tx).await?;
        }
        tx.commit().await?;
        Ok(Finished {
            recorded: true,
            requeued,
        })
    }

    /// Abort run `id` if it is still queued (nobody took it); whether it was.
    pub async fn abort_queued(&self, id: i64, outcome: &RunOutcome) -> Result<bool, StoreError> {
        let updated = sqlx::query(
            "UPDATE runs SET state = $2, finished_at = $3, metrics = $4, measurements = $5,
             verdict = $6, reason = $7 WHERE id = $1 AND state = 'queued'",
        )
        .bind(id)
        .bind(outcome.state.as_str())
        .bind(now_rfc3339())
        .bind(serde_json::to_string(&outcome.metrics)?)
        .bind(serde_json::to_string(&outcome.measurements)?)
        .bind(outcome.verdict.as_str())
        .bind(outcome.reason.clone())
        .execute(&self.pool)
        .await?
        .rows_affected();
        Ok(updated > 0)
    }

    /// Append an entry to run `id`'s event log.
    pub async fn append_event(&self, id: i64, event: &RunEvent) -> Result<(), StoreError> {
        self.append_events(id, std::slice::from_ref(event)).await
    }

    /// Append entries to run `id`'s event log, in one transaction.
    pub async fn append_events(&self, id: i64, events: &[RunEvent]) -> Result<(), StoreError> {
        let mut tx = self.pool.begin().await?;
        for event in events {
            append_event_on(&mut tx, id, event).await?;
        }
        tx.commit().await?;
        Ok(())
    }

    /// Record that `folded` events of run `id` were not stored (beyond its
    /// bound).
    pub async fn set_events_folded(&self, id: i64, folded: u64) -> Result<(), StoreError> {
        sqlx::query("UPDATE runs SET events_folded = $2 WHERE id = $1")
            .bind(id)
            .bind(clamp_i64(folded))
            .execute(&self.pool)
            .await?;
        Ok(())
    }

    /// A page of run `id`'s event log, oldest first (`page` from 1); `None`
    /// when the run does not exist.
    pub async fn list_events(
        &self,
        id: i64,
        page: u64,
        per_page: u64,
    ) -> Result<Option<RunEventPage>, StoreError> {
        let mut conn = self.pool.acquire().await?;
        let Some(row) = sqlx::query("SELECT events_folded FROM runs WHERE id = $1")
            .bind(id)
            .fetch_optional(&mut *conn)
            .await?
        else {
            return Ok(None);
        };
        let folded: i64 = row.try_get(0)?;
        let total: i64 = sqlx::query("SELECT COUNT(*) FROM run_events WHERE run_id = $1")
            .bind(id)
            .fetch_one(&mut *conn)
            .await?
            .try_get(0)?;
        let offset = page.saturating_sub(1).saturating_mul(per_page);
        let rows = sqlx::query(
            "SELECT at, bench_time_us, kind, text FROM run_events WHERE run_id = $1
             ORDER BY id LIMIT $2 OFFSET $3",
        )
        .bind(id)
        .bind(clamp_i64(per_page))
        .bind(clamp_i64(offset))
        .fetch_all(&mut *conn)
        .await?;
        Ok(Some(RunEventPage {
            events: rows.iter().map(event_of_row).collect::<Result<_, _>>()?,
            total: total.max(0) as u64,
            folded: folded.max(0) as u64,
            page,
            per_page,
        }))
    }

    /// Run `id`, if it exists.
    pub async fn get_run(&self, id: i64) -> Result<Option<Run>, StoreError> {
        let mut conn = self.pool.acquire().await?;
        let row = sqlx::query(&format!("SELECT {RUN_COLUMNS} FROM runs WHERE id = $1"))
            .bind(id)
            .fetch_optional(&mut *conn)
            .await?;
        match row {
            Some(row) => {
                let stored = StoredRun::from_row(&row)?;
                let events = event_summary_on(&mut conn, id, stored.events_folded).await?;
                drop(conn);
                let mut run = stored.into_run(events)?;
                run.pruned = self.pruned_files_of(id).await?;
                Ok(Some(run))
            }
            None => Ok(None),
        }
    }

    /// Where run `id`'s files are, if the run exists.
    pub async fn run_files(&self, id: i64) -> Result<Option<RunFiles>, StoreError> {
        let row =
            sqlx::query("SELECT bench_id, samples_path, recording_path FROM runs WHERE id = $1")
                .bind(id)
                .fetch_optional(&self.pool)
                .await?;
        Ok(row
            .map(|r| -> Result<RunFiles, sqlx::Error> {
                let samples: Option<String> = r.try_get(1)?;
                let recording: Option<String> = r.try_get(2)?;
                Ok(RunFiles {
                    bench_id: r.try_get(0)?,
                    samples: samples.map_or_else(|| self.samples_path(id), PathBuf::from),
                    recording: recording.map_or_else(|| self.recording_path(id), PathBuf::from),
                })
            })
            .transpose()?)
    }

    /// A page of runs, newest first (`page` from 1).
    pub async fn list_runs(&self, page: u64, per_page: u64) -> Result<RunPage, StoreError> {
        let mut conn = self.pool.acquire().await?;
        let total: i64 = sqlx::query("SELECT COUNT(*) FROM runs")
            .fetch_one(&mut *conn)
            .await?
            .try_get(0)?;
        let offset = page.saturating_sub(1).saturating_mul(per_page);
        let rows = sqlx::query(&format!(
            "SELECT {RUN_COLUMNS} FROM runs ORDER BY id DESC LIMIT $1 OFFSET $2"
        ))
        .bind(clamp_i64(per_page))
        .bind(clamp_i64(offset))
        .fetch_all(&mut *conn)
        .await?;
        let mut runs = Vec::with_capacity(rows.len());
        for row in rows {
            let stored = StoredRun::from_row(&row)?;
            let events = event_summary_on(&mut conn, stored.id, stored.events_folded).await?;
            runs.push(stored.into_run(events)?);
        }
        Ok(RunPage {
            runs,
            total: total.max(0) as u64,
            page,
            per_page,
        })
    }

    /// Retention: delete every finished run of this bench but the newest
    /// `keep` — its samples CSV and recording first, then its rows (run and
    /// event log) in one transaction; a run whose files cannot be removed
    /// keeps its rows. Queued and running runs are never deleted; with
    /// PostgreSQL only this bench's runs (whose files it holds). Returns
    /// the ids deleted.
    pub async fn prune_finished(&self, keep: u64) -> Result<Vec<i64>, StoreError> {
        let ids: Vec<i64> = sqlx::query(
            "SELECT id FROM runs WHERE state NOT IN ($1, $2) AND (bench_id = $3 OR $4 = 0)
             ORDER BY id DESC LIMIT $5 OFFSET $6",
        )
        .bind(RunState::Queued.as_str())
        .bind(RunState::Running.as_str())
        .bind(&self.bench_id)
        .bind(i64::from(self.is_lab()))
        .bind(i64::MAX)
        .bind(clamp_i64(keep))
        .fetch_all(&self.pool)
        .await?
        .iter()
        .map(|r| r.try_get(0))
        .collect::<Result<_, _>>()?;
        let mut deleted = Vec::with_capacity(ids.len());
        for id in ids {
            let Some(files) = self.run_files(id).await? else {
                continue;
            };
            let twin_csv = self.twin_csv_path(id);
            let removed = [&files.samples, &files.recording, &twin_csv]
                .iter()
                .try_for_each(|f| match fs::remove_file(f) {
                    Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(e),
                    _ => Ok(()),
                });
            if let Err(e) = removed {
                tracing::warn!(run = id, error = %e, "retention: cannot remove the run's files; its record stays");
                continue;
            }
            let mut tx = self.pool.begin().await?;
            sqlx::query("DELETE FROM run_events WHERE run_id = $1")
                .bind(id)
                .execute(&mut *tx)
                .await?;
            twin::delete_on(&mut tx, id).await?;
            sqlx::query("DELETE FROM runs WHERE id = $1")
                .bind(id)
                .execute(&mut *tx)
                .await?;
            tx.commit().await?;
            deleted.push(id);
        }
        Ok(deleted)
    }

    /// The queued runs a stop of this daemon interrupts: with SQLite every
    /// queued run but those of suites that re-queue (they wait for the
    /// bench to come back); with PostgreSQL none (the lab's queue keeps them).
    pub async fn queued_interrupted_by_stop(&self) -> Result<Vec<i64>, StoreError> {
        if self.is_lab() {
            return Ok(Vec::new());
        }
        let rows = sqlx::query(
            "SELECT id FROM runs WHERE state = 'queued' AND (suite_id IS NULL OR suite_id NOT IN
             (SELECT id FROM suites WHERE on_interrupt = 'requeue')) ORDER BY id",
        )
        .fetch_all(&self.pool)
        .await?;
        Ok(rows
            .iter()
            .map(|r| r.try_get(0))
            .collect::<Result<_, _>>()?)
    }

    async fn interrupt_leftovers(&self) -> Result<(), StoreError> {
        let mut ids: Vec<(i64, String)> = sqlx::query(
            "SELECT id, state FROM runs WHERE state = 'running' AND (bench_id = $1 OR $2 = 0)
             ORDER BY id",
        )
        .bind(&self.bench_id)
        .bind(i64::from(self.is_lab()))
        .fetch_all(&self.pool)
        .await?
        .iter()
        .map(|r| Ok((r.try_get(0)?, r.try_get(1)?)))
        .collect::<Result<_, sqlx::Error>>()?;
        for id in self.queued_interrupted_by_stop().await? {
            ids.push((id, "queued".into()));
        }
        for (id, state) in ids {
            let reason = if state == "running" {
                "interrupted: the daemon stopped during the run"
            } else {
                "interrupted: the daemon stopped before the run started"
            };
            self.interrupt(
                id,
                reason,
                &format!("was {state}; marked interrupted at daemon start"),
            )
            .await?;
        }
        Ok(())
    }

    /// End run `id` `interrupted` with `reason`, with the metrics of the
    /// samples it left (when its file is reachable), and log `event`.
    pub async fn interrupt(
        &self,
        id: i64,
        reason: &str,
        event: &str,
    ) -> Result<Finished, StoreError> {
        let samples = self
            .run_files(id)
            .await?
            .map_or_else(|| self.samples_path(id), |f| f.samples);
        truncate_partial_row_if_mine(self, &samples)?;
        let metrics = metrics_from_samples_at(&samples)?;
        let outcome = RunOutcome {
            state: RunState::Interrupted,
            metrics,
            measurements: Vec::new(),
            verdict: Verdict::Fail,
            reason: Some(reason.into()),
        };
        let finished = self.finish_run(id, &outcome).await?;
        if finished.recorded {
            self.append_event(
                id,
                &RunEvent {
                    at: now_rfc3339(),
                    bench_time_us: None,
                    kind: RunEventKind::Run,
                    text: event.to_owned(),
                },
            )
            .await?;
        }
        Ok(finished)
    }

    /// Recompute a run's metrics from its samples file (for interrupted runs).
    pub fn metrics_from_samples(&self, id: i64) -> Result<RunMetricsView, StoreError> {
        metrics_from_samples_at(&self.samples_path(id))
    }
}

/// Only this daemon cuts its own files (a crash leaves half a row).
fn truncate_partial_row_if_mine(store: &Store, path: &Path) -> Result<(), StoreError> {
    if path.starts_with(store.data_dir()) {
        samples::truncate_partial_row(path)?;
    }
    Ok(())
}

/// The metrics of the samples file at `path` (none when it is missing).
pub fn metrics_from_samples_at(path: &Path) -> Result<RunMetricsView, StoreError> {
    let mut acc = MetricsAccumulator::default();
    if path.exists() {
        let mut reader =
            ankle_analysis::samples_csv::reader(ankle_analysis::samples_file::open(path)?);
        for row in reader.deserialize::<ankle_analysis::SampleRow>() {
            match row {
                Ok(row) => acc.push_row(&row),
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

/// Insert a queued run on `conn`; its id.
pub(crate) async fn insert_run_on(
    conn: &mut AnyConnection,
    new: NewRun<'_>,
) -> Result<i64, StoreError> {
    let submitted_by = new.request.submitted_by.as_deref().unwrap_or("anonymous");
    let id: i64 = sqlx::query(
        "INSERT INTO runs (state, request, created_at, bench_id, profile, submitted_by, suite_id)
         VALUES ($1, $2, $3, $4, $5, $6, $7) RETURNING id",
    )
    .bind(RunState::Queued.as_str())
    .bind(serde_json::to_string(new.request)?)
    .bind(now_rfc3339())
    .bind(new.bench_id.map(str::to_owned))
    .bind(&new.request.profile)
    .bind(submitted_by)
    .bind(new.suite_id)
    .fetch_one(&mut *conn)
    .await?
    .try_get(0)?;
    Ok(id)
}

pub(crate) async fn append_event_on(
    conn: &mut AnyConnection,
    id: i64,
    event: &RunEvent,
) -> Result<(), StoreError> {
    sqlx::query(
        "INSERT INTO run_events (run_id, at, bench_time_us, kind, text) VALUES ($1, $2, $3, $4, $5)",
    )
    .bind(id)
    .bind(&event.at)
    .bind(event.bench_time_us.map(clamp_i64))
    .bind(event.kind.as_str())
    .bind(&event.text)
    .execute(&mut *conn)
    .await?;
    Ok(())
}

fn event_of_row(r: &AnyRow) -> Result<RunEvent, StoreError> {
    Ok(RunEvent {
        at: r.try_get(0)?,
        bench_time_us: r.try_get::<Option<i64>, _>(1)?.map(|t| t.max(0) as u64),
        kind: event_kind(&r.try_get::<String, _>(2)?)?,
        text: r.try_get(3)?,
    })
}

/// A stored event kind, checked.
fn event_kind(name: &str) -> Result<RunEventKind, StoreError> {
    RunEventKind::parse(name).ok_or_else(|| StoreError::Corrupt(format!("event kind {name:?}")))
}

/// The summary of run `id`'s event log: counts per kind and the latest
/// [`SUMMARY_LATEST_EVENTS`].
async fn event_summary_on(
    conn: &mut AnyConnection,
    id: i64,
    folded: i64,
) -> Result<RunEventSummary, StoreError> {
    let rows = sqlx::query(
        "SELECT kind, COUNT(*) FROM run_events WHERE run_id = $1 GROUP BY kind ORDER BY kind",
    )
    .bind(id)
    .fetch_all(&mut *conn)
    .await?;
    let mut by_kind = BTreeMap::new();
    for r in &rows {
        let n: i64 = r.try_get(1)?;
        by_kind.insert(event_kind(&r.try_get::<String, _>(0)?)?, n.max(0) as u64);
    }
    let rows = sqlx::query(
        "SELECT at, bench_time_us, kind, text FROM run_events WHERE run_id = $1
         ORDER BY id DESC LIMIT $2",
    )
    .bind(id)
    .bind(clamp_i64(SUMMARY_LATEST_EVENTS))
    .fetch_all(&mut *conn)
    .await?;
    let mut latest: Vec<RunEvent> = rows.iter().map(event_of_row).collect::<Result<_, _>>()?;
    latest.reverse();
    Ok(RunEventSummary {
        total: by_kind.values().sum(),
        folded: folded.max(0) as u64,
        by_kind,
        latest,
    })
}

pub(crate) fn clamp_i64(v: u64) -> i64 {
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
    bench_id: Option<String>,
    submitted_by: String,
    suite_id: Option<i64>,
    events_folded: i64,
}

impl StoredRun {
    fn from_row(r: &AnyRow) -> Result<Self, sqlx::Error> {
        Ok(Self {
            id: r.try_get(0)?,
            state: r.try_get(1)?,
            request: r.try_get(2)?,
            created_at: r.try_get(3)?,
            started_at: r.try_get(4)?,
            finished_at: r.try_get(5)?,
            metrics: r.try_get(6)?,
            measurements: r.try_get(7)?,
            verdict: r.try_get(8)?,
            reason: r.try_get(9)?,
            bench_id: r.try_get(10)?,
            submitted_by: r.try_get(11)?,
            suite_id: r.try_get(12)?,
            events_folded: r.try_get(13)?,
        })
    }

    fn into_run(self, event_summary: RunEventSummary) -> Result<Run, StoreError> {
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
            bench_id: self.bench_id,
            submitted_by: self.submitted_by,
            suite_id: self.suite_id,
            event_summary,
            twin: None,
            pruned: Vec::new(),
        })
    }
}
