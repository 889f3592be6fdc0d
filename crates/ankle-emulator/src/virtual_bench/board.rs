//! The firmware's [`Board`] over the plant: what the MCU's pins would see.

use ankle_firmware::{Board, Side};
use ankle_model::{Plant, Sensors};

/// One control period's view of the plant through the MCU's peripherals:
/// the encoder and force transducer read the plant's state through the
/// sensor models, the pressure sensors read each side's manifold, and the
/// valve outputs are latched for the plant to apply over the period.
#[derive(Debug)]
pub(crate) struct PlantBoard<'a> {
    pub(crate) plant: &'a Plant,
    pub(crate) sensors: &'a mut Sensors,
    pub(crate) now_us: u64,
    /// Valve masks the firmware set: (side A, side B), bit i = PMA i open.
    pub(crate) valves: (u8, u8),
    /// PMAs the firmware recruited: (n_A, n_B), the first n of each side.
    pub(crate) recruited: (u8, u8),
}

fn model_side(side: Side) -> ankle_model::Side {
    match side {
        Side::A => ankle_model::Side::A,
        Side::B => ankle_model::Side::B,
    }
}

impl Board for PlantBoard<'_> {
    fn set_valves(&mut self, mask_a: u8, mask_b: u8) {
        self.valves = (mask_a & 0x0f, mask_b & 0x0f);
    }

    fn set_recruited(&mut self, n_a: u8, n_b: u8) {
        self.recruited = (n_a, n_b);
    }

    fn encoder_counts(&mut self) -> i32 {
        self.sensors.encoder.counts(self.plant.angle_rad())
    }

    fn force_n(&mut self) -> f32 {
        self.sensors.force.read_n(self.plant.net_tendon_force_n()) as f32
    }

    fn pressure_mpa(&mut self, side: Side) -> f32 {
        self.plant.side_pressure_mpa(model_side(side)) as f32
    }

    fn now_us(&self) -> u64 {
        self.now_us
    }
}
