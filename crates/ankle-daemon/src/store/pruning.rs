//! Retention of files by age and size (`--keep-days`, `--keep-gb`): the
//! oldest finished runs of this bench lose their files (samples, `.rrd`,
//! the twin's CSV) first; their rows stay, and each removed file is recorded in
//! `pruned_files` (migration 0005) so the run view and `GET /retention`
//! say what is gone, when and by which rule. Never pruned: a queued or
//! running run, and any run of a suite that still has a queued or running
//! entry (its table is not complete yet).

use std::fs;
use std::path::PathBuf;

use serde::{Deserialize, Serialize};
use sqlx::Row;
use utoipa::ToSchema;

use super::{Store, StoreError, now_rfc3339};
use crate::record::RunState;

/// A file retention removed.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
pub struct PrunedFile {
    /// The run it belonged to.
    pub run_id: i64,
    /// `samples`, `recording` or `twin` (the twin's CSV).
    pub kind: String,
    /// Its size when removed, bytes.
    pub bytes: u64,
    /// When, RFC 3339.
    pub pruned_at: String,
    /// The rule: `keep-days` or `keep-gb`.
    pub rule: String,
}

/// What retention keeps (`None`: no bound of that kind).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FileBounds {
    /// Files of runs finished more than this many days ago go.
    pub keep_days: Option<f64>,
    /// The oldest runs' files go while the runs' files take more bytes.
    pub keep_bytes: Option<u64>,
}

impl FileBounds {
    /// Whether any bound is set.
    pub fn any(&self) -> bool {
        self.keep_days.is_some() || self.keep_bytes.is_some()
    }
}

/// A finished run whose files may go, oldest first.
struct Candidate {
    id: i64,
    finished_at: Option<String>,
    files: Vec<(&'static str, PathBuf, u64)>,
}

fn size_of(path: &PathBuf) -> Option<u64> {
    fs::metadata(path).ok().map(|m| m.len())
}

impl Store {
    /// Bytes of this bench's runs' files on disk (samples, recordings, twins).
    async fn bytes_on_disk(&self) -> Result<u64, StoreError> {
        let rows = sqlx::query("SELECT id FROM runs WHERE (bench_id = $1 OR $2 = 0) ORDER BY id")
            .bind(self.bench_id())
            .bind(i64::from(self.is_lab()))
            .fetch_all(self.pool())
            .await?;
        let mut total = 0u64;
        for r in rows {
            let id: i64 = r.try_get(0)?;
            if let Some(files) = self.run_files(id).await? {
                total += size_of(&files.samples).unwrap_or(0)
                    + size_of(&files.recording).unwrap_or(0)
                    + size_of(&self.twin_csv_path(id)).unwrap_or(0);
            }
        }
        Ok(total)
    }

    /// The finished runs whose files retention may remove, oldest first.
    async fn prunable(&self) -> Result<Vec<Candidate>, StoreError> {
        let rows = sqlx::query(
            "SELECT r.id, r.finished_at FROM runs r
             WHERE r.state NOT IN ($1, $2) AND (r.bench_id = $3 OR $4 = 0)
               AND (r.suite_id IS NULL OR NOT EXISTS (
                   SELECT 1 FROM runs o WHERE o.suite_id = r.suite_id AND o.state IN ($1, $2)))
             ORDER BY r.id",
        )
        .bind(RunState::Queued.as_str())
        .bind(RunState::Running.as_str())
        .bind(self.bench_id())
        .bind(i64::from(self.is_lab()))
        .fetch_all(self.pool())
        .await?;
        let mut out = Vec::with_capacity(rows.len());
        for r in rows {
            let id: i64 = r.try_get(0)?;
            let Some(files) = self.run_files(id).await? else {
                continue;
            };
            let files: Vec<_> = [
                ("samples", files.samples),
                ("recording", files.recording),
                ("twin", self.twin_csv_path(id)),
            ]
            .into_iter()
            .filter_map(|(kind, path)| size_of(&path).map(|b| (kind, path, b)))
            .collect();
            if !files.is_empty() {
                out.push(Candidate {
                    id,
                    finished_at: r.try_get(1)?,
                    files,
                });
            }
        }
        Ok(out)
    }

    /// One retention pass over `bounds` at `now_ms` (ms since the epoch):
    /// first every run finished before `now − keep_days`, then the oldest
    /// runs while the files of this bench's runs exceed `keep_bytes`. The
    /// files removed, as recorded.
    pub async fn prune_files(
        &self,
        bounds: FileBounds,
        now_ms: i64,
    ) -> Result<Vec<PrunedFile>, StoreError> {
        if !bounds.any() {
            return Ok(Vec::new());
        }
        let mut total = self.bytes_on_disk().await?;
        let mut pruned = Vec::new();
        for c in self.prunable().await? {
            let old = bounds.keep_days.is_some_and(|days| {
                let finished_ms = c
                    .finished_at
                    .as_deref()
                    .and_then(|t| chrono::DateTime::parse_from_rfc3339(t).ok())
                    .map(|t| t.timestamp_millis());
                finished_ms.is_some_and(|f| (now_ms - f) as f64 > days * 86_400_000.0)
            });
            let over = bounds.keep_bytes.is_some_and(|max| total > max);
            let rule = match (old, over) {
                (true, _) => "keep-days",
                (false, true) => "keep-gb",
                // Runs are oldest first and the total only shrinks: once
                // one run is young enough and the size within bounds, so
                // are the rest.
                (false, false) => break,
            };
            for (kind, path, bytes) in c.files {
                match fs::remove_file(&path) {
                    Ok(()) => {}
                    Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
                    Err(e) => {
                        tracing::warn!(run = c.id, file = %path.display(), error = %e, "retention: cannot remove");
                        continue;
                    }
                }
                total = total.saturating_sub(bytes);
                let file = PrunedFile {
                    run_id: c.id,
                    kind: kind.to_owned(),
                    bytes,
                    pruned_at: now_rfc3339(),
                    rule: rule.to_owned(),
                };
                sqlx::query(
                    "INSERT INTO pruned_files (run_id, kind, path, bytes, pruned_at, rule)
                     VALUES ($1, $2, $3, $4, $5, $6)",
                )
                .bind(file.run_id)
                .bind(&file.kind)
                .bind(path.to_string_lossy().into_owned())
                .bind(super::clamp_i64(file.bytes))
                .bind(&file.pruned_at)
                .bind(&file.rule)
                .execute(self.pool())
                .await?;
                pruned.push(file);
            }
        }
        Ok(pruned)
    }

    /// The files retention removed of run `id`.
    pub async fn pruned_files_of(&self, id: i64) -> Result<Vec<PrunedFile>, StoreError> {
        self.pruned_where("WHERE run_id = $1", Some(id), 100).await
    }

    /// The newest `limit` files retention removed.
    pub async fn pruned_files(&self, limit: u64) -> Result<Vec<PrunedFile>, StoreError> {
        self.pruned_where("", None, limit).await
    }

    async fn pruned_where(
        &self,
        filter: &str,
        id: Option<i64>,
        limit: u64,
    ) -> Result<Vec<PrunedFile>, StoreError> {
        let sql = format!(
            "SELECT run_id, kind, bytes, pruned_at, rule FROM pruned_files {filter} ORDER BY id DESC LIMIT {}",
            limit.min(10_000)
        );
        let mut q = sqlx::query(&sql);
        if let Some(id) = id {
            q = q.bind(id);
        }
        let rows = q.fetch_all(self.pool()).await?;
        rows.iter()
            .map(|r| {
                Ok(PrunedFile {
                    run_id: r.try_get(0)?,
                    kind: r.try_get(1)?,
                    bytes: u64::try_from(r.try_get::<i64, _>(2)?).unwrap_or(0),
                    pruned_at: r.try_get(3)?,
                    rule: r.try_get(4)?,
                })
            })
            .collect::<Result<_, sqlx::Error>>()
            .map_err(Into::into)
    }
}
