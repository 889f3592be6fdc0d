//! Trace spans of a run: one `run` span (`run_id`, `bench_id`) from the
//! claim to the recorded end, and under it one span per phase, each named
//! by its phase and carrying the same ids, open exactly while the run is in
//! it:
//!
//! * `queued`: opened and closed at the claim (a span cannot start in the
//!   past); its `queued_ms` field is how long the run waited since it was
//!   submitted;
//! * `configure`: `Configure`, and on a virtual bench its plant;
//! * `upload`: the trajectory (`SetTrajectory`, or the point table's chunks
//!   that fit the MCU's window);
//! * `running`: from `Arm`/`Start` (on a virtual bench, the faults injected
//!   before arming) to the end of the run;
//! * `finishing`: closing the samples, metrics, verdict, until the record is
//!   written.
//!
//! A span closes when its last handle is dropped; with `--log-format json`
//! every log line inside a phase names it, and a tracing exporter sees each
//! phase's duration.

use tracing::Span;

/// A phase of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunPhase {
    /// Waiting in the queue.
    Queued,
    /// Configuring the bench.
    Configure,
    /// Sending the trajectory.
    Upload,
    /// On the bench.
    Running,
    /// Ending and recording.
    Finishing,
}

impl RunPhase {
    /// Its name (the span's).
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Queued => "queued",
            Self::Configure => "configure",
            Self::Upload => "upload",
            Self::Running => "running",
            Self::Finishing => "finishing",
        }
    }
}

/// A run's spans: the `run` span and the phase now open.
#[derive(Debug)]
pub struct RunSpans {
    run_id: i64,
    bench_id: String,
    run: Span,
    phase: Option<(RunPhase, Span)>,
}

fn phase_span(parent: &Span, phase: RunPhase, run_id: i64, bench_id: &str) -> Span {
    // Span names are literals: one macro call per phase.
    match phase {
        RunPhase::Queued => {
            tracing::info_span!(parent: parent, "queued", run_id, bench_id, queued_ms = tracing::field::Empty)
        }
        RunPhase::Configure => tracing::info_span!(parent: parent, "configure", run_id, bench_id),
        RunPhase::Upload => tracing::info_span!(parent: parent, "upload", run_id, bench_id),
        RunPhase::Running => tracing::info_span!(parent: parent, "running", run_id, bench_id),
        RunPhase::Finishing => tracing::info_span!(parent: parent, "finishing", run_id, bench_id),
    }
}

impl RunSpans {
    /// A run just claimed: its `run` span, and its `queued` phase, which
    /// waited `queued_ms` (when known) and closes at once.
    pub fn claimed(run_id: i64, bench_id: &str, queued_ms: Option<i64>) -> Self {
        let run = tracing::info_span!(parent: None, "run", run_id, bench_id);
        let queued = phase_span(&run, RunPhase::Queued, run_id, bench_id);
        if let Some(ms) = queued_ms {
            queued.record("queued_ms", ms);
        }
        drop(queued);
        Self {
            run_id,
            bench_id: bench_id.to_owned(),
            run,
            phase: None,
        }
    }

    /// The run enters `phase`: the phase before closes, this one opens.
    pub fn enter(&mut self, phase: RunPhase) {
        if self.phase.as_ref().is_some_and(|(p, _)| *p == phase) {
            return;
        }
        self.phase = None;
        let span = phase_span(&self.run, phase, self.run_id, &self.bench_id);
        self.phase = Some((phase, span));
    }

    /// The span of the phase now open (else the `run` span): log inside it
    /// with `tracing::info!(parent: spans.current(), …)` or `.instrument`.
    pub fn current(&self) -> &Span {
        self.phase.as_ref().map_or(&self.run, |(_, s)| s)
    }

    /// A placeholder while the spans are lent out (no span, no phase).
    pub fn detached() -> Self {
        Self {
            run_id: 0,
            bench_id: String::new(),
            run: Span::none(),
            phase: None,
        }
    }

    /// The phase now open.
    pub fn phase(&self) -> Option<RunPhase> {
        self.phase.as_ref().map(|(p, _)| *p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::{Arc, Mutex};
    use tracing::field::{Field, Visit};
    use tracing::span::{Attributes, Id, Record};
    use tracing_subscriber::layer::{Context, Layer, SubscriberExt};
    use tracing_subscriber::registry::LookupSpan;

    /// What the capture saw: `open NAME parent=P run_id=… bench_id=…`,
    /// `record NAME field=…`, `close NAME`.
    #[derive(Clone, Default)]
    struct Capture(Arc<Mutex<Vec<String>>>);

    struct Fields(String);

    impl Visit for Fields {
        fn record_debug(&mut self, field: &Field, value: &dyn std::fmt::Debug) {
            self.0.push_str(&format!(" {}={value:?}", field.name()));
        }
    }

    impl<S: tracing::Subscriber + for<'a> LookupSpan<'a>> Layer<S> for Capture {
        fn on_new_span(&self, attrs: &Attributes<'_>, id: &Id, ctx: Context<'_, S>) {
            let mut fields = Fields(String::new());
            attrs.record(&mut fields);
            let parent = ctx
                .span(id)
                .and_then(|s| s.parent())
                .map_or("none", |p| p.name());
            let line = format!(
                "open {} parent={parent}{}",
                attrs.metadata().name(),
                fields.0
            );
            self.0.lock().unwrap().push(line);
        }

        fn on_record(&self, id: &Id, values: &Record<'_>, ctx: Context<'_, S>) {
            let mut fields = Fields(String::new());
            values.record(&mut fields);
            let name = ctx.span(id).map_or("?", |s| s.name());
            self.0
                .lock()
                .unwrap()
                .push(format!("record {name}{}", fields.0));
        }

        fn on_close(&self, id: Id, ctx: Context<'_, S>) {
            let name = ctx.span(&id).map_or("?", |s| s.name());
            self.0.lock().unwrap().push(format!("close {name}"));
        }
    }

    #[test]
    fn a_run_opens_each_phase_under_its_run_span_with_the_ids_and_closes_it_before_the_next() {
        let capture = Capture::default();
        let subscriber = tracing_subscriber::registry().with(capture.clone());
        tracing::subscriber::with_default(subscriber, || {
            let mut spans = RunSpans::claimed(7, "rig-1", Some(1500));
            for phase in [
                RunPhase::Configure,
                RunPhase::Upload,
                RunPhase::Running,
                RunPhase::Finishing,
            ] {
                spans.enter(phase);
                assert_eq!(spans.phase(), Some(phase));
                tracing::info!(parent: spans.current(), "inside {}", phase.as_str());
            }
            drop(spans);
        });
        let seen = capture.0.lock().unwrap().clone();
        let ids = "run_id=7 bench_id=\"rig-1\"";
        let mut expected = vec![
            format!("open run parent=none {ids}"),
            format!("open queued parent=run {ids}"),
            "record queued queued_ms=1500".to_owned(),
            "close queued".to_owned(),
        ];
        for phase in ["configure", "upload", "running", "finishing"] {
            expected.push(format!("open {phase} parent=run {ids}"));
            expected.push(format!("close {phase}"));
        }
        expected.push("close run".to_owned());
        // Each phase closes before the next opens; the run span last.
        assert_eq!(seen, expected, "spans seen: {seen:#?}");
    }
}
