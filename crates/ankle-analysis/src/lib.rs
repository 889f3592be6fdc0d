//! Run metrics over a stream of telemetry samples: angle RMSE and error range
//! (the paper's Table 3 and Fig. 15), stall intervals (Fig. 8–9),
//! recruitment histogram and time line (Fig. 10, 12–14), lost samples, air.
//!
//! The one piece of code both the offline emulator (`ankle-emulator
//! simulate`) and the daemon use, so that both give the same figures for the
//! same samples: feed every `Telemetry` to [`MetricsAccumulator::push`] in
//! arrival order, then [`MetricsAccumulator::finish`].
//!
//! # The contract that makes offline and daemon figures equal
//! * The samples of a run are the `Telemetry` messages whose `flags` have
//!   `StateFlags::RUNNING` set, received between `Start` and `RunFinished`
//!   (the virtual MCU counts exactly those in `RunFinished::samples`).
//! * Push them in arrival order, with [`MetricsAccumulator::new`]`(`
//!   [`StallCriteria::default`]`())` unless a run states other thresholds.
//! * Air: [`MetricsAccumulator::set_plant_report`]`(&PlantReport)` (supply air
//!   in g and valve switchings, also per second of run).
//! * Every sum is f64 in sample order; angles come from
//!   `Telemetry::angle_deg` / `desired_deg` (encoder counts, millidegrees),
//!   so equal samples give bit-identical [`RunMetrics`].

pub mod accounting;
mod metrics;
pub mod recruitment;
mod row;
pub mod samples_csv;
pub mod samples_file;
mod sequence;
pub mod stall;
pub mod twin;

pub use accounting::{AccountingStats, SampleAccounting};
pub use metrics::{MetricsAccumulator, RunMetrics};
pub use recruitment::{RecruitmentHistogram, RecruitmentSegment, summarize_timeline};
pub use row::{PlantTruthColumns, SampleRow};
pub use samples_csv::{RunInputs, SamplesCsvError, SamplesCsvWriter};
pub use sequence::SequenceStats;
pub use stall::StallCriteria;
pub use twin::{SidePressureRmse, TwinComparison, TwinRow};
