//! Valve mass flow (eq 22–23) and chamber pressure dynamics (eq 20).

use crate::consts::{
    ADIABATIC_INDEX, CRITICAL_PRESSURE_RATIO, GAS_CONSTANT_J_PER_KG_K, GAS_TEMPERATURE_K,
};
use crate::subsonic::subsonic_psi;

/// An orifice obeying Sanville's formula (eq 23): a valve port or a leak.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Orifice {
    /// C_d S / √(R T), s/m (so that q_m = this · p_i · ψ with p_i in Pa).
    conductance_s_per_m: f64,
    /// conductance · √(2k/(k−1)), s/m.
    subsonic_s_per_m: f64,
    /// conductance · √(2k/(k+1) (2/(k+1))^(2/(k−1))), s/m.
    choked_s_per_m: f64,
}

/// √(2k/(k−1)): factor of the subsonic branch of eq 23.
fn subsonic_factor() -> f64 {
    let k = ADIABATIC_INDEX;
    (2.0 * k / (k - 1.0)).sqrt()
}

/// √(2k/(k+1) · (2/(k+1))^(2/(k−1))): the choked branch of eq 23.
fn choked_factor() -> f64 {
    let k = ADIABATIC_INDEX;
    (2.0 * k / (k + 1.0) * (2.0 / (k + 1.0)).powf(2.0 / (k - 1.0))).sqrt()
}

impl Orifice {
    /// An orifice of the given diameter (mm) and discharge coefficient C_d;
    /// S = π D² / 4.
    pub fn new(diameter_mm: f64, discharge_coefficient: f64) -> Self {
        let diameter_m = diameter_mm * 1.0e-3;
        let area_m2 = core::f64::consts::PI * diameter_m * diameter_m / 4.0;
        let sqrt_rt = (GAS_CONSTANT_J_PER_KG_K * GAS_TEMPERATURE_K).sqrt();
        let conductance_s_per_m = discharge_coefficient * area_m2 / sqrt_rt;
        Self {
            conductance_s_per_m,
            subsonic_s_per_m: conductance_s_per_m * subsonic_factor(),
            choked_s_per_m: conductance_s_per_m * choked_factor(),
        }
    }

    /// True when the orifice has no area (no leak).
    pub fn is_closed(&self) -> bool {
        self.conductance_s_per_m == 0.0
    }

    /// φ_m(p_i, p_o) of eq 23, kg/s, from absolute upstream `upstream_pa` to
    /// absolute downstream `downstream_pa`:
    /// - subsonic (p_cr ≤ p_o/p_i ≤ 1): C_d S p_i / √(RT) ·
    ///   √(2k/(k−1) [(p_o/p_i)^(2/k) − (p_o/p_i)^((k+1)/k)]);
    /// - choked (p_o/p_i < p_cr): C_d S p_i / √(RT) · √(2k/(k+1) (2/(k+1))^(2/(k−1))).
    ///
    /// Zero when upstream ≤ downstream (the formula gives the flow in one
    /// direction only).
    pub fn mass_flow_kg_per_s(&self, upstream_pa: f64, downstream_pa: f64) -> f64 {
        if upstream_pa <= downstream_pa || upstream_pa <= 0.0 {
            return 0.0;
        }
        self.forward_flow_kg_per_s(upstream_pa, downstream_pa)
    }

    /// φ_m of eq 23 for upstream > downstream and upstream > 0, kg/s.
    /// The choked branch is chosen without dividing (p_o < p_cr p_i ⇔
    /// p_o/p_i < p_cr for p_i > 0); the subsonic ψ(p_o/p_i) comes from a
    /// table of its smooth factor ([`crate::subsonic`], relative error
    /// < 1e−15) instead of a `powf`.
    #[inline]
    fn forward_flow_kg_per_s(&self, upstream_pa: f64, downstream_pa: f64) -> f64 {
        if downstream_pa < CRITICAL_PRESSURE_RATIO * upstream_pa {
            return self.choked_s_per_m * upstream_pa;
        }
        let ratio = downstream_pa / upstream_pa;
        self.subsonic_s_per_m * upstream_pa * subsonic_psi(ratio)
    }

    /// Net mass flow into a chamber at `chamber_pa` through this orifice
    /// connected to a reservoir at `reservoir_pa` (both absolute), kg/s:
    /// φ_m(reservoir, chamber) − φ_m(chamber, reservoir). The valve port
    /// passes air both ways: a chamber above the supply relieves into the
    /// supply line, one below the atmosphere draws air in. (At most one of
    /// the two terms is non-zero, so only that one is evaluated.)
    pub fn net_inflow_kg_per_s(&self, reservoir_pa: f64, chamber_pa: f64) -> f64 {
        if reservoir_pa > chamber_pa {
            if reservoir_pa <= 0.0 {
                return 0.0;
            }
            self.forward_flow_kg_per_s(reservoir_pa, chamber_pa)
        } else if chamber_pa > reservoir_pa && chamber_pa > 0.0 {
            -self.forward_flow_kg_per_s(chamber_pa, reservoir_pa)
        } else {
            0.0
        }
    }
}

/// Eq 22: q_m = u φ_m(p_i, p_o) for an on-off valve, u ∈ {0, 1}, kg/s.
pub fn valve_mass_flow_kg_per_s(
    orifice: &Orifice,
    open: bool,
    upstream_pa: f64,
    downstream_pa: f64,
) -> f64 {
    if open {
        orifice.mass_flow_kg_per_s(upstream_pa, downstream_pa)
    } else {
        0.0
    }
}

/// Eq 20, Pa/s: ṗ = (k R T / V) q_m − k p V̇ / V, with p absolute (Pa), V in
/// m³, V̇ in m³/s and q_m the net mass inflow in kg/s.
pub fn pressure_rate_pa_per_s(
    pressure_pa: f64,
    volume_m3: f64,
    volume_rate_m3_per_s: f64,
    inflow_kg_per_s: f64,
) -> f64 {
    let k = ADIABATIC_INDEX;
    (k * GAS_CONSTANT_J_PER_KG_K * GAS_TEMPERATURE_K * inflow_kg_per_s
        - k * pressure_pa * volume_rate_m3_per_s)
        / volume_m3
}

/// Eq 20 as [`pressure_rate_pa_per_s`], with 1/V (1/m³) given instead of V
/// (the integrator shares one division among a side's PMAs).
pub fn pressure_rate_from_inverse_volume(
    pressure_pa: f64,
    inverse_volume_per_m3: f64,
    volume_rate_m3_per_s: f64,
    inflow_kg_per_s: f64,
) -> f64 {
    let k = ADIABATIC_INDEX;
    (k * GAS_CONSTANT_J_PER_KG_K * GAS_TEMPERATURE_K * inflow_kg_per_s
        - k * pressure_pa * volume_rate_m3_per_s)
        * inverse_volume_per_m3
}
