//! Suites: a named list of runs submitted together, each entry pointing at
//! its current run and counting its attempts. With `on_interrupt =
//! requeue` an entry whose run ends `interrupted` (its daemon died or
//! stopped) gets a new run with the same request — in the transaction that
//! records the interruption, so exactly one new attempt is made however
//! many daemons notice — up to [`super::MAX_ATTEMPTS`].

use serde::{Deserialize, Serialize};
use sqlx::any::AnyRow;
use sqlx::{AnyConnection, Row};
use utoipa::ToSchema;

use super::{
    MAX_ATTEMPTS, NewRun, Store, StoreError, append_event_on, clamp_i64, insert_run_on, now_rfc3339,
};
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
    /// When it was submitted, RFC 3339.
    pub created_at: String,
    /// Its entries in order.
    pub entries: Vec<StoredEntry>,
}

/// A page of suites, newest first (`GET /suites`).
#[derive(Debug, Clone, PartialEq)]
pub struct StoredSuitePage {
    /// The suites of this page, each with its entries (no RMSE: the list
    /// does not show it).
    pub suites: Vec<StoredSuite>,
    /// Suites in the store.
    pub total: u64,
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
        let Some(suite) =
            sqlx::query("SELECT id, name, on_interrupt, created_at FROM suites WHERE id = $1")
                .bind(id)
                .fetch_optional(self.pool())
                .await?
        else {
            return Ok(None);
        };
        let rows = sqlx::query(&format!(
            "SELECT {ENTRY_COLUMNS}, r.metrics {ENTRY_FROM} WHERE sr.suite_id = $1 ORDER BY sr.position"
        ))
        .bind(id)
        .fetch_all(self.pool())
        .await?;
        let mut entries = Vec::with_capacity(rows.len());
        for r in rows {
            let metrics: Option<String> = r.try_get(7)?;
            let mut entry = entry_of_row(&r)?;
            entry.rmse_deg = metrics
                .as_deref()
                .and_then(|m| serde_json::from_str::<RunMetricsView>(m).ok())
                .and_then(|m| m.analysis.rmse_deg)
                .filter(|v| v.is_finite());
            entries.push(entry);
        }
        let mut suite = suite_of_row(&suite)?;
        suite.entries = entries;
        Ok(Some(suite))
    }

    /// Page `page` (from 1) of the suites, newest first, each with its
    /// entries' current runs (state, verdict, attempt; no metrics): two
    /// queries and the count, whatever the page size.
    pub async fn list_suites(
        &self,
        page: u64,
        per_page: u64,
    ) -> Result<StoredSuitePage, StoreError> {
        let mut conn = self.pool().acquire().await?;
        let total: i64 = sqlx::query("SELECT COUNT(*) FROM suites")
            .fetch_one(&mut *conn)
            .await?
            .try_get(0)?;
        let offset = page.saturating_sub(1).saturating_mul(per_page);
        let rows = sqlx::query(
            "SELECT id, name, on_interrupt, created_at FROM suites ORDER BY id DESC LIMIT $1 OFFSET $2",
        )
        .bind(clamp_i64(per_page))
        .bind(clamp_i64(offset))
        .fetch_all(&mut *conn)
        .await?;
        let mut suites = rows
            .iter()
            .map(suite_of_row)
            .collect::<Result<Vec<_>, _>>()?;
        if !suites.is_empty() {
            let marks: Vec<String> = (1..=suites.len()).map(|i| format!("${i}")).collect();
            let sql = format!(
                "SELECT {ENTRY_COLUMNS}, sr.suite_id {ENTRY_FROM} WHERE sr.suite_id IN ({})
                 ORDER BY sr.suite_id, sr.position",
                marks.join(", ")
            );
            let mut q = sqlx::query(&sql);
            for s in &suites {
                q = q.bind(s.id);
            }
            for r in q.fetch_all(&mut *conn).await? {
                let suite_id: i64 = r.try_get(7)?;
                if let Some(s) = suites.iter_mut().find(|s| s.id == suite_id) {
                    s.entries.push(entry_of_row(&r)?);
                }
            }
        }
        Ok(StoredSuitePage {
            suites,
            total: total.max(0) as u64,
        })
    }
}

/// The columns of an entry and its current run ([`entry_of_row`]; the
/// queries add one more, at index 7).
const ENTRY_COLUMNS: &str =
    "sr.name, sr.run_id, sr.attempt, r.bench_id, r.state, r.verdict, r.reason";
/// Entries with their current runs (a run retention deleted reads as NULLs).
const ENTRY_FROM: &str = "FROM suite_runs sr LEFT JOIN runs r ON r.id = sr.run_id";

fn entry_of_row(r: &AnyRow) -> Result<StoredEntry, StoreError> {
    Ok(StoredEntry {
        name: r.try_get(0)?,
        run_id: r.try_get(1)?,
        attempt: r.try_get(2)?,
        bench_id: r.try_get(3)?,
        state: checked(r.try_get(4)?, RunState::parse, "run state")?,
        verdict: checked(r.try_get(5)?, Verdict::parse, "verdict")?,
        reason: r.try_get(6)?,
        rmse_deg: None,
    })
}

/// A suite row (`id, name, on_interrupt, created_at`), no entries yet.
fn suite_of_row(r: &AnyRow) -> Result<StoredSuite, StoreError> {
    Ok(StoredSuite {
        id: r.try_get(0)?,
        name: r.try_get(1)?,
        on_interrupt: checked(Some(r.try_get(2)?), OnInterrupt::parse, "on_interrupt")?
            .unwrap_or(OnInterrupt::Report),
        created_at: r.try_get(3)?,
        entries: Vec::new(),
    })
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::TrajectoryRequest;
    use crate::store::testdb::test_dbs;

    fn request() -> RunRequest {
        RunRequest {
            profile: "multi-pma-4".into(),
            trajectory: TrajectoryRequest::Sine {
                amplitude_deg: 20.0,
                omega_rad_s: 1.0,
                offset_deg: 0.0,
                duration_s: 2.0,
            },
            load_kg: None,
            seed: None,
            gains: None,
            controller: None,
            limits: Default::default(),
            faults: Vec::new(),
            bench: None,
            submitted_by: None,
        }
    }

    #[tokio::test]
    async fn suites_are_listed_newest_first_in_pages_with_their_entries() -> anyhow::Result<()> {
        for db in test_dbs().await {
            let dir = tempfile::tempdir()?;
            let store = Store::open(&db.url, dir.path(), "rig-1").await?;
            let req = request();
            let entry = |name| NewEntry {
                name,
                request: &req,
                bench_id: None,
            };
            let mut ids = Vec::new();
            for (i, name) in ["a", "b", "c"].into_iter().enumerate() {
                let entries: Vec<NewEntry<'_>> =
                    ["e1", "e2", "e3"][..=i].iter().map(|n| entry(*n)).collect();
                ids.push(
                    store
                        .create_suite(name, OnInterrupt::Report, &entries)
                        .await?
                        .0,
                );
            }
            let first = store.list_suites(1, 2).await?;
            assert_eq!(first.total, 3, "{}", db.backend.name());
            let got: Vec<(i64, &str, usize)> = first
                .suites
                .iter()
                .map(|s| (s.id, s.name.as_str(), s.entries.len()))
                .collect();
            assert_eq!(got, vec![(ids[2], "c", 3), (ids[1], "b", 2)]);
            let names: Vec<&str> = first.suites[0]
                .entries
                .iter()
                .map(|e| e.name.as_str())
                .collect();
            assert_eq!(names, ["e1", "e2", "e3"], "entries in their order");
            assert!(
                first.suites[0]
                    .entries
                    .iter()
                    .all(|e| e.state == Some(RunState::Queued))
            );
            assert!(!first.suites[0].created_at.is_empty());
            let second = store.list_suites(2, 2).await?;
            assert_eq!((second.total, second.suites.len()), (3, 1));
            assert_eq!(
                (second.suites[0].id, second.suites[0].entries.len()),
                (ids[0], 1)
            );
            let beyond = store.list_suites(3, 2).await?;
            assert!(beyond.suites.is_empty());
            // The one-suite view agrees with the list.
            let one = store.get_suite(ids[1]).await?.expect("suite");
            assert_eq!(one.entries.len(), 2);
            assert_eq!(one.created_at, first.suites[1].created_at);
        }
        Ok(())
    }
}
