//! The offline commands of the `ankle-emulator` binary: `simulate`,
//! `reproduce` and `pma-curve`.

pub mod csv_out;
pub mod plant_params;
pub mod pma_curve;
pub mod records_out;
pub mod reproduce;
pub mod simulate;

pub use csv_out::SampleCsv;
pub use plant_params::plant_params;
pub use reproduce::{ReproduceOptions, ReproduceReport, reproduce};
pub use simulate::{
    PlantOverrides, PlantTruth, SimulateRequest, SimulationOutcome, simulate, simulate_with_truth,
};
