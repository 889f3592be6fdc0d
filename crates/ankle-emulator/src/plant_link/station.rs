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

use ankle_model::{Plant, PlantParams, Sensors, Side, ValveFault, ValveInputs};
use ankle_protocol as proto;
use ankle_protocol::plant_link::{
    Actuation, PLANT_LINK_FINGERPRINT, PeriodKind, RunReport, SensorReadings,
};
use ankle_protocol::{EmulatorCommand, ErrorCode, FaultInjection, PlantReport};

use super::cost::CostRecorder;

/// Book-keeping of the run in progress.
#[derive(Debug, Clone, Copy)]
struct RunBook {
    air_at_start_g: f64,
    switches_at_start: u64,
}

/// The plant, its sensors and the bench clock.
#[derive(Debug, Clone)]
pub struct Station {
    plant: Plant,
    /// Plant parameters without injected faults (load and disturbance as
    /// last set by `SetPlant`).
    base_params: PlantParams,
    sensors: Sensors,
    seed: u64,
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
            plant: Plant::new(params)?,
            base_params: params,
            sensors: Sensors::new(&params.sensors, seed)?,
            seed,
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
        &self.plant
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
        let encoder_counts = self.sensors.encoder.counts(self.plant.angle_rad());
        let force_n = self.sensors.force.read_n(self.plant.net_tendon_force_n()) as f32;
        SensorReadings {
            bench_time_us: self.bench_time_us,
            encoder_counts,
            force_n,
            pressure_a_mpa: self.plant.side_pressure_mpa(Side::A) as f32,
            pressure_b_mpa: self.plant.side_pressure_mpa(Side::B) as f32,
        }
    }

    /// `Actuate`: hold the outputs for one period; returns the bench time after it.
    pub fn actuate(&mut self, a: &Actuation) -> u64 {
        let engaged = ankle_firmware::board::first_n_mask(a.recruited_a)
            | (ankle_firmware::board::first_n_mask(a.recruited_b) << 4);
        let inputs = ValveInputs::new(a.valve_mask, engaged);
        self.plant.advance(f64::from(a.period_us) * 1e-6, &inputs);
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
        self.sensors.force.reseed(self.seed);
        self.run = Some(RunBook {
            air_at_start_g: self.plant.supply_air_used_g(),
            switches_at_start: self.plant.valve_switch_count(),
        });
        self.control_cost.clear();
        self.recruitment_cost.clear();
    }

    /// `RunEnded`: air and switchings since `RunStarted`, and the firmware's
    /// step cost (all zero without a run).
    pub fn run_ended(&mut self) -> RunReport {
        let plant = match self.run.take() {
            Some(run) => {
                let air_mg = (self.plant.supply_air_used_g() - run.air_at_start_g) * 1e3;
                let switchings = self.plant.valve_switch_count() - run.switches_at_start;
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
        match *cmd {
            EmulatorCommand::SetPlant {
                load_kg,
                disturbance_nm,
            } => self.set_plant(f64::from(load_kg), f64::from(disturbance_nm)),
            EmulatorCommand::ResetPlant { seed } => self.reset_plant(seed),
            EmulatorCommand::InjectFault(fault) => self.inject(fault),
        }
    }

    fn set_plant(&mut self, load_kg: f64, disturbance_nm: f64) -> Result<(), ErrorCode> {
        let mut base = self.base_params;
        base.ankle.load_mass_kg = load_kg;
        base.ankle.disturbance_nm = disturbance_nm;
        base.validate().map_err(|_| ErrorCode::BadConfig)?;
        let mut params = *self.plant.params();
        params.ankle.load_mass_kg = load_kg;
        params.ankle.disturbance_nm = disturbance_nm;
        self.plant
            .set_params(params)
            .map_err(|_| ErrorCode::BadConfig)?;
        self.base_params = base;
        Ok(())
    }

    /// Plant back to rest at θ = 0 with the base parameters (plant and sensor
    /// faults cleared), sensors reseeded.
    fn reset_plant(&mut self, seed: u64) -> Result<(), ErrorCode> {
        let plant = Plant::new(self.base_params).map_err(|_| ErrorCode::BadConfig)?;
        let sensors =
            Sensors::new(&self.base_params.sensors, seed).map_err(|_| ErrorCode::BadConfig)?;
        self.plant = plant;
        self.sensors = sensors;
        self.seed = seed;
        Ok(())
    }

    fn inject(&mut self, fault: FaultInjection) -> Result<(), ErrorCode> {
        match fault {
            FaultInjection::StuckValve { side, index, open } => {
                let slot = self.pma_slot(side, index)?;
                let mut params = *self.plant.params();
                params.faults.valve_faults[slot.0][slot.1] = if open {
                    ValveFault::StuckOpen
                } else {
                    ValveFault::StuckClosed
                };
                self.plant
                    .set_params(params)
                    .map_err(|_| ErrorCode::BadConfig)?;
            }
            FaultInjection::LeakingPma {
                side,
                index,
                leak_orifice_mm,
            } => {
                let slot = self.pma_slot(side, index)?;
                let mut params = *self.plant.params();
                params.faults.leak_diameter_mm[slot.0][slot.1] = f64::from(leak_orifice_mm);
                self.plant
                    .set_params(params)
                    .map_err(|_| ErrorCode::BadConfig)?;
            }
            FaultInjection::EncoderGlitch { counts } => {
                let offset = self
                    .sensors
                    .encoder
                    .glitch_offset_counts()
                    .saturating_add(counts);
                self.sensors.encoder.set_glitch_offset_counts(offset);
            }
            FaultInjection::FrozenForceSensor => self.sensors.force.set_frozen(true),
            FaultInjection::ClearFaults => {
                let mut params = *self.plant.params();
                params.faults = self.base_params.faults;
                self.plant
                    .set_params(params)
                    .map_err(|_| ErrorCode::BadConfig)?;
                self.sensors.encoder.set_glitch_offset_counts(0);
                self.sensors.force.set_frozen(false);
            }
            // The MCU's own business (its reset, its UART): never forwarded.
            FaultInjection::McuReset
            | FaultInjection::CorruptFrames { .. }
            | FaultInjection::DropFrames { .. } => return Err(ErrorCode::Unsupported),
        }
        Ok(())
    }

    /// `[side][pma]` indices of a mounted PMA, or `BadConfig`.
    fn pma_slot(&self, side: proto::Side, index: u8) -> Result<(usize, usize), ErrorCode> {
        let pma = usize::from(index);
        if pma >= self.plant.params().pmas_per_side {
            return Err(ErrorCode::BadConfig);
        }
        let side = match side {
            proto::Side::A => 0,
            proto::Side::B => 1,
        };
        Ok((side, pma))
    }
}
