//! The control core's [`Board`] on the STM32F103C8: TIM4 quadrature counter,
//! ADC1 scan by DMA, valve outputs on GPIOB, the embassy time driver's
//! microsecond clock (TIM2).

use ankle_firmware::{Board, Side};
use embassy_stm32::peripherals::TIM4;
use embassy_stm32::timer::qei::Qei;

use crate::hw;

/// Full scale of the 12-bit ADC.
const ADC_FULL_SCALE: f32 = 4095.0;
/// Pressure transducers: 0..1 MPa gauge → 0..3.3 V (ratiometric).
const PRESSURE_FULL_SCALE_MPA: f32 = 1.0;
/// Force transducer amplifier: −500..+500 N → 0..3.3 V, 0 N at mid-scale.
const FORCE_FULL_SCALE_N: f32 = 500.0;

/// The bench's sensors and valves as the control core sees them.
pub struct StmBoard<'d> {
    qei: Qei<'d, TIM4>,
    last_raw: u16,
    counts: i32,
}

impl core::fmt::Debug for StmBoard<'_> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("StmBoard")
            .field("counts", &self.counts)
            .finish_non_exhaustive()
    }
}

impl<'d> StmBoard<'d> {
    /// The board with the encoder counter at its present value as θ = 0.
    pub fn new(qei: Qei<'d, TIM4>) -> Self {
        let last_raw = qei.count();
        Self {
            qei,
            last_raw,
            counts: 0,
        }
    }
}

impl Board for StmBoard<'_> {
    fn set_valves(&mut self, mask_a: u8, mask_b: u8) {
        hw::set_valves(mask_a, mask_b);
    }

    fn encoder_counts(&mut self) -> i32 {
        // The 16-bit counter wraps every 6.5 revolutions; the shaft moves at
        // most a few counts per 1 ms period, so the signed 16-bit difference
        // extends it to 32 bits.
        let raw = self.qei.count();
        let delta = raw.wrapping_sub(self.last_raw) as i16;
        self.last_raw = raw;
        self.counts = self.counts.wrapping_add(i32::from(delta));
        self.counts
    }

    fn force_n(&mut self) -> f32 {
        let raw = f32::from(hw::adc_latest()[2]);
        (raw / ADC_FULL_SCALE * 2.0 - 1.0) * FORCE_FULL_SCALE_N
    }

    fn pressure_mpa(&mut self, side: Side) -> f32 {
        let adc = hw::adc_latest();
        let raw = match side {
            Side::A => adc[0],
            Side::B => adc[1],
        };
        f32::from(raw) / ADC_FULL_SCALE * PRESSURE_FULL_SCALE_MPA
    }

    fn now_us(&self) -> u64 {
        embassy_time::Instant::now().as_micros()
    }
}
