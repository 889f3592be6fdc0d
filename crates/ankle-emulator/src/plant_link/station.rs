//! [`Station`]: the plant end of the PIL plant link — the `ankle-model`
//! plant and its sensor models, answering [`McuToPlant`] requests.
//!
//! It is the virtual bench without its MCU: the same plant, the same
//! sensor reads in the same order (encoder, force transducer, pressure A,
//! pressure B, converted to `f32` exactly as the virtual bench's board
//! converts them), the same valve inputs, the same treatment of
//! `SetPlant`, `ResetPlant` and the plant and sensor faults, and the same
//! reseed of the force noise at the start of a run. So the firmware on the
//! Cortex-M3 sees, period for period, the inputs the control core sees in
//! `simulate`.

use ankle_model::{Plant, PlantParams, Side, ValveInputs};
use ankle_protocol::plant_link::{
    Actuation, PLANT_LINK_FINGERPRINT, PeriodKind, RunReport, SensorReadings,
};
use ankle_protocol::{EmulatorCommand, ErrorCode, PlantReport};

use super::cost::CostRecorder;
use crate::physical::PhysicalBench;

/// Book-keeping of the run in progress.
#[derive(Debug, Clone, Copy)]
struct RunBook {
    air_at_start_g: f64,
    switches_at_start: u64,
}

/// The plant, its sensors and the bench clock.
#[derive(Debug, Clone)]
pub struct Station {
    /// The plant and its sensors (shared with the virtual bench).
    phys: PhysicalBench,
    bench_time_us: u64,
    run: Option<RunBook>,
    boots: u32,
    control_cost: CostRecorder,
    recruitment_cost: CostRecorder,
}

impl Station {
    /// A plant at rest with `params`, force noise seeded with `seed`, bench time 0.
    pub fn new(params: PlantParams, seed: u64) -> Result<Self, ankle_model::ParamsError> {
        Ok(Self {
            phys: PhysicalBench::new(params, seed)?,
            bench_time_us: 0,
            run: None,
            boots: 0,
            control_cost: CostRecorder::default(),
            recruitment_cost: CostRecorder::default(),
        })
    }

    /// Bench time, microseconds since the station started.
    pub fn bench_time_us(&self) -> u64 {
        self.bench_time_us
    }

    /// The plant.
    pub fn plant(&self) -> &Plant {
        &self.phys.plant
    }

    /// Whether the firmware said a run is in progress.
    pub fn run_in_progress(&self) -> bool {
        self.run.is_some()
    }

    /// `Boot`: accept the firmware if its plant-link fingerprint is ours;
    /// returns the bench time and the number of earlier boots.
    pub fn boot(&mut self, fingerprint: u64) -> Result<(u64, u32), ErrorCode> {
        if fingerprint != PLANT_LINK_FINGERPRINT {
            return Err(ErrorCode::FingerprintMismatch);
        }
        // A reset MCU sends no `RunEnded`: the run it was in is over.
        self.run = None;
        let previous = self.boots;
        self.boots = self.boots.saturating_add(1);
        Ok((self.bench_time_us, previous))
    }

    /// `Sense`: what the MCU's inputs read now (consumes one force-noise draw).
    pub fn sense(&mut self) -> SensorReadings {
        let encoder_counts = self
            .phys
            .sensors
            .encoder
            .counts(self.phys.plant.angle_rad());
        let force_n = self
            .phys
            .sensors
            .force
            .read_n(self.phys.plant.net_tendon_force_n()) as f32;
        SensorReadings {
            bench_time_us: self.bench_time_us,
            encoder_counts,
            force_n,
            pressure_a_mpa: self.phys.plant.side_pressure_mpa(Side::A) as f32,
            pressure_b_mpa: self.phys.plant.side_pressure_mpa(Side::B) as f32,
        }
    }

    /// `Actuate`: hold the outputs for one period; returns the bench time after it.
    pub fn actuate(&mut self, a: &Actuation) -> u64 {
        let engaged = ankle_firmware::board::first_n_mask(a.recruited_a)
            | (ankle_firmware::board::first_n_mask(a.recruited_b) << 4);
        let inputs = ValveInputs::new(a.valve_mask, engaged);
        self.phys
            .plant
            .advance(f64::from(a.period_us) * 1e-6, &inputs);
        self.bench_time_us += u64::from(a.period_us);
        if self.run.is_some() {
            match a.kind {
                PeriodKind::Control => self.control_cost.push(a.step_instructions),
                PeriodKind::Recruitment => self.recruitment_cost.push(a.step_instructions),
                PeriodKind::Idle => {}
            }
        }
        self.bench_time_us
    }

    /// `RunStarted`: reseed the force noise (so a run does not depend on the
    /// idle time before it) and mark air use and valve switchings.
    pub fn run_started(&mut self) {
        self.phys.sensors.force.reseed(self.phys.seed);
        self.run = Some(RunBook {
            air_at_start_g: self.phys.plant.supply_air_used_g(),
            switches_at_start: self.phys.plant.valve_switch_count(),
        });
        self.control_cost.clear();
        self.recruitment_cost.clear();
    }

    /// `RunEnded`: air and switchings since `RunStarted`, and the firmware's
    /// step cost (all zero without a run).
    pub fn run_ended(&mut self) -> RunReport {
        let plant = match self.run.take() {
            Some(run) => {
                let air_mg = (self.phys.plant.supply_air_used_g() - run.air_at_start_g) * 1e3;
                let switchings = self.phys.plant.valve_switch_count() - run.switches_at_start;
                PlantReport {
                    // `as` saturates and maps NaN to 0.
                    air_used_mg: air_mg.round().max(0.0) as u32,
                    valve_switchings: u32::try_from(switchings).unwrap_or(u32::MAX),
                }
            }
            None => PlantReport {
                air_used_mg: 0,
                valve_switchings: 0,
            },
        };
        RunReport {
            plant,
            control: self.control_cost.summary(),
            recruitment: self.recruitment_cost.summary(),
        }
    }

    /// A host emulator command forwarded by the firmware. The firmware keeps
    /// what belongs to the MCU (`McuReset`, link faults) and refuses
    /// `ResetPlant` while armed; everything physical is done here.
    pub fn emulator(&mut self, cmd: &EmulatorCommand) -> Result<(), ErrorCode> {
        self.phys.command(cmd)
    }
}
