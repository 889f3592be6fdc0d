//! The control core's [`Board`] on the PIL bench: the sensor readings the
//! plant sent for this period, the outputs it will receive in `Actuate`.

use ankle_firmware::{Board, Side};
use ankle_protocol::plant_link::SensorReadings;

/// One control period's pins.
#[derive(Debug)]
pub struct PilBoard {
    /// What the inputs read (from `Sense`).
    pub readings: SensorReadings,
    /// Bench time of the MCU's boot: MCU clock = bench time − this.
    pub epoch_bench_us: u64,
    /// Valve masks set by the core: (side A, side B), bit i = PMA i open.
    pub valves: (u8, u8),
    /// PMAs recruited: (n_A, n_B).
    pub recruited: (u8, u8),
}

impl Board for PilBoard {
    fn set_valves(&mut self, mask_a: u8, mask_b: u8) {
        self.valves = (mask_a & 0x0f, mask_b & 0x0f);
    }

    fn set_recruited(&mut self, n_a: u8, n_b: u8) {
        self.recruited = (n_a, n_b);
    }

    fn encoder_counts(&mut self) -> i32 {
        self.readings.encoder_counts
    }

    fn force_n(&mut self) -> f32 {
        self.readings.force_n
    }

    fn pressure_mpa(&mut self, side: Side) -> f32 {
        match side {
            Side::A => self.readings.pressure_a_mpa,
            Side::B => self.readings.pressure_b_mpa,
        }
    }

    fn now_us(&self) -> u64 {
        self.readings.bench_time_us - self.epoch_bench_us
    }
}
