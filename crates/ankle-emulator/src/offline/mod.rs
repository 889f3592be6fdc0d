//! The offline commands of the `ankle-emulator` binary: `simulate`,
//! `reproduce`, `pma-curve`, `twin` (a run held against its model) and
//! `calibrate` (plant parameters fitted to recorded runs).

pub mod calibrate;
pub mod csv_out;
pub mod plant_params;
pub mod pma_curve;
pub mod records_out;
pub mod replay;
pub mod reproduce;
pub mod run_file;
pub mod simulate;
pub mod twin;

pub use csv_out::SampleCsv;
pub use plant_params::plant_params;
pub use reproduce::{ReproduceOptions, ReproduceReport, reproduce};
pub use simulate::{
    PlantOverrides, PlantTruth, SimulateRequest, SimulationOutcome, simulate, simulate_with_truth,
};
