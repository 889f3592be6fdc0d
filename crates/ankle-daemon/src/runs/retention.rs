//! Retention (`--keep-runs N`): the newest N finished runs keep their
//! records; older ones lose their files and rows together
//! ([`Store::prune_finished`]), at start and every [`RETENTION_PERIOD`].

use std::sync::Arc;
use std::time::Duration;

use crate::store::Store;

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
