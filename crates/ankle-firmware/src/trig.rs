//! Sine and cosine for the control loop, in fixed-point integer arithmetic.
//!
//! `libm::sinf` / `cosf` evaluate their kernels in `f64`, which the
//! FPU-less Cortex-M3 emulates at 85–125 instructions per operation: one
//! `sinf` takes 1 200–2 100 instructions there, the `sin` + `cos` of one
//! sine-trajectory reference up to 4 300, and even the same polynomials in
//! soft `f32` (55–90 instructions per operation) take 1 900 (measured,
//! `ankle-pil-profile`). Here the argument is taken apart into its
//! mantissa and exponent, reduced by the nearest multiple of π/2 in Q40
//! (|x| ≤ 8 192: n · π/2 with π/2 to 2⁻⁴⁰, within 3 × 10⁻⁹), and the
//! minimax polynomials of Cephes' `sinf` / `cosf` (S. L. Moshier) are
//! evaluated on |r| ≤ π/4 in Q30 with the core's 32 × 32 → 64-bit multiply;
//! the results are rounded to `f32` once. Within 4 × 10⁻⁸ of the true
//! value (tests below). Integer arithmetic is exact, so x86 and the
//! Cortex-M3 give the same bits. |x| < 2⁻¹² gives (x, 1) as `libm` does;
//! |x| > 8 192, ∞ and NaN go to `libm`.

/// Largest |x| reduced here; beyond it `libm` (whose reduction is exact).
const MAX_REDUCED: f32 = 8192.0;
/// Q30 one.
const ONE: i32 = 1 << 30;
/// Cephes' `sinf` coefficients in Q30: −1.666 665 461 1 × 10⁻¹,
/// 8.332 160 873 6 × 10⁻³, −1.951 529 589 1 × 10⁻⁴.
const S1: i32 = -178_956_841;
const S2: i32 = 8_946_590;
const S3: i32 = -209_544;
/// Cephes' `cosf` coefficients in Q30: 4.166 664 568 × 10⁻²,
/// −1.388 731 625 × 10⁻³, 2.443 315 712 × 10⁻⁵.
const C1: i32 = 44_739_220;
const C2: i32 = -1_491_139;
const C3: i32 = 26_235;
/// 2/π in Q30.
const TWO_OVER_PI_Q30: i64 = 683_565_276;
/// π/2 in Q40.
const PIO2_Q40: i64 = 1_727_108_826_179;

/// a · b in Q30.
fn mul(a: i32, b: i32) -> i32 {
    ((i64::from(a) * i64::from(b)) >> 30) as i32
}

/// sin r, r in Q30 with |r| ≤ π/4, z = r².
fn sin_q30(r: i32, z: i32) -> i32 {
    let p = S1 + mul(z, S2 + mul(z, S3));
    r + mul(mul(r, z), p)
}

/// cos r, z = r² in Q30.
fn cos_q30(z: i32) -> i32 {
    let q = C1 + mul(z, C2 + mul(z, C3));
    ONE - (z >> 1) + mul(mul(z, z), q)
}

/// v · 2⁻³⁰ rounded to the nearest `f32` (ties to even), as `v as f32 * 2⁻³⁰`.
fn q30_to_f32(v: i32) -> f32 {
    if v == 0 {
        return 0.0;
    }
    let sign = (v as u32) & 0x8000_0000;
    let a = v.unsigned_abs();
    let lz = a.leading_zeros();
    let norm = a << lz;
    let mut m = norm >> 8;
    let rest = norm & 0xFF;
    if rest > 0x80 || (rest == 0x80 && m & 1 == 1) {
        m += 1;
    }
    // m carries the leading one (2²³; 2²⁴ after rounding up, which the sum
    // carries into the exponent): value = (m / 2²³) · 2^(1 − lz).
    f32::from_bits(sign | (((127 - lz) << 23) + m))
}

/// The reduced argument r = x − n π/2 (Q30, |r| ≤ π/4 + 10⁻⁹) and n mod 4,
/// for 2⁻¹² ≤ |x| ≤ 8 192.
fn reduce(bits: u32) -> (i32, u32) {
    let exponent = ((bits >> 23) & 0xFF) as i32;
    let mantissa = i64::from((bits & 0x007F_FFFF) | 0x0080_0000);
    // x = mantissa · 2^(exponent − 150); in Q40: shift by exponent − 110 (5..=30 here).
    let mut x_q40 = mantissa << (exponent - 110);
    if bits & 0x8000_0000 != 0 {
        x_q40 = -x_q40;
    }
    let x_q16 = x_q40 >> 24;
    let n = (x_q16 * TWO_OVER_PI_Q30 + (1 << 45)) >> 46;
    let r_q40 = x_q40 - n * PIO2_Q40;
    ((r_q40 >> 10) as i32, (n & 3) as u32)
}

/// Whether `x` is outside the range reduced here, ∞ or NaN (on the bits:
/// an integer comparison, not a soft-float one).
fn beyond(bits: u32) -> bool {
    bits & 0x7FFF_FFFF > MAX_REDUCED.to_bits()
}

/// |x| < 2⁻¹²: sin x rounds to x and cos x to 1.
fn tiny(bits: u32) -> bool {
    (bits >> 23) & 0xFF < 115
}

/// (sin x, cos x), x in radians.
pub fn sincos(x: f32) -> (f32, f32) {
    let bits = x.to_bits();
    if tiny(bits) {
        return (x, 1.0);
    }
    if beyond(bits) {
        return libm::sincosf(x);
    }
    let (r, quadrant) = reduce(bits);
    let z = mul(r, r);
    let (s, c) = (sin_q30(r, z), cos_q30(z));
    let (s, c) = match quadrant {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    };
    (q30_to_f32(s), q30_to_f32(c))
}

/// sin x, x in radians.
pub fn sin(x: f32) -> f32 {
    let bits = x.to_bits();
    if tiny(bits) {
        return x;
    }
    if beyond(bits) {
        return libm::sinf(x);
    }
    let (r, quadrant) = reduce(bits);
    let z = mul(r, r);
    q30_to_f32(match quadrant {
        0 => sin_q30(r, z),
        1 => cos_q30(z),
        2 => -sin_q30(r, z),
        _ => -cos_q30(z),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against the `f64` functions of the same `f32` argument on a dense
    /// grid and at the ends of the range: within 4 × 10⁻⁸ absolute (about an
    /// `f32` ulp at 1; `libm`: half of one); `sin`
    /// equals `sincos`'s sine; the `libm` fallbacks beyond.
    #[test]
    fn sin_and_cos_are_within_four_hundred_millionths() {
        let mut worst = 0.0_f64;
        let mut check = |x: f32| {
            let (s, c) = sincos(x);
            let xd = f64::from(x);
            worst = worst
                .max((f64::from(s) - libm::sin(xd)).abs())
                .max((f64::from(c) - libm::cos(xd)).abs());
            assert_eq!(s.to_bits(), sin(x).to_bits(), "{x}");
        };
        let mut x = -100.0_f32;
        while x < 100.0 {
            check(x);
            x += 0.000_37;
        }
        let mut x = 1.0e-4_f32;
        while x < 1.0 {
            check(x);
            check(-x);
            x *= 1.001;
        }
        for x in [
            1000.0_f32,
            4321.5,
            8191.9,
            8192.0,
            -8000.25,
            core::f32::consts::FRAC_PI_4 + 1.0e-4,
            -0.785_5,
            2.45e-4,
        ] {
            check(x);
        }
        assert!(worst < 4e-8, "worst {worst}");
        assert_eq!(sincos(1.0e5), libm::sincosf(1.0e5));
        assert_eq!(sincos(1.0e-5), (1.0e-5, 1.0));
        assert!(sincos(f32::NAN).0.is_nan() && sin(f32::INFINITY).is_nan());
        assert_eq!(sincos(0.0), (0.0, 1.0));
    }

    /// The Q30 → `f32` conversion is `as f32` (correctly rounded) times 2⁻³⁰.
    #[test]
    fn q30_conversion_rounds_like_the_cast() {
        let mut v: i64 = 1;
        while v < i64::from(i32::MAX) {
            for w in [v, v + 1, v + 127, v + 128, v + 129, -v, -v - 128] {
                let w = w.clamp(i64::from(i32::MIN), i64::from(i32::MAX)) as i32;
                let expected = w as f32 * (1.0 / 1_073_741_824.0);
                assert_eq!(q30_to_f32(w).to_bits(), expected.to_bits(), "{w}");
            }
            v = v * 3 / 2 + 1;
        }
        assert_eq!(q30_to_f32(0), 0.0);
        assert_eq!(q30_to_f32(ONE), 1.0);
        assert_eq!(q30_to_f32(-ONE), -1.0);
        assert_eq!(q30_to_f32(0x7FFF_FFC0), 2.0);
    }
}
