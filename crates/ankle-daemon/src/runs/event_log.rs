//! The event log of the run on the bench, on its way to the store: bounded
//! per run, so that a device flooding `Log` frames cannot bloat the record.
//!
//! At most [`MAX_RUN_EVENTS`] events are kept, of which at most
//! [`MAX_CHATTY_EVENTS`] of the kinds a device can produce at will (`log`,
//! `protocol`); every further event is counted by kind ("folded") and, at
//! the run's end, one `run` event says what was folded (beyond the bound:
//! the record always says it).

use std::collections::BTreeMap;

use crate::record::{MAX_CHATTY_EVENTS, MAX_RUN_EVENTS, RunEvent, RunEventKind};
use crate::store::{Store, now_rfc3339};

/// A run's bounded event log (see the module documentation).
#[derive(Debug, Default)]
pub(super) struct EventLog {
    /// Events kept and not yet written to the store.
    pending: Vec<RunEvent>,
    kept: u64,
    kept_chatty: u64,
    folded: BTreeMap<RunEventKind, u64>,
}

impl EventLog {
    /// Take `event`: kept (written with the next batch) or folded.
    pub(super) fn push(&mut self, event: RunEvent) {
        let over = self.kept >= MAX_RUN_EVENTS
            || (event.kind.is_chatty() && self.kept_chatty >= MAX_CHATTY_EVENTS);
        if over {
            *self.folded.entry(event.kind).or_default() += 1;
            return;
        }
        self.kept += 1;
        if event.kind.is_chatty() {
            self.kept_chatty += 1;
        }
        self.pending.push(event);
    }

    /// Events waiting to be written.
    pub(super) fn pending_len(&self) -> usize {
        self.pending.len()
    }

    /// Events folded so far.
    pub(super) fn folded(&self) -> u64 {
        self.folded.values().sum()
    }

    /// Write the pending events in one transaction.
    pub(super) async fn flush(&mut self, store: &Store, id: i64) {
        if self.pending.is_empty() {
            return;
        }
        if let Err(e) = store.append_events(id, &self.pending).await {
            tracing::error!(run = id, "cannot record events: {e}");
        }
        self.pending.clear();
    }

    /// The run ended: what is still to be written, with the note of what
    /// was folded when anything was.
    pub(super) fn close(&mut self, bench_time_us: Option<u64>) -> Vec<RunEvent> {
        let folded = self.folded();
        if folded > 0 {
            let kinds: Vec<String> = self
                .folded
                .iter()
                .map(|(kind, n)| format!("{}: {n}", kind.as_str()))
                .collect();
            self.pending.push(RunEvent {
                at: now_rfc3339(),
                bench_time_us,
                kind: RunEventKind::Run,
                text: format!(
                    "{folded} events not stored beyond the run's bound of {MAX_RUN_EVENTS} \
                     ({MAX_CHATTY_EVENTS} log/protocol): {}",
                    kinds.join(", ")
                ),
            });
        }
        std::mem::take(&mut self.pending)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn event(kind: RunEventKind) -> RunEvent {
        RunEvent {
            at: String::new(),
            bench_time_us: None,
            kind,
            text: "x".into(),
        }
    }

    #[test]
    fn a_log_flood_is_folded_and_the_rest_still_kept() {
        let mut log = EventLog::default();
        for _ in 0..3_000 {
            log.push(event(RunEventKind::Log));
        }
        log.push(event(RunEventKind::Fault));
        assert_eq!(log.pending_len() as u64, MAX_CHATTY_EVENTS + 1);
        assert_eq!(log.folded(), 3_000 - MAX_CHATTY_EVENTS);
        for _ in 0..2_000 {
            log.push(event(RunEventKind::State));
        }
        assert_eq!(log.pending_len() as u64, MAX_RUN_EVENTS);
        let closed = log.close(None);
        assert_eq!(closed.len() as u64, MAX_RUN_EVENTS + 1);
        let note = closed.last().map(|e| e.text.clone()).unwrap_or_default();
        assert!(
            note.contains("log: 2800") && note.contains("state: "),
            "{note}"
        );
    }
}
