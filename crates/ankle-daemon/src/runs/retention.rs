//! Retention, at start and every [`RETENTION_PERIOD`]:
//! * `--keep-runs N`: the newest N finished runs keep their records; older
//!   ones lose their files and rows together ([`Store::prune_finished`]);
//! * `--keep-days D`, `--keep-gb G`: the oldest finished runs lose their
//!   files (rows stay, each removed file recorded) when finished more than
//!   D days ago or while the runs' files exceed G GB
//!   ([`Store::prune_files`]).

use std::sync::Arc;
use std::time::Duration;

use crate::store::Store;
use crate::store::pruning::FileBounds;

/// Time between two retention passes.
pub const RETENTION_PERIOD: Duration = Duration::from_secs(10);

/// Prune forever (a task of the daemon).
pub async fn run(store: Arc<Store>, keep: u64) {
    let mut tick = tokio::time::interval(RETENTION_PERIOD);
    loop {
        tick.tick().await;
        match store.prune_finished(keep).await {
            Ok(deleted) if !deleted.is_empty() => {
                tracing::info!(?deleted, keep, "retention: deleted old runs");
            }
            Ok(_) => {}
            Err(e) => tracing::warn!(error = %e, "retention pass failed"),
        }
    }
}

/// Prune files by age and size forever (a task of the daemon).
pub async fn run_files(store: Arc<Store>, bounds: FileBounds) {
    let mut tick = tokio::time::interval(RETENTION_PERIOD);
    loop {
        tick.tick().await;
        match store.prune_files(bounds, crate::store::now_ms()).await {
            Ok(pruned) if !pruned.is_empty() => {
                let bytes: u64 = pruned.iter().map(|p| p.bytes).sum();
                let runs: std::collections::BTreeSet<i64> =
                    pruned.iter().map(|p| p.run_id).collect();
                tracing::info!(?runs, bytes, "retention: removed the files of old runs");
            }
            Ok(_) => {}
            Err(e) => tracing::warn!(error = %e, "retention pass (files) failed"),
        }
    }
}
