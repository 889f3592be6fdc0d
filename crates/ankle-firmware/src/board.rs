//! The only door to the hardware: valves, encoder, force transducer, pressure
//! sensors and the MCU clock.
//!
//! A board crate (STM32F103 timers, GPIO, ADC) or the emulator's virtual
//! bench implements [`Board`]; the control core never touches anything else.

pub use ankle_protocol::{MAX_PMAS_PER_SIDE, Side};

/// Degrees per encoder count (360 / 10 000 = 0.036°; the protocol's
/// `COUNTS_PER_REV`: 2500 lines in quadrature, count 0 = θ 0, positive
/// counterclockwise).
pub const DEG_PER_COUNT: f32 = 360.0 / ankle_protocol::COUNTS_PER_REV as f32;

/// Hardware access of the control core.
///
/// Every method is called once per control period by
/// [`crate::Controller::step`], in this order: `now_us`, `encoder_counts`,
/// `force_n`, `pressure_mpa(A)`, `pressure_mpa(B)`, then `set_recruited` and
/// `set_valves`.
pub trait Board {
    /// Drive the valves. Bit i of `mask_a` (`mask_b`) = PMA i of side A (B)
    /// connected to the supply; a 0 bit closes the supply and vents that PMA
    /// to atmosphere. Bits 4..7 are always 0.
    fn set_valves(&mut self, mask_a: u8, mask_b: u8);

    /// The PMAs recruited this period: the first `n_a` of side A and the
    /// first `n_b` of side B (called just before [`Board::set_valves`]).
    /// A recruited PMA whose valve is closed is vented but engaged, so it
    /// still resists when stretched (docs/model.md §2); a virtual plant needs
    /// this, a board without a mechanical engagement keeps the default no-op.
    fn set_recruited(&mut self, n_a: u8, n_b: u8) {
        let _ = (n_a, n_b);
    }

    /// Quadrature encoder position, counts (`ankle_protocol::COUNTS_PER_REV` per revolution,
    /// 0 = θ 0, positive = counterclockwise).
    fn encoder_counts(&mut self) -> i32;

    /// Force transducer on the drive: net tendon force F_A − F_B, newtons.
    fn force_n(&mut self) -> f32;

    /// Pressure of `side`'s PMA manifold, MPa gauge.
    fn pressure_mpa(&mut self, side: Side) -> f32;

    /// Free-running MCU clock, microseconds since reset (monotonic).
    fn now_us(&self) -> u64;
}

/// Encoder counts → ankle angle θ, degrees.
pub fn counts_to_deg(counts: i32) -> f32 {
    counts as f32 * DEG_PER_COUNT
}

/// Valve bitmask of the first `n` PMAs of a side (`n` clamped to 4).
pub const fn first_n_mask(n: u8) -> u8 {
    let n = if n > MAX_PMAS_PER_SIDE {
        MAX_PMAS_PER_SIDE
    } else {
        n
    };
    ((1u16 << n) - 1) as u8
}
