//! `GET /runs` with filters: the runs of one bench, profile, state or
//! verdict, newest first, paged in the database (the console's history).

use sqlx::Row;

use super::{RUN_COLUMNS, Store, StoreError, StoredRun, clamp_i64, event_summary_on};
use crate::runs::model::{RunPage, RunState, Verdict};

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

/// `WHERE` of a filtered query; every condition holds when its parameter
/// is the empty string (parameters `$1`..`$4`: bench, profile, state, verdict).
const WHERE: &str = "($1 = '' OR bench_id = $1) AND ($2 = '' OR profile = $2) \
     AND ($3 = '' OR state = $3) AND ($4 = '' OR verdict = $4)";

impl Store {
    /// Page `page` (from 1) of the runs `filter` selects, newest first.
    pub async fn list_runs_filtered(
        &self,
        filter: &RunFilter,
        page: u64,
        per_page: u64,
    ) -> Result<RunPage, StoreError> {
        let params = [
            filter.bench.clone().unwrap_or_default(),
            filter.profile.clone().unwrap_or_default(),
            filter
                .state
                .map(|s| s.as_str().to_owned())
                .unwrap_or_default(),
            filter
                .verdict
                .map(|v| v.as_str().to_owned())
                .unwrap_or_default(),
        ];
        let mut conn = self.pool.acquire().await?;
        let count = format!("SELECT COUNT(*) FROM runs WHERE {WHERE}");
        let mut q = sqlx::query(&count);
        for p in &params {
            q = q.bind(p.clone());
        }
        let total: i64 = q.fetch_one(&mut *conn).await?.try_get(0)?;
        let offset = page.saturating_sub(1).saturating_mul(per_page);
        let select = format!(
            "SELECT {RUN_COLUMNS} FROM runs WHERE {WHERE} ORDER BY id DESC LIMIT $5 OFFSET $6"
        );
        let mut q = sqlx::query(&select);
        for p in &params {
            q = q.bind(p.clone());
        }
        let rows = q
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
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::runs::model::{RunRequest, TrajectoryRequest};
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
            // Paged in the database: page 2 of 1 per page is the second newest.
            let page = store
                .list_runs_filtered(&RunFilter::default(), 2, 1)
                .await?;
            assert_eq!((page.total, page.runs[0].id), (3, ids[1]));
        }
        Ok(())
    }
}
