//! `GET /runs` with filters: the runs of one bench, profile, state or
//! verdict, newest first, paged in the database (the console's history).
//!
//! A page costs five queries whatever its size and depth, each answered
//! from an index (migration 0006: `runs_page` on `id` and the filtered
//! columns, `runs_state_page` on `state`, `id` and the others), never by
//! reading the wide run rows (request, metrics, measurements: ~2 KB each)
//! of the runs it skips:
//!
//! 1. the count of the runs selected (an index-only count);
//! 2. the ids of the page (`ORDER BY id DESC LIMIT … OFFSET …` over an
//!    index);
//! 3. those runs' rows, by id;
//! 4. and 5. their event summaries, all runs at once: counts per kind, and
//!    the latest events of each (a window function, SQLite ≥ 3.25 and
//!    PostgreSQL), instead of two queries per run.
//!
//! `benches/runs_history.rs` prints what each step costs with 10 000 runs.

use std::collections::{BTreeMap, HashMap};
use std::time::{Duration, Instant};

use sqlx::{AnyConnection, Row};

use sqlx::any::AnyRow;

use super::{RUN_COLUMNS, Store, StoreError, StoredRun, clamp_i64, event_kind};
use crate::record::{RunEvent, RunEventSummary, RunPage, RunState, SUMMARY_LATEST_EVENTS, Verdict};

/// Which runs a page lists (`None`: any).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RunFilter {
    /// The bench that runs or ran it.
    pub bench: Option<String>,
    /// Its profile.
    pub profile: Option<String>,
    /// Its state.
    pub state: Option<RunState>,
    /// Its verdict.
    pub verdict: Option<Verdict>,
}

impl RunFilter {
    /// The filter's conditions as a `WHERE` clause (empty without any) and
    /// their parameters, `$1`, `$2`, … in order. Only the conditions given
    /// are in the text, so the database can answer from its indexes.
    fn clause(&self) -> (String, Vec<String>) {
        let mut conditions = Vec::new();
        let mut params = Vec::new();
        let columns = [
            ("bench_id", self.bench.clone()),
            ("profile", self.profile.clone()),
            ("state", self.state.map(|s| s.as_str().to_owned())),
            ("verdict", self.verdict.map(|v| v.as_str().to_owned())),
        ];
        for (column, value) in columns {
            if let Some(value) = value {
                params.push(value);
                conditions.push(format!("{column} = ${}", params.len()));
            }
        }
        let clause = if conditions.is_empty() {
            String::new()
        } else {
            format!("WHERE {}", conditions.join(" AND "))
        };
        (clause, params)
    }
}

/// Where the time of one [`Store::list_runs_timed`] went.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ListTimings {
    /// Waiting for a connection of the pool.
    pub acquire: Duration,
    /// The count of the runs selected.
    pub count: Duration,
    /// The ids of the page.
    pub ids: Duration,
    /// The runs' rows, decoded.
    pub rows: Duration,
    /// Their event summaries.
    pub events: Duration,
}

/// `$start, $start+1, …` for `n` parameters.
fn marks(start: usize, n: usize) -> String {
    (start..start + n)
        .map(|i| format!("${i}"))
        .collect::<Vec<_>>()
        .join(", ")
}

impl Store {
    /// Page `page` (from 1) of the runs `filter` selects, newest first.
    pub async fn list_runs_filtered(
        &self,
        filter: &RunFilter,
        page: u64,
        per_page: u64,
    ) -> Result<RunPage, StoreError> {
        Ok(self.list_runs_timed(filter, page, per_page).await?.0)
    }

    /// [`Store::list_runs_filtered`], with the time each step took.
    pub async fn list_runs_timed(
        &self,
        filter: &RunFilter,
        page: u64,
        per_page: u64,
    ) -> Result<(RunPage, ListTimings), StoreError> {
        let mut timings = ListTimings::default();
        let mut t = Instant::now();
        let mut lap = |slot: &mut Duration| {
            let now = Instant::now();
            *slot = now - t;
            t = now;
        };
        let (clause, params) = filter.clause();
        let mut conn = self.pool.acquire().await?;
        lap(&mut timings.acquire);

        let count = format!("SELECT COUNT(*) FROM runs {clause}");
        let mut q = sqlx::query(&count);
        for p in &params {
            q = q.bind(p.clone());
        }
        let total: i64 = q.fetch_one(&mut *conn).await?.try_get(0)?;
        lap(&mut timings.count);

        let offset = page.saturating_sub(1).saturating_mul(per_page);
        let n = params.len();
        let select = format!(
            "SELECT id FROM runs {clause} ORDER BY id DESC LIMIT ${} OFFSET ${}",
            n + 1,
            n + 2
        );
        let mut q = sqlx::query(&select);
        for p in &params {
            q = q.bind(p.clone());
        }
        let ids: Vec<i64> = q
            .bind(clamp_i64(per_page))
            .bind(clamp_i64(offset))
            .fetch_all(&mut *conn)
            .await?
            .iter()
            .map(|r| r.try_get(0))
            .collect::<Result<_, _>>()?;
        lap(&mut timings.ids);

        let mut stored = Vec::with_capacity(ids.len());
        if !ids.is_empty() {
            let sql = format!(
                "SELECT {RUN_COLUMNS} FROM runs WHERE id IN ({})",
                marks(1, ids.len())
            );
            let mut q = sqlx::query(&sql);
            for id in &ids {
                q = q.bind(*id);
            }
            for row in q.fetch_all(&mut *conn).await? {
                stored.push(StoredRun::from_row(&row)?);
            }
            stored.sort_by_key(|s| std::cmp::Reverse(s.id));
        }
        lap(&mut timings.rows);

        let mut summaries = event_summaries_on(&mut conn, &ids).await?;
        let mut runs = Vec::with_capacity(stored.len());
        for s in stored {
            let mut summary = summaries.remove(&s.id).unwrap_or_default();
            summary.folded = s.events_folded.max(0) as u64;
            runs.push(s.into_run(summary)?);
        }
        lap(&mut timings.events);
        Ok((
            RunPage {
                runs,
                total: total.max(0) as u64,
                page,
                per_page,
            },
            timings,
        ))
    }
}

/// An event of the `latest` query (`run_id, at, bench_time_us, kind, text`).
fn event_of(r: &AnyRow) -> Result<RunEvent, StoreError> {
    Ok(RunEvent {
        at: r.try_get(1)?,
        bench_time_us: r.try_get::<Option<i64>, _>(2)?.map(|t| t.max(0) as u64),
        kind: event_kind(&r.try_get::<String, _>(3)?)?,
        text: r.try_get(4)?,
    })
}

/// The event summaries of the runs `ids` (without `folded`, which is the
/// run row's): two queries for all of them.
async fn event_summaries_on(
    conn: &mut AnyConnection,
    ids: &[i64],
) -> Result<HashMap<i64, RunEventSummary>, StoreError> {
    let mut out: HashMap<i64, RunEventSummary> = HashMap::with_capacity(ids.len());
    if ids.is_empty() {
        return Ok(out);
    }
    let counts = format!(
        "SELECT run_id, kind, COUNT(*) FROM run_events WHERE run_id IN ({})
         GROUP BY run_id, kind",
        marks(1, ids.len())
    );
    let mut q = sqlx::query(&counts);
    for id in ids {
        q = q.bind(*id);
    }
    for r in q.fetch_all(&mut *conn).await? {
        let run: i64 = r.try_get(0)?;
        let n: i64 = r.try_get(2)?;
        let summary = out.entry(run).or_default();
        summary
            .by_kind
            .insert(event_kind(&r.try_get::<String, _>(1)?)?, n.max(0) as u64);
    }
    for summary in out.values_mut() {
        summary.total = summary.by_kind.values().sum();
    }
    let latest = format!(
        "SELECT run_id, at, bench_time_us, kind, text FROM (
           SELECT run_id, id, at, bench_time_us, kind, text,
                  ROW_NUMBER() OVER (PARTITION BY run_id ORDER BY id DESC) AS n
           FROM run_events WHERE run_id IN ({})) e
         WHERE n <= ${} ORDER BY run_id, id",
        marks(1, ids.len()),
        ids.len() + 1
    );
    let mut q = sqlx::query(&latest);
    for id in ids {
        q = q.bind(*id);
    }
    let mut latest: BTreeMap<i64, Vec<RunEvent>> = BTreeMap::new();
    for r in q
        .bind(clamp_i64(SUMMARY_LATEST_EVENTS))
        .fetch_all(&mut *conn)
        .await?
    {
        let run: i64 = r.try_get(0)?;
        latest.entry(run).or_default().push(event_of(&r)?);
    }
    for (run, events) in latest {
        out.entry(run).or_default().latest = events;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::{RunEventKind, RunRequest, TrajectoryRequest};
    use crate::store::testdb::test_dbs;
    use crate::store::{NewRun, RunOutcome};

    fn request(profile: &str, bench: Option<&str>) -> RunRequest {
        RunRequest {
            profile: profile.into(),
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
            bench: bench.map(Into::into),
            submitted_by: None,
        }
    }

    async fn select(store: &Store, f: RunFilter) -> anyhow::Result<(u64, Vec<i64>)> {
        let page = store.list_runs_filtered(&f, 1, 10).await?;
        Ok((page.total, page.runs.iter().map(|r| r.id).collect()))
    }

    #[tokio::test]
    async fn each_filter_selects_its_runs_and_total_counts_them() -> anyhow::Result<()> {
        for db in test_dbs().await {
            let dir = tempfile::tempdir()?;
            let store = Store::open(&db.url, dir.path(), "rig-1").await?;
            let mut ids = Vec::new();
            for (profile, bench) in [
                ("multi-pma-4", Some("rig-1")),
                ("d-pma", Some("rig-2")),
                ("multi-pma-4", None),
            ] {
                let req = request(profile, bench);
                ids.push(
                    store
                        .insert_run(NewRun {
                            request: &req,
                            bench_id: bench,
                            suite_id: None,
                        })
                        .await?,
                );
            }
            // The first completes and passes; the others stay queued.
            store.set_running(ids[0], "2026-01-01T00:00:00Z").await?;
            let outcome = RunOutcome {
                state: RunState::Completed,
                metrics: store.metrics_from_samples(ids[0])?,
                measurements: Vec::new(),
                verdict: Verdict::Pass,
                reason: None,
            };
            store.finish_run(ids[0], &outcome).await?;
            let all = select(&store, RunFilter::default()).await?;
            assert_eq!(
                all,
                (3, vec![ids[2], ids[1], ids[0]]),
                "{}",
                db.backend.name()
            );
            let profile = RunFilter {
                profile: Some("multi-pma-4".into()),
                ..RunFilter::default()
            };
            assert_eq!(select(&store, profile).await?, (2, vec![ids[2], ids[0]]));
            let bench = RunFilter {
                bench: Some("rig-2".into()),
                ..RunFilter::default()
            };
            assert_eq!(select(&store, bench).await?, (1, vec![ids[1]]));
            let queued = RunFilter {
                state: Some(RunState::Queued),
                ..RunFilter::default()
            };
            assert_eq!(select(&store, queued).await?, (2, vec![ids[2], ids[1]]));
            let passed = RunFilter {
                verdict: Some(Verdict::Pass),
                profile: Some("multi-pma-4".into()),
                ..RunFilter::default()
            };
            assert_eq!(select(&store, passed).await?, (1, vec![ids[0]]));
            let none = RunFilter {
                verdict: Some(Verdict::Fail),
                ..RunFilter::default()
            };
            assert_eq!(select(&store, none).await?, (0, vec![]));
            // The summaries of a page (two queries for all its runs) are
            // each run's own: counts per kind and the latest, in order.
            for i in 0..12u64 {
                let kind = if i % 3 == 0 {
                    RunEventKind::Fault
                } else {
                    RunEventKind::Log
                };
                let event = RunEvent {
                    at: format!("2026-01-01T00:00:{i:02}Z"),
                    bench_time_us: Some(i * 1000),
                    kind,
                    text: format!("event {i}"),
                };
                store.append_event(ids[0], &event).await?;
                if i < 3 {
                    store.append_event(ids[2], &event).await?;
                }
            }
            let page = store
                .list_runs_filtered(&RunFilter::default(), 1, 10)
                .await?;
            for run in &page.runs {
                let own = store.get_run(run.id).await?.expect("run");
                assert_eq!(run.event_summary, own.event_summary, "run {}", run.id);
            }
            let first = &page.runs[2].event_summary;
            assert_eq!(first.latest.len(), SUMMARY_LATEST_EVENTS as usize);
            assert_eq!(
                first.latest.last().map(|e| e.text.as_str()),
                Some("event 11")
            );
            // Paged in the database: page 2 of 1 per page is the second newest.
            let page = store
                .list_runs_filtered(&RunFilter::default(), 2, 1)
                .await?;
            assert_eq!((page.total, page.runs[0].id), (3, ids[1]));
        }
        Ok(())
    }
}
