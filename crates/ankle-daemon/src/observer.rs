//! The hook through which other parts of the host (the rerun recorder of
//! `ankle-rerun`) follow each run without touching the run manager.
//!
//! The run manager calls every registered [`RunObserver`] from its own task,
//! in this order: [`RunObserver::on_run_start`], then any number of
//! [`RunObserver::on_samples`] (batches of consecutive samples, in arrival
//! order, every sample exactly once) interleaved with
//! [`RunObserver::on_event`] and [`RunObserver::on_link`], then
//! [`RunObserver::on_run_end`]. Calls must return quickly: an observer that
//! talks to something slow (a live viewer) queues or drops on its own side —
//! the run manager never waits for it, so it cannot hold up the serial link.

use std::path::PathBuf;

use ankle_protocol::Telemetry;

use crate::link::LinkHealth;
use crate::record::{RunEventKind, RunRequest, RunState, Verdict};

/// What an observer learns when a run starts.
#[derive(Debug, Clone)]
pub struct RunStart {
    /// Run id (also the rerun recording id).
    pub run_id: i64,
    /// The request with defaults filled in.
    pub request: RunRequest,
    /// The bench configuration sent for the run (PMAs per side, actuator model).
    pub configure: ankle_protocol::Configure,
    /// Where the run's files go (`<data-dir>/runs`); a recorder writes
    /// `<run_id>.rrd` here, which `GET /api/v1/runs/{id}/recording.rrd` serves.
    pub runs_dir: PathBuf,
}

/// One telemetry sample with the host's receive time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObservedSample {
    /// The sample as the MCU sent it.
    pub telemetry: Telemetry,
    /// Host receive time, µs since the run started on the host.
    pub host_rx_us: u64,
}

/// What an observer learns when a run ends.
#[derive(Debug, Clone)]
pub struct RunEnd {
    /// Run id.
    pub run_id: i64,
    /// Final state.
    pub state: RunState,
    /// Verdict.
    pub verdict: Verdict,
    /// Reason of a failure or abort.
    pub reason: Option<String>,
    /// Samples received.
    pub samples: u64,
}

/// Follows runs as they happen. See the module documentation for the call order.
pub trait RunObserver: Send {
    /// A run has started on the bench.
    fn on_run_start(&mut self, run: &RunStart);
    /// Consecutive samples of the current run, in arrival order.
    fn on_samples(&mut self, samples: &[ObservedSample]);
    /// A state change, fault, log line or operator action of the current run
    /// (`kind` says which); `bench_time_us` is the MCU time when known.
    fn on_event(&mut self, bench_time_us: Option<u64>, kind: RunEventKind, text: &str);
    /// Link-health counters, about every 100 ms during a run.
    fn on_link(&mut self, bench_time_us: Option<u64>, health: &LinkHealth);
    /// The run has ended (after the last `on_samples`).
    fn on_run_end(&mut self, end: &RunEnd);
}

/// Builds the observers of one run (e.g. one rerun recording per run).
pub type ObserverFactory = Box<dyn Fn(&RunStart) -> Vec<Box<dyn RunObserver>> + Send + Sync>;
