//! `GET /runs` with filters: the runs of one bench, profile, state or
//! verdict, newest first, paged in the database (the console's history).

use sqlx::Row;

use super::{RUN_COLUMNS, Store, StoreError, StoredRun, clamp_i64, events_on};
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
            filter.state.map(|s| s.as_str().to_owned()).unwrap_or_default(),
            filter.verdict.map(|v| v.as_str().to_owned()).unwrap_or_default(),
        ];
        let mut conn = self.pool.acquire().await?;
        let count = format!("SELECT COUNT(*) FROM runs WHERE {WHERE}");
        let mut q = sqlx::query(&count);
        for p in &params {
            q = q.bind(p.clone());
        }
        let total: i64 = q.fetch_one(&mut *conn).await?.try_get(0)?;
        let offset = page.saturating_sub(1).saturating_mul(per_page);
        let select =
            format!("SELECT {RUN_COLUMNS} FROM runs WHERE {WHERE} ORDER BY id DESC LIMIT $5 OFFSET $6");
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
            let events = events_on(&mut conn, stored.id).await?;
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
