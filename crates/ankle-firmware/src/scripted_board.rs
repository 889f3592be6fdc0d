//! [`ScriptedBoard`]: the one test double of [`Board`] — the test sets the
//! readings and the clock, the board records what the core commanded. No
//! heap, so it also serves benches and examples (feature `test-double`).

use crate::board::{Board, Side};
use crate::controller::{Controller, StepOutput};

/// A scripted board: readings set by the caller, valves recorded.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ScriptedBoard {
    /// MCU clock, µs.
    pub now_us: u64,
    /// Encoder, counts.
    pub counts: i32,
    /// Force transducer F_A − F_B, N.
    pub force_n: f32,
    /// Side A pressure, MPa gauge.
    pub pressure_a_mpa: f32,
    /// Side B pressure, MPa gauge.
    pub pressure_b_mpa: f32,
    /// Valve masks of the last `set_valves` (side A, side B).
    pub last_valves: Option<(u8, u8)>,
    /// Whether any `set_valves` opened a valve.
    pub any_valve_opened: bool,
    /// Number of `set_valves` calls.
    pub valve_commands: u64,
    /// Recruitment of the last `set_recruited` (n_A, n_B).
    pub recruited: (u8, u8),
}

impl ScriptedBoard {
    /// A board at rest: clock 0, θ = 0, no force, no pressure.
    pub fn new() -> Self {
        Self::default()
    }

    /// Put the encoder at `angle_deg` (rounded to the nearest count).
    pub fn set_angle_deg(&mut self, angle_deg: f32) {
        self.counts = libm::roundf(angle_deg / crate::board::DEG_PER_COUNT) as i32;
    }

    /// The valves of the last period.
    ///
    /// # Panics
    /// If the core never set the valves (no step yet) — a test error.
    pub fn last_valves(&self) -> (u8, u8) {
        self.last_valves.expect("step called")
    }

    /// Advance the clock one 1 ms control period and step the controller.
    pub fn tick(&mut self, ctl: &mut Controller) -> StepOutput {
        self.now_us += 1_000;
        ctl.step(self)
    }
}

impl Board for ScriptedBoard {
    fn set_valves(&mut self, mask_a: u8, mask_b: u8) {
        self.last_valves = Some((mask_a, mask_b));
        self.any_valve_opened |= mask_a != 0 || mask_b != 0;
        self.valve_commands += 1;
    }
    fn set_recruited(&mut self, n_a: u8, n_b: u8) {
        self.recruited = (n_a, n_b);
    }
    fn encoder_counts(&mut self) -> i32 {
        self.counts
    }
    fn force_n(&mut self) -> f32 {
        self.force_n
    }
    fn pressure_mpa(&mut self, side: Side) -> f32 {
        match side {
            Side::A => self.pressure_a_mpa,
            Side::B => self.pressure_b_mpa,
        }
    }
    fn now_us(&self) -> u64 {
        self.now_us
    }
}
