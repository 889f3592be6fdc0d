//! The subsonic factor of eq 23, ψ(r) = √(r^(2/k) − r^((k+1)/k)) for the
//! pressure ratio r = p_o/p_i ∈ [p_cr, 1], without a `powf` per call.
//!
//! ψ(r) = √(1 − r) · G(r) with G(r) = r^(1/k) √((1 − r^((k−1)/k)) / (1 − r)),
//! which is analytic on [½, 1] (its only singularity is r = 0; at r = 1 the
//! quotient tends to (k−1)/k). G is tabulated once, from `exp`, `ln_1p` and
//! `expm1` (no cancellation near r = 1), as 32 pieces of width 1/64 over
//! [½, 1], each a degree-7 Chebyshev interpolant written as a polynomial in
//! the piece's local t ∈ [−1, 1]. Its relative error is a few 1e−16 (see
//! the tests); the direct formula loses more than that near r = 1, where
//! r^(2/k) − r^((k+1)/k) cancels.

use std::sync::OnceLock;

use crate::consts::ADIABATIC_INDEX;

/// Lower end of the table; below p_cr = 0.528, so the choked test's rounding
/// never leaves it.
const RATIO_MIN: f64 = 0.5;
/// Pieces per unit of r (the piece width is 1/64, so r ↦ (piece, t) is exact).
const PIECES_PER_UNIT: f64 = 64.0;
/// Number of pieces over [½, 1].
const PIECES: usize = 32;
/// Coefficients per piece (degree 7).
const TERMS: usize = 8;
/// Chebyshev nodes per piece for the fit (the series is cut at `TERMS`).
const NODES: usize = 16;

/// Monomial coefficients in t of G on each piece.
struct Table {
    coefficients: [[f64; TERMS]; PIECES],
}

static TABLE: OnceLock<Table> = OnceLock::new();

/// G(r) = r^(1/k) √((1 − r^((k−1)/k)) / (1 − r)) for r ∈ (0, 1), accurately.
fn g_exact(ratio: f64) -> f64 {
    let k = ADIABATIC_INDEX;
    let x = 1.0 - ratio;
    let ln_r = (-x).ln_1p();
    let quotient = -(((k - 1.0) / k) * ln_r).exp_m1() / x;
    (ln_r / k).exp() * quotient.sqrt()
}

/// Chebyshev series of G on [lo, lo + width] (NODES nodes, first TERMS
/// coefficients), converted to monomials in t.
fn fit_piece(lo: f64, width: f64) -> [f64; TERMS] {
    let half = 0.5 * width;
    let mid = lo + half;
    let values: Vec<f64> = (0..NODES)
        .map(|j| {
            let t = (core::f64::consts::PI * (j as f64 + 0.5) / NODES as f64).cos();
            g_exact(mid + half * t)
        })
        .collect();
    let mut chebyshev = [0.0; TERMS];
    for (i, c) in chebyshev.iter_mut().enumerate() {
        let sum: f64 = values
            .iter()
            .enumerate()
            .map(|(j, v)| {
                v * (core::f64::consts::PI * i as f64 * (j as f64 + 0.5) / NODES as f64).cos()
            })
            .sum();
        *c = 2.0 * sum / NODES as f64;
    }
    chebyshev[0] *= 0.5;
    // T_{n+1} = 2t T_n − T_{n−1}, as monomial coefficient vectors.
    let mut monomial = [0.0; TERMS];
    let mut previous = [0.0; TERMS];
    let mut current = [0.0; TERMS];
    previous[0] = 1.0; // T0
    current[1] = 1.0; // T1
    for (n, &c) in chebyshev.iter().enumerate() {
        let basis = match n {
            0 => previous,
            1 => current,
            _ => {
                let mut next = [0.0; TERMS];
                for p in 0..TERMS {
                    let shifted = if p > 0 { 2.0 * current[p - 1] } else { 0.0 };
                    next[p] = shifted - previous[p];
                }
                previous = current;
                current = next;
                next
            }
        };
        for (m, b) in monomial.iter_mut().zip(basis) {
            *m += c * b;
        }
    }
    monomial
}

fn table() -> &'static Table {
    TABLE.get_or_init(|| {
        let width = 1.0 / PIECES_PER_UNIT;
        let mut coefficients = [[0.0; TERMS]; PIECES];
        for (i, piece) in coefficients.iter_mut().enumerate() {
            *piece = fit_piece(RATIO_MIN + i as f64 * width, width);
        }
        Table { coefficients }
    })
}

/// ψ(r) = √(r^(2/k) − r^((k+1)/k)) of eq 23's subsonic branch, for
/// r = p_o/p_i; the table for r ∈ [½, 1], the direct formula below ½ (the
/// choked branch takes those) and 0 for r ≥ 1.
#[inline]
pub(crate) fn subsonic_psi(ratio: f64) -> f64 {
    if ratio >= 1.0 {
        return 0.0;
    }
    if ratio < RATIO_MIN {
        let root = ratio.max(0.0).powf(1.0 / ADIABATIC_INDEX);
        return (root * root - ratio * root).max(0.0).sqrt();
    }
    let scaled = (ratio - RATIO_MIN) * PIECES_PER_UNIT; // exact
    let piece = (scaled as usize).min(PIECES - 1);
    let t = 2.0 * (scaled - piece as f64) - 1.0; // exact, in [−1, 1)
    let c = &table().coefficients[piece];
    // Estrin's scheme: three levels instead of seven dependent steps.
    let t2 = t * t;
    let t4 = t2 * t2;
    let low = (c[0] + c[1] * t) + t2 * (c[2] + c[3] * t);
    let high = (c[4] + c[5] * t) + t2 * (c[6] + c[7] * t);
    (1.0 - ratio).sqrt() * (low + t4 * high)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ψ by the direct formula of eq 23.
    fn psi_direct(ratio: f64) -> f64 {
        let root = ratio.powf(1.0 / ADIABATIC_INDEX);
        (root * root - ratio * root).max(0.0).sqrt()
    }

    /// On a dense grid over [½, 1) that includes every piece boundary, G is
    /// reproduced to 3e−15 (a few ulp), and over [p_cr, 1) ψ agrees with the
    /// direct formula to within that formula's own rounding: its bracket
    /// r^(2/k) − r^((k+1)/k) ≈ (k−1)/k (1 − r) cancels, so the allowed gap is
    /// 3e−15 + 2e−15 / (1 − r) relative (1e−14 at r = 0.8, 2e−12 at 0.999).
    #[test]
    fn table_matches_the_direct_formula() {
        let mut worst_g = 0.0_f64;
        for i in 0..=200_000 {
            let r = 0.5 + 0.5 * i as f64 / 200_000.0;
            if r >= 1.0 {
                continue;
            }
            let psi = subsonic_psi(r);
            let g = psi / (1.0 - r).sqrt();
            worst_g = worst_g.max((g - g_exact(r)).abs() / g_exact(r));
            if r >= 0.528 {
                let direct = psi_direct(r);
                let allowed = 3e-15 + 2e-15 / (1.0 - r);
                assert!(
                    (psi - direct).abs() / direct < allowed,
                    "r = {r}: {psi} vs {direct}"
                );
            }
        }
        assert!(worst_g < 3e-15, "G: {worst_g}");
    }

    /// ψ(1) = 0, ψ → 0 like √((k−1)/k (1 − r)) as r → 1, and the branch
    /// below the table is the direct formula.
    #[test]
    fn edges_of_the_table() {
        assert_eq!(subsonic_psi(1.0), 0.0);
        let r = 1.0 - 1e-9;
        let expected = ((ADIABATIC_INDEX - 1.0) / ADIABATIC_INDEX * (1.0 - r)).sqrt();
        assert!((subsonic_psi(r) - expected).abs() / expected < 1e-8);
        assert_eq!(subsonic_psi(0.3), psi_direct(0.3));
    }
}
