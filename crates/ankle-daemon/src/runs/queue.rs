//! The bench's part of the queue: which profiles it serves, when the
//! queue is to be looked at again (a claim due, the view's list due, the
//! safety re-check), and the queued runs it could take (for the view).
//!
//! The queue itself is the store's ([`Store::claim_next`]: the lab's with
//! PostgreSQL, this bench's with SQLite). It is looked at when something
//! may have changed — a run was submitted (the handle's wake-up; with
//! PostgreSQL a `NOTIFY` from any daemon), a run ended, the bench
//! (re)connected, the e-stop was reset — and every [`QUEUE_RECHECK`] as a
//! safety net (a lease that expired, a lost notification).

use std::sync::Arc;
use std::time::{Duration, Instant};

use tokio::sync::Notify;

use crate::store::lab::Claimed;
use crate::store::{Store, StoreError};

/// The slow safety re-check of the queue (wake-ups do the real work).
pub const QUEUE_RECHECK: Duration = Duration::from_secs(2);

/// The bench's part of the queue (see the module documentation).
pub(super) struct RunQueue {
    /// The profiles this bench serves.
    serves: Vec<String>,
    /// Woken by submissions (and with PostgreSQL by the lab's notifications).
    wake: Arc<Notify>,
    /// The queue may have changed: look at it when the bench is free.
    claim_due: bool,
    /// The view's list of queued runs is to be read again.
    view_due: bool,
    last_recheck: Instant,
    /// The queued runs this bench could take (for the view).
    queued: Vec<i64>,
}

impl RunQueue {
    /// The queue of a bench serving `serves`, looked at first thing.
    pub(super) fn new(serves: Vec<String>) -> Self {
        Self {
            serves,
            wake: Arc::new(Notify::new()),
            claim_due: true,
            view_due: true,
            last_recheck: Instant::now(),
            queued: Vec::new(),
        }
    }

    /// The wake-up submissions (and the lab's notifications) ring.
    pub(super) fn wake(&self) -> &Arc<Notify> {
        &self.wake
    }

    /// The queue may have changed: a claim and the view's list are due.
    pub(super) fn changed(&mut self) {
        self.claim_due = true;
        self.view_due = true;
        self.last_recheck = Instant::now();
    }

    /// The safety re-check: the queue counts as changed every [`QUEUE_RECHECK`].
    pub(super) fn recheck_if_due(&mut self) {
        if self.last_recheck.elapsed() >= QUEUE_RECHECK {
            self.changed();
        }
    }

    /// Whether a claim is due (the bench is free); it is then no longer due,
    /// and the view's list is.
    pub(super) fn take_claim(&mut self) -> bool {
        if !self.claim_due {
            return false;
        }
        self.claim_due = false;
        self.view_due = true;
        true
    }

    /// A run was claimed: another may be waiting, look again when it ends.
    pub(super) fn claim_again(&mut self) {
        self.claim_due = true;
    }

    /// Claim the next run this bench serves.
    pub(super) async fn claim_next(&self, store: &Store) -> Result<Option<Claimed>, StoreError> {
        store.claim_next(&self.serves).await
    }

    /// Read the view's list again when it is due.
    pub(super) async fn refresh_view(&mut self, store: &Store) {
        if !self.view_due {
            return;
        }
        self.view_due = false;
        match store.queue_for_bench(&self.serves).await {
            Ok(ids) => self.queued = ids,
            Err(e) => tracing::warn!("cannot read the queue: {e}"),
        }
    }

    /// The queued runs this bench could take, in order.
    pub(super) fn queued(&self) -> &[i64] {
        &self.queued
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_claim_is_due_once_per_change() {
        let mut q = RunQueue::new(vec!["multi-pma-4".into()]);
        assert!(q.take_claim(), "looked at first thing");
        assert!(!q.take_claim());
        q.recheck_if_due();
        assert!(!q.take_claim(), "the re-check is {QUEUE_RECHECK:?} away");
        q.changed();
        assert!(q.take_claim());
        q.claim_again();
        assert!(q.take_claim());
        assert!(!q.take_claim());
    }
}
