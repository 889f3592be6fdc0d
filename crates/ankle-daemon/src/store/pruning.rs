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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::{RunRequest, TrajectoryRequest, Verdict};
    use crate::store::suites::{NewEntry, OnInterrupt};
    use crate::store::testdb::test_dbs;
    use crate::store::{NewRun, RunOutcome};

    fn request() -> RunRequest {
        RunRequest {
            profile: "multi-pma-4".into(),
            trajectory: TrajectoryRequest::Sine {
                amplitude_deg: 20.0,
                omega_rad_s: 1.0,
                offset_deg: 0.0,
                duration_s: 1.0,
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

    async fn insert(store: &Store) -> i64 {
        store
            .insert_run(NewRun {
                request: &request(),
                bench_id: None,
                suite_id: None,
            })
            .await
            .expect("insert")
    }

    /// The run starts and leaves its two files (1000 bytes each).
    async fn start_with_files(store: &Store, id: i64) {
        store
            .set_running(id, &now_rfc3339())
            .await
            .expect("running");
        fs::create_dir_all(store.data_dir().join("runs")).expect("runs dir");
        fs::write(store.samples_path(id), vec![b'x'; 1000]).expect("samples");
        fs::write(store.recording_path(id), vec![b'r'; 1000]).expect("recording");
    }

    async fn complete(store: &Store, id: i64) {
        let outcome = RunOutcome {
            state: RunState::Completed,
            metrics: store.metrics_from_samples(id).expect("metrics"),
            measurements: Vec::new(),
            verdict: Verdict::Pass,
            reason: None,
        };
        store.finish_run(id, &outcome).await.expect("finish");
    }

    fn kept(store: &Store, id: i64) -> bool {
        store.samples_path(id).exists() && store.recording_path(id).exists()
    }

    const ALL_BYTES: FileBounds = FileBounds {
        keep_days: None,
        keep_bytes: Some(0),
    };

    #[tokio::test]
    async fn retention_spares_runs_in_progress_and_the_runs_a_running_suite_needs()
    -> anyhow::Result<()> {
        for db in test_dbs().await {
            let dir = tempfile::tempdir()?;
            let store = Store::open(&db.url, dir.path(), "rig-1").await?;
            let done = insert(&store).await;
            start_with_files(&store, done).await;
            complete(&store, done).await;
            let running = insert(&store).await;
            start_with_files(&store, running).await;
            // A queued run with files (as a re-queued one may have).
            let queued = insert(&store).await;
            fs::write(store.samples_path(queued), b"q")?;
            fs::write(store.recording_path(queued), b"q")?;
            let req = request();
            let entries = [
                NewEntry {
                    name: "one",
                    request: &req,
                    bench_id: None,
                },
                NewEntry {
                    name: "two",
                    request: &req,
                    bench_id: None,
                },
            ];
            let (_suite, members) = store
                .create_suite("s", OnInterrupt::Report, &entries)
                .await?;
            start_with_files(&store, members[0]).await;
            complete(&store, members[0]).await;
            start_with_files(&store, members[1]).await;

            // Every byte over the bound: only the finished run outside a
            // running suite loses its files.
            let pruned = store.prune_files(ALL_BYTES, crate::store::now_ms()).await?;
            let ids: Vec<(i64, &str, &str, u64)> = pruned
                .iter()
                .map(|p| (p.run_id, p.kind.as_str(), p.rule.as_str(), p.bytes))
                .collect();
            assert_eq!(
                ids,
                vec![
                    (done, "samples", "keep-gb", 1000),
                    (done, "recording", "keep-gb", 1000)
                ],
                "{:?}",
                db.backend
            );
            assert!(!store.samples_path(done).exists() && !store.recording_path(done).exists());
            for id in [running, members[0], members[1]] {
                assert!(kept(&store, id), "run {id} lost its files");
            }
            assert!(store.samples_path(queued).exists());
            // Recorded in the store and shown in the run's view.
            let view = store.get_run(done).await?.expect("run");
            assert_eq!(view.pruned.len(), 2);
            assert!(view.pruned.iter().all(|p| p.rule == "keep-gb"));
            assert!(
                store
                    .get_run(running)
                    .await?
                    .expect("run")
                    .pruned
                    .is_empty()
            );
            assert_eq!(store.pruned_files(10).await?.len(), 2);

            // The suite done: its runs go too; the running run still stays.
            complete(&store, members[1]).await;
            let pruned = store.prune_files(ALL_BYTES, crate::store::now_ms()).await?;
            let runs: std::collections::BTreeSet<i64> = pruned.iter().map(|p| p.run_id).collect();
            assert_eq!(runs, [members[0], members[1]].into_iter().collect());
            assert!(kept(&store, running));
            // Nothing left to prune: a second pass removes nothing.
            assert!(
                store
                    .prune_files(ALL_BYTES, crate::store::now_ms())
                    .await?
                    .is_empty()
            );
        }
        Ok(())
    }

    #[tokio::test]
    async fn keep_days_removes_only_runs_finished_longer_ago_and_says_so() -> anyhow::Result<()> {
        for db in test_dbs().await {
            let dir = tempfile::tempdir()?;
            let store = Store::open(&db.url, dir.path(), "rig-1").await?;
            let id = insert(&store).await;
            start_with_files(&store, id).await;
            complete(&store, id).await;
            let one_day = FileBounds {
                keep_days: Some(1.0),
                keep_bytes: None,
            };
            let now = crate::store::now_ms();
            assert!(store.prune_files(one_day, now).await?.is_empty());
            assert!(kept(&store, id));
            // Two days later.
            let later = now + 2 * 86_400_000;
            let pruned = store.prune_files(one_day, later).await?;
            assert_eq!(pruned.len(), 2, "{:?}", db.backend);
            assert!(
                pruned
                    .iter()
                    .all(|p| p.rule == "keep-days" && p.run_id == id)
            );
            assert!(!store.samples_path(id).exists());
        }
        Ok(())
    }
}
