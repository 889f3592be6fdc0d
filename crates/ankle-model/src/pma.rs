//! The pneumatic muscle actuator (PMA): static force (eq 13, Table 1) and
//! chamber volume (eq 21).

use serde::{Deserialize, Serialize};

use crate::consts::{M_PER_MM, MM_PER_M};

/// Fitted coefficients of the PMA static force model, eq 13 with Table 1.
///
/// F(ε, p) = a(ε) p + b(ε), a(ε) = a2 + a1 ε + a0 ε²,
/// b(ε) = b4 + b3 ε + b2 ε² + b1 ε³ + b0 ε⁴, with ε in mm, p in MPa gauge and
/// F in N. The coefficient names follow the paper (the index is *not* the
/// power of ε); their units are implied by those of ε, p and F.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PmaForceCoefficients {
    /// a0, N/(MPa mm²).
    pub a0: f64,
    /// a1, N/(MPa mm).
    pub a1: f64,
    /// a2, N/MPa.
    pub a2: f64,
    /// b0, N/mm⁴.
    pub b0: f64,
    /// b1, N/mm³.
    pub b1: f64,
    /// b2, N/mm².
    pub b2: f64,
    /// b3, N/mm.
    pub b3: f64,
    /// b4, N.
    pub b4: f64,
}

impl PmaForceCoefficients {
    /// Table 1 of the paper (D0 = 12.5 mm, L0 = 200 mm).
    pub const PAPER_TABLE_1: Self = Self {
        a0: -0.057,
        a1: -7.247,
        a2: 355.3,
        b0: 1.75e-5,
        b1: -0.00231,
        b2: 0.132,
        b3: -2.428,
        b4: -9.032,
    };

    /// a(ε) of eq 13, N/MPa, for a contraction in mm.
    pub fn pressure_gain_n_per_mpa(&self, contraction_mm: f64) -> f64 {
        let e = contraction_mm;
        self.a2 + e * (self.a1 + e * self.a0)
    }

    /// b(ε) of eq 13, N: the force of the PMA at 0 MPa gauge (negative when
    /// it is contracted past its rest length, positive when stretched).
    pub fn elastic_force_n(&self, contraction_mm: f64) -> f64 {
        let e = contraction_mm;
        self.b4 + e * (self.b3 + e * (self.b2 + e * (self.b1 + e * self.b0)))
    }

    /// F(ε, p) = a(ε) p + b(ε) of eq 13, N, clamped at ≥ 0 (a PMA cannot push).
    ///
    /// With `pressure_mpa` = 0 (an exhausted PMA) this is max(0, b(ε)).
    pub fn force_n(&self, contraction_mm: f64, pressure_mpa: f64) -> f64 {
        let raw = self.pressure_gain_n_per_mpa(contraction_mm) * pressure_mpa
            + self.elastic_force_n(contraction_mm);
        raw.max(0.0)
    }
}

/// Geometry of one PMA chamber as an ideal braided cylinder (eq 21).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PmaGeometry {
    /// Rest diameter D0, mm.
    pub d0_mm: f64,
    /// Rest length L0, mm.
    pub l0_mm: f64,
    /// Braid angle α0 at rest, degrees.
    pub braid_angle_deg: f64,
    /// Smallest chamber volume the model allows, cm³ (fittings and hose);
    /// eq 21 reaches zero once the braid is stretched straight, which a real
    /// chamber never does.
    pub min_chamber_volume_cm3: f64,
}

/// Eq 21 with the factors that do not depend on ε worked out once
/// (SI units: m, m², m³).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChamberVolume {
    /// π D0² / (4 sin²α0), m².
    area_factor_m2: f64,
    /// L0, m.
    rest_length_m: f64,
    /// cos²α0 / L0², 1/m².
    cos2_over_l0_sq_per_m2: f64,
    /// Lower limit of the volume, m³.
    min_volume_m3: f64,
}

impl ChamberVolume {
    /// Precomputes eq 21 for one geometry. The paper's "sin 2α0, cos 2α0" is
    /// read as sin²α0 and cos²α0, so that V(0) = π D0² L0 / 4.
    pub fn new(geometry: &PmaGeometry) -> Self {
        let alpha = geometry.braid_angle_deg.to_radians();
        let d0_m = geometry.d0_mm / MM_PER_M;
        let l0_m = geometry.l0_mm / MM_PER_M;
        let sin2 = alpha.sin().powi(2);
        let cos2 = alpha.cos().powi(2);
        Self {
            area_factor_m2: core::f64::consts::PI * d0_m * d0_m / (4.0 * sin2),
            rest_length_m: l0_m,
            cos2_over_l0_sq_per_m2: cos2 / (l0_m * l0_m),
            min_volume_m3: geometry.min_chamber_volume_cm3 * 1.0e-6,
        }
    }

    /// Eq 21 without the lower limit, m³:
    /// V = π D0² / (4 sin²α0) · (L0 − ε)(1 − (L0 − ε)² cos²α0 / L0²).
    pub fn geometric_volume_m3(&self, contraction_mm: f64) -> f64 {
        let length_m = self.rest_length_m - contraction_mm * M_PER_MM;
        self.area_factor_m2 * length_m * (1.0 - length_m * length_m * self.cos2_over_l0_sq_per_m2)
    }

    /// Chamber volume, m³: eq 21, but never below the minimum volume.
    pub fn volume_m3(&self, contraction_mm: f64) -> f64 {
        self.geometric_volume_m3(contraction_mm)
            .max(self.min_volume_m3)
    }

    /// Chamber volume (m³, floored as [`Self::volume_m3`]) and its rate
    /// (m³/s, as [`Self::volume_rate_m3_per_s`]) at once, sharing L0 − ε and
    /// the geometric volume (the integrator's hot path).
    #[inline]
    pub fn volume_and_rate(
        &self,
        contraction_mm: f64,
        contraction_rate_mm_per_s: f64,
    ) -> (f64, f64) {
        let length_m = self.rest_length_m - contraction_mm * M_PER_MM;
        let length_sq_cos2 = length_m * length_m * self.cos2_over_l0_sq_per_m2;
        let geometric_m3 = self.area_factor_m2 * length_m * (1.0 - length_sq_cos2);
        if geometric_m3 <= self.min_volume_m3 {
            return (self.min_volume_m3, 0.0);
        }
        let rate_m_per_s = contraction_rate_mm_per_s * M_PER_MM;
        let rate_m3_per_s = self.area_factor_m2 * (3.0 * length_sq_cos2 - 1.0) * rate_m_per_s;
        (geometric_m3, rate_m3_per_s)
    }

    /// Rate of the chamber volume, m³/s (eq 21):
    /// V̇ = π D0² / (4 sin²α0) · (3 (L0 − ε)² cos²α0 / L0² − 1) ε̇,
    /// zero where the volume sits at its lower limit.
    pub fn volume_rate_m3_per_s(&self, contraction_mm: f64, contraction_rate_mm_per_s: f64) -> f64 {
        if self.geometric_volume_m3(contraction_mm) <= self.min_volume_m3 {
            return 0.0;
        }
        let length_m = self.rest_length_m - contraction_mm * M_PER_MM;
        let rate_m_per_s = contraction_rate_mm_per_s * M_PER_MM;
        self.area_factor_m2
            * (3.0 * length_m * length_m * self.cos2_over_l0_sq_per_m2 - 1.0)
            * rate_m_per_s
    }
}
