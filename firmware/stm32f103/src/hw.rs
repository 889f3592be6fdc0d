//! Register-level pieces embassy-stm32 0.4 does not offer for the F1, and the
//! e-stop path: the only `unsafe` of this binary lives here.
//!
//! * Valves: one write to `GPIOB.BSRR` sets all eight outputs at once
//!   (PB12..PB15 = side A PMA 0..3, PB8..PB11 = side B PMA 0..3; high = valve
//!   open to supply).
//! * E-stop: PB1 (active low, pull-up: a broken wire also stops) on EXTI1 at
//!   the highest priority. Its handler writes `GPIOB.BRR` (every valve closed,
//!   PMAs vented) and latches [`ESTOP`]; while the latch is set,
//!   [`set_valves`] drives nothing but the safe state. No other software is
//!   involved between the contact opening and the valves closing.
//! * ADC: embassy-stm32's F1 driver reads one channel per call and has no
//!   DMA; here ADC1 scans IN2, IN3, IN4 (pressure A, pressure B, force)
//!   continuously and DMA1 channel 1 writes them, circularly, into
//!   [`ADC_BUF`]; the control tick reads the newest values without waiting.

#![allow(unsafe_code)]

use core::sync::atomic::{AtomicBool, Ordering};

use embassy_stm32::pac;
use embassy_stm32::pac::interrupt;

/// Valve outputs on GPIOB: side A PMA i = PB(12 + i), side B PMA i = PB(8 + i).
pub const VALVE_PINS_MASK: u32 = 0xFF00;

/// Set by the e-stop interrupt; cleared only by [`estop_release`].
pub static ESTOP: AtomicBool = AtomicBool::new(false);

/// The ADC scan's destination: `[pressure A, pressure B, force]`, 12-bit raw.
static mut ADC_BUF: [u16; 3] = [0; 3];

/// Drive the valves: bit i of `mask_a` / `mask_b` = PMA i of that side open.
/// While the e-stop is latched every valve is closed whatever the masks say.
pub fn set_valves(mask_a: u8, mask_b: u8) {
    let open = if ESTOP.load(Ordering::Acquire) {
        0
    } else {
        (u32::from(mask_a & 0x0f) << 12) | (u32::from(mask_b & 0x0f) << 8)
    };
    let close = VALVE_PINS_MASK & !open;
    // BSRR: low half sets, high half resets; one store changes all eight pins.
    pac::GPIOB
        .bsrr()
        .write_value(pac::gpio::regs::Bsrr(open | (close << 16)));
}

/// Whether the e-stop input is released (PB1 high) right now.
pub fn estop_input_released() -> bool {
    pac::GPIOB.idr().read().idr(1) == pac::gpio::vals::Idr::HIGH
}

/// Clear the latch (the host's `EStopReset`), only if the contact is closed again.
pub fn estop_release() -> bool {
    if estop_input_released() {
        ESTOP.store(false, Ordering::Release);
        true
    } else {
        false
    }
}

/// EXTI1 on PB1, falling edge, highest priority. PB1 must already be an
/// input with pull-up (done by `main`).
pub fn estop_init(nvic: &mut cortex_m::peripheral::NVIC) {
    pac::RCC.apb2enr().modify(|w| w.set_afioen(true));
    // EXTICR1, field 1 = port B.
    pac::AFIO.exticr(0).modify(|w| w.set_exti(1, 1));
    pac::EXTI.ftsr(0).modify(|w| w.set_line(1, true));
    pac::EXTI.imr(0).modify(|w| w.set_line(1, true));
    if !estop_input_released() {
        ESTOP.store(true, Ordering::Release);
    }
    // SAFETY: priority 0 (highest) for the e-stop; no priority-based critical
    // sections are in use, and the handler touches only atomics and BRR.
    unsafe {
        nvic.set_priority(pac::Interrupt::EXTI1, 0);
        cortex_m::peripheral::NVIC::unmask(pac::Interrupt::EXTI1);
    }
}

#[interrupt]
fn EXTI1() {
    // Safe state first: every valve closed (supply shut, PMAs vented).
    pac::GPIOB
        .brr()
        .write_value(pac::gpio::regs::Brr(VALVE_PINS_MASK));
    ESTOP.store(true, Ordering::Release);
    pac::EXTI.pr(0).write(|w| w.set_line(1, true));
}

/// ADC1 continuous scan of IN2, IN3, IN4 into [`ADC_BUF`] by DMA1 channel 1.
/// Call after `embassy_stm32::adc::Adc::new(ADC1)` (clock, power-on and
/// calibration), with that driver forgotten.
pub fn adc_dma_start() {
    pac::RCC.ahbenr().modify(|w| w.set_dma1en(true));
    let adc = pac::ADC1;
    let ch = pac::DMA1.ch(0);
    ch.cr().write(|w| w.set_en(false));
    ch.par().write_value(adc.dr().as_ptr() as u32);
    ch.mar().write_value(&raw mut ADC_BUF as u32);
    ch.ndtr().write(|w| w.set_ndt(3));
    ch.cr().write(|w| {
        w.set_dir(pac::bdma::vals::Dir::FROM_PERIPHERAL);
        w.set_circ(true);
        w.set_minc(true);
        w.set_psize(pac::bdma::vals::Size::BITS16);
        w.set_msize(pac::bdma::vals::Size::BITS16);
        w.set_pl(pac::bdma::vals::Pl::HIGH);
        w.set_en(true);
    });
    // 3 channels, sequence IN2, IN3, IN4, 71.5 cycles each (12 MHz ADC clock:
    // 7 µs per channel, a full scan every 21 µs).
    adc.sqr1().modify(|w| w.set_l(2));
    adc.sqr3().modify(|w| {
        w.set_sq(0, 2);
        w.set_sq(1, 3);
        w.set_sq(2, 4);
    });
    adc.smpr2().modify(|w| {
        for n in 2..=4 {
            w.set_smp(n, pac::adc::vals::SampleTime::CYCLES71_5);
        }
    });
    adc.cr1().modify(|w| w.set_scan(true));
    adc.cr2().modify(|w| {
        w.set_cont(true);
        w.set_dma(true);
        w.set_exttrig(true);
        w.set_extsel(7); // SWSTART
    });
    adc.cr2().modify(|w| w.set_swstart(true));
}

/// The newest scan: `[pressure A, pressure B, force]`, 12-bit raw.
pub fn adc_latest() -> [u16; 3] {
    let p = &raw const ADC_BUF;
    // SAFETY: DMA writes whole half-words; a volatile read sees each value
    // either before or after its update, never torn.
    unsafe {
        [
            core::ptr::read_volatile(&raw const (*p)[0]),
            core::ptr::read_volatile(&raw const (*p)[1]),
            core::ptr::read_volatile(&raw const (*p)[2]),
        ]
    }
}
