//! Suites: a named list of runs submitted together, each entry pointing at
//! its current run and counting its attempts. With `on_interrupt =
//! requeue` an entry whose run ends `interrupted` (its daemon died or
//! stopped) gets a new run with the same request — in the transaction that
//! records the interruption, so exactly one new attempt is made however
//! many daemons notice — up to [`super::MAX_ATTEMPTS`].

use serde::{Deserialize, Serialize};
use sqlx::{AnyConnection, Row};
use utoipa::ToSchema;

use super::{MAX_ATTEMPTS, NewRun, Store, StoreError, append_event_on, insert_run_on, now_rfc3339};
use crate::record::{RunEvent, RunMetricsView, RunRequest, RunState, Verdict};

/// What a suite does with a run that ends `interrupted`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum OnInterrupt {
    /// Queue the same request again as a new run (the entry's next attempt).
    Requeue,
    /// Report it: the entry counts as failed.
    Report,
}

impl OnInterrupt {
    /// Name as stored.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Requeue => "requeue",
            Self::Report => "report",
        }
    }

    /// Parse a stored name.
    pub fn parse(name: &str) -> Option<Self> {
        [Self::Requeue, Self::Report]
            .into_iter()
            .find(|p| p.as_str() == name)
    }
}

/// One entry of a suite as stored, with its current run.
#[derive(Debug, Clone, PartialEq)]
pub struct StoredEntry {
    /// Entry name.
    pub name: String,
    /// Its current run.
    pub run_id: i64,
    /// Attempt of that run, from 1.
    pub attempt: i64,
    /// The run's bench.
    pub bench_id: Option<String>,
    /// The run's state (`None`: the run was deleted by retention).
    pub state: Option<RunState>,
    /// The run's verdict.
    pub verdict: Option<Verdict>,
    /// The run's reason.
    pub reason: Option<String>,
    /// The run's RMSE, degrees.
    pub rmse_deg: Option<f64>,
}

/// A suite as stored.
#[derive(Debug, Clone, PartialEq)]
pub struct StoredSuite {
    /// Suite id.
    pub id: i64,
    /// Name.
    pub name: String,
    /// Interruption policy.
    pub on_interrupt: OnInterrupt,
    /// Its entries in order.
    pub entries: Vec<StoredEntry>,
}

/// One entry to create: its name, its validated request and its bench.
#[derive(Debug, Clone, Copy)]
pub struct NewEntry<'a> {
    /// Entry name.
    pub name: &'a str,
    /// The validated request.
    pub request: &'a RunRequest,
    /// The bench it must run on.
    pub bench_id: Option<&'a str>,
}

impl Store {
    /// Create a suite and queue its runs, in one transaction; the run ids
    /// in entry order.
    pub async fn create_suite(
        &self,
        name: &str,
        on_interrupt: OnInterrupt,
        entries: &[NewEntry<'_>],
    ) -> Result<(i64, Vec<i64>), StoreError> {
        let mut tx = self.pool().begin().await?;
        let suite_id: i64 = sqlx::query(
            "INSERT INTO suites (name, on_interrupt, created_at) VALUES ($1, $2, $3) RETURNING id",
        )
        .bind(name)
        .bind(on_interrupt.as_str())
        .bind(now_rfc3339())
        .fetch_one(&mut *tx)
        .await?
        .try_get(0)?;
        let mut ids = Vec::with_capacity(entries.len());
        for (position, e) in entries.iter().enumerate() {
            let run_id = insert_run_on(
                &mut tx,
                NewRun {
                    request: e.request,
                    bench_id: e.bench_id,
                    suite_id: Some(suite_id),
                },
            )
            .await?;
            sqlx::query(
                "INSERT INTO suite_runs (suite_id, position, name, run_id, attempt)
                 VALUES ($1, $2, $3, $4, 1)",
            )
            .bind(suite_id)
            .bind(position as i64)
            .bind(e.name)
            .bind(run_id)
            .execute(&mut *tx)
            .await?;
            ids.push(run_id);
        }
        // The lab is woken by the caller once the runs are announced
        // (`Store::wake_lab`).
        tx.commit().await?;
        Ok((suite_id, ids))
    }

    /// Suite `id` with its entries and their current runs.
    pub async fn get_suite(&self, id: i64) -> Result<Option<StoredSuite>, StoreError> {
        let Some(suite) = sqlx::query("SELECT id, name, on_interrupt FROM suites WHERE id = $1")
            .bind(id)
            .fetch_optional(self.pool())
            .await?
        else {
            return Ok(None);
        };
        let rows = sqlx::query(
            "SELECT sr.name, sr.run_id, sr.attempt, r.bench_id, r.state, r.verdict, r.reason,
             r.metrics FROM suite_runs sr LEFT JOIN runs r ON r.id = sr.run_id
             WHERE sr.suite_id = $1 ORDER BY sr.position",
        )
        .bind(id)
        .fetch_all(self.pool())
        .await?;
        let mut entries = Vec::with_capacity(rows.len());
        for r in rows {
            let metrics: Option<String> = r.try_get(7)?;
            let rmse_deg = metrics
                .as_deref()
                .and_then(|m| serde_json::from_str::<RunMetricsView>(m).ok())
                .and_then(|m| m.analysis.rmse_deg)
                .filter(|v| v.is_finite());
            entries.push(StoredEntry {
                name: r.try_get(0)?,
                run_id: r.try_get(1)?,
                attempt: r.try_get(2)?,
                bench_id: r.try_get(3)?,
                state: checked(r.try_get(4)?, RunState::parse, "run state")?,
                verdict: checked(r.try_get(5)?, Verdict::parse, "verdict")?,
                reason: r.try_get(6)?,
                rmse_deg,
            });
        }
        Ok(Some(StoredSuite {
            id: suite.try_get(0)?,
            name: suite.try_get(1)?,
            on_interrupt: checked(Some(suite.try_get(2)?), OnInterrupt::parse, "on_interrupt")?
                .unwrap_or(OnInterrupt::Report),
            entries,
        }))
    }
}

/// A stored name read back as its type; a name the daemon never writes is
/// a corrupt record.
fn checked<T>(
    stored: Option<String>,
    parse: fn(&str) -> Option<T>,
    what: &str,
) -> Result<Option<T>, StoreError> {
    stored
        .map(|name| parse(&name).ok_or_else(|| StoreError::Corrupt(format!("{what} {name:?}"))))
        .transpose()
}

/// If run `id` (just recorded `interrupted`) is the current run of an
/// entry of a suite that re-queues and has attempts left: queue its request
/// again as a new run, point the entry at it, log it in both runs. The new
/// run's id.
pub(super) async fn requeue_on(
    conn: &mut AnyConnection,
    id: i64,
) -> Result<Option<i64>, StoreError> {
    let Some(row) = sqlx::query(
        "SELECT sr.id, sr.attempt, r.request, r.suite_id FROM suite_runs sr
         JOIN suites s ON s.id = sr.suite_id JOIN runs r ON r.id = sr.run_id
         WHERE sr.run_id = $1 AND s.on_interrupt = 'requeue'",
    )
    .bind(id)
    .fetch_optional(&mut *conn)
    .await?
    else {
        return Ok(None);
    };
    let entry: i64 = row.try_get(0)?;
    let attempt: i64 = row.try_get(1)?;
    if attempt >= MAX_ATTEMPTS {
        return Ok(None);
    }
    let request: RunRequest = serde_json::from_str(&row.try_get::<String, _>(2)?)?;
    let suite_id: Option<i64> = row.try_get(3)?;
    let new_id = insert_run_on(
        conn,
        NewRun {
            request: &request,
            bench_id: request.bench.as_deref(),
            suite_id,
        },
    )
    .await?;
    sqlx::query("UPDATE suite_runs SET run_id = $2, attempt = $3 WHERE id = $1")
        .bind(entry)
        .bind(new_id)
        .bind(attempt + 1)
        .execute(&mut *conn)
        .await?;
    let note = |text: String| RunEvent {
        at: now_rfc3339(),
        bench_time_us: None,
        kind: crate::record::RunEventKind::Run,
        text,
    };
    append_event_on(
        conn,
        id,
        &note(format!(
            "re-queued by its suite as run {new_id} (attempt {})",
            attempt + 1
        )),
    )
    .await?;
    append_event_on(
        conn,
        new_id,
        &note(format!(
            "attempt {} of its suite entry: run {id} was interrupted",
            attempt + 1
        )),
    )
    .await?;
    Ok(Some(new_id))
}
