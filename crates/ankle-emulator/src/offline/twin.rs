//! `twin`: a recorded run replayed closed loop on the model with the run's
//! inputs (profile, controller, gains, seed, load, trajectory) and the plant
//! of the profile with any calibration over it, then compared sample by
//! sample (`ankle_analysis::twin`, docs/model.md §5.1).
//!
//! Closed loop, because the twin answers "would the model have done what
//! the bench did under this firmware": the same controller meets the
//! model's plant, so a model error shows in the valve commands and the
//! recruitment as well as in the angle. On the plain virtual bench the twin
//! is the bench's own computation again and agrees exactly.

use ankle_analysis::twin::{TwinComparison, TwinRow, compare};
use ankle_protocol::Telemetry;

use crate::offline::simulate::{SimulateError, SimulateRequest, simulate};

/// The twin of a run.
#[derive(Debug, Clone)]
pub struct TwinOutcome {
    /// The comparison.
    pub comparison: TwinComparison,
    /// Every matched pair of samples (for the twin CSV and the `.rrd`).
    pub rows: Vec<TwinRow>,
    /// The twin's own samples.
    pub twin_samples: Vec<Telemetry>,
}

/// Runs `req` (the run's inputs, with the model's plant in `req.plant`) and
/// compares its samples with the bench's `bench`.
pub fn twin(req: &SimulateRequest<'_>, bench: &[Telemetry]) -> Result<TwinOutcome, SimulateError> {
    let mut twin_samples = Vec::with_capacity(bench.len());
    simulate(req, |t| twin_samples.push(*t))?;
    let mut rows = Vec::with_capacity(bench.len());
    let comparison = compare(bench, &twin_samples, |r| rows.push(*r));
    Ok(TwinOutcome {
        comparison,
        rows,
        twin_samples,
    })
}
