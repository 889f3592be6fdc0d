//! The physical side of an emulated bench — the plant, its sensors, and
//! what a host's emulator command does to them — shared by the virtual
//! bench (`virtual_bench`: the firmware core in this process) and the PIL
//! plant station (`plant_link`: the firmware on QEMU). What belongs to the
//! MCU (its reset, its UART's corrupted or dropped frames) stays with each
//! bench; this is everything a real rig's air, valves and sensors would do.

use ankle_model::{ParamsError, Plant, PlantParams, Sensors, ValveFault};
use ankle_protocol as proto;
use ankle_protocol::{EmulatorCommand, ErrorCode, FaultInjection};

/// The plant at its current parameters, the parameters without injected
/// faults, the sensors and their seed.
#[derive(Debug, Clone)]
pub struct PhysicalBench {
    /// The plant (with any injected faults).
    pub plant: Plant,
    /// The plant parameters without injected faults (load and disturbance
    /// as last set by `SetPlant`).
    pub base_params: PlantParams,
    /// Encoder, force transducer, pressure sensors.
    pub sensors: Sensors,
    /// Seed of the sensors' noise.
    pub seed: u64,
}

impl PhysicalBench {
    /// A plant at rest with `params`, force noise seeded with `seed`.
    pub fn new(params: PlantParams, seed: u64) -> Result<Self, ParamsError> {
        Ok(Self {
            plant: Plant::new(params)?,
            base_params: params,
            sensors: Sensors::new(&params.sensors, seed)?,
            seed,
        })
    }

    /// `SetPlant` and `InjectFault` on the physical side (`ResetPlant` is
    /// [`Self::reset`], which each bench sequences with its own answer).
    /// An MCU fault (`McuReset`, corrupted or dropped frames) is not
    /// physical: `Unsupported` here.
    pub fn command(&mut self, cmd: &EmulatorCommand) -> Result<(), ErrorCode> {
        match *cmd {
            EmulatorCommand::SetPlant {
                load_kg,
                disturbance_nm,
            } => self.set_plant(f64::from(load_kg), f64::from(disturbance_nm)),
            EmulatorCommand::ResetPlant { seed } => self.reset(seed),
            EmulatorCommand::InjectFault(fault) => self.inject(fault),
        }
    }

    /// New load mass and disturbance torque, kept as the base for later
    /// resets; `BadConfig` if the plant refuses them.
    pub fn set_plant(&mut self, load_kg: f64, disturbance_nm: f64) -> Result<(), ErrorCode> {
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

    /// Plant back to rest at θ = 0 with the base parameters (plant and
    /// sensor faults cleared), sensors reseeded with `seed`. Nothing changes
    /// when it fails.
    pub fn reset(&mut self, seed: u64) -> Result<(), ErrorCode> {
        let plant = Plant::new(self.base_params).map_err(|_| ErrorCode::BadConfig)?;
        let sensors =
            Sensors::new(&self.base_params.sensors, seed).map_err(|_| ErrorCode::BadConfig)?;
        self.plant = plant;
        self.sensors = sensors;
        self.seed = seed;
        Ok(())
    }

    /// A physical fault: a stuck valve, a leaking PMA, an encoder glitch, a
    /// frozen force transducer, or all of them cleared.
    pub fn inject(&mut self, fault: FaultInjection) -> Result<(), ErrorCode> {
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
            FaultInjection::ClearFaults => self.clear_faults()?,
            FaultInjection::McuReset
            | FaultInjection::CorruptFrames { .. }
            | FaultInjection::DropFrames { .. } => return Err(ErrorCode::Unsupported),
        }
        Ok(())
    }

    /// The plant's and the sensors' injected faults cleared.
    pub fn clear_faults(&mut self) -> Result<(), ErrorCode> {
        let mut params = *self.plant.params();
        params.faults = self.base_params.faults;
        self.plant
            .set_params(params)
            .map_err(|_| ErrorCode::BadConfig)?;
        self.sensors.encoder.set_glitch_offset_counts(0);
        self.sensors.force.set_frozen(false);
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
