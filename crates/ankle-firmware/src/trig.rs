//! Sine and cosine in `f32` arithmetic for the control loop.
//!
//! `libm::sinf` / `cosf` evaluate their kernels in `f64`, which the
//! FPU-less Cortex-M3 emulates at 85–125 instructions per operation: a
//! `sinf` takes 1 200–2 100 instructions there, a `sin` + `cos` pair of the
//! sine trajectory up to 4 300 (measured, `ankle-pil-profile`). These work
//! in `f32` only: reduction to |r| ≤ π/4 by the nearest multiple of π/2
//! (Cody–Waite, π/2 in three parts, so the reduction is exact for the
//! quadrants used here) and the minimax polynomials of Cephes' `sinf` /
//! `cosf` (S. L. Moshier): within 2 × 10⁻⁷ of the true value for
//! |x| ≤ 8 192 (tests below), where `libm` takes over. Plain `f32`
//! multiplications and additions (no `mul_add`), so x86 and the Cortex-M3
//! give the same bits.

use core::f32::consts::{FRAC_2_PI, FRAC_PI_4};

/// Largest |x| reduced here; beyond it `libm` (whose reduction is exact).
const MAX_REDUCED: f32 = 8192.0;
/// π/2 in three parts: the first two with few significant bits (products
/// with a quadrant count below 2¹² are exact), the third the rest.
const PIO2_1: f32 = 1.570_312_5;
const PIO2_2: f32 = 4.837_513e-4;
const PIO2_3: f32 = 7.549_79e-8;
/// 1.5 · 2²³: adding and subtracting it rounds to an integer (ties to even).
const ROUND_MAGIC: f32 = 12_582_912.0;

/// sin r for |r| ≤ π/4 (Cephes' `sinf` polynomial).
fn sin_kernel(r: f32, z: f32) -> f32 {
    ((-1.951_529_6e-4 * z + 8.332_161e-3) * z - 1.666_665_5e-1) * z * r + r
}

/// cos r for |r| ≤ π/4, z = r² (Cephes' `cosf` polynomial).
fn cos_kernel(z: f32) -> f32 {
    let y = ((2.443_315_7e-5 * z - 1.388_731_6e-3) * z + 4.166_664_6e-2) * z * z;
    y - 0.5 * z + 1.0
}

/// x − n π/2 with n the nearest integer to 2x/π, and n mod 4.
fn reduce(x: f32) -> (f32, u32) {
    let shifted = x * FRAC_2_PI + ROUND_MAGIC;
    let quadrant = shifted.to_bits() & 3;
    let n = shifted - ROUND_MAGIC;
    let r = ((x - n * PIO2_1) - n * PIO2_2) - n * PIO2_3;
    (r, quadrant)
}

/// (sin x, cos x), x in radians.
pub fn sincos(x: f32) -> (f32, f32) {
    if x.abs() <= FRAC_PI_4 {
        let z = x * x;
        return (sin_kernel(x, z), cos_kernel(z));
    }
    if !(x.abs() <= MAX_REDUCED) {
        return libm::sincosf(x);
    }
    let (r, quadrant) = reduce(x);
    let z = r * r;
    let (s, c) = (sin_kernel(r, z), cos_kernel(z));
    match quadrant {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// sin x, x in radians.
pub fn sin(x: f32) -> f32 {
    if x.abs() <= FRAC_PI_4 {
        return sin_kernel(x, x * x);
    }
    if !(x.abs() <= MAX_REDUCED) {
        return libm::sinf(x);
    }
    let (r, quadrant) = reduce(x);
    let z = r * r;
    match quadrant {
        0 => sin_kernel(r, z),
        1 => cos_kernel(z),
        2 => -sin_kernel(r, z),
        _ => -cos_kernel(z),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against the correctly rounded `f64` functions (of the same `f32`
    /// argument) on a dense grid: within 2 × 10⁻⁷ absolute up to 8 192 rad,
    /// the `libm` fallback beyond; `sin` equals `sincos`'s sine.
    #[test]
    fn sin_and_cos_are_within_two_tenths_of_a_millionth() {
        let mut worst = 0.0_f64;
        let mut x = -100.0_f32;
        while x < 100.0 {
            let (s, c) = sincos(x);
            let xd = f64::from(x);
            worst = worst
                .max((f64::from(s) - libm::sin(xd)).abs())
                .max((f64::from(c) - libm::cos(xd)).abs());
            assert_eq!(s.to_bits(), sin(x).to_bits(), "{x}");
            x += 0.000_37;
        }
        for x in [1000.0_f32, 4321.5, 8191.9, -8000.25, 0.785, -0.786] {
            let (s, c) = sincos(x);
            let xd = f64::from(x);
            worst = worst
                .max((f64::from(s) - libm::sin(xd)).abs())
                .max((f64::from(c) - libm::cos(xd)).abs());
        }
        assert!(worst < 2e-7, "worst {worst}");
        assert_eq!(sincos(1.0e5), libm::sincosf(1.0e5));
        assert!(sincos(f32::NAN).0.is_nan() && sin(f32::INFINITY).is_nan());
        assert_eq!(sincos(0.0), (0.0, 1.0));
    }
}
