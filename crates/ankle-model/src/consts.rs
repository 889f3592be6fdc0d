//! Physical constants of the model (docs/model.md §2.5–2.6). Everything else is a
//! parameter in [`crate::PlantParams`].

/// Adiabatic coefficient of air k (eq 20, 23), dimensionless.
pub const ADIABATIC_INDEX: f64 = 1.4;
/// Specific gas constant of air R (eq 20, 23), J/(kg K).
pub const GAS_CONSTANT_J_PER_KG_K: f64 = 287.0;
/// Gas temperature T (eq 20, 23), K.
pub const GAS_TEMPERATURE_K: f64 = 293.0;
/// Standard gravity g (eq 9), m/s².
pub const GRAVITY_M_PER_S2: f64 = 9.81;
/// Atmospheric pressure, absolute, Pa: exhaust side of every valve.
pub const ATMOSPHERIC_PRESSURE_PA: f64 = 101_325.0;
/// Critical pressure ratio p_cr of eq 23 (the paper's 0.528), dimensionless:
/// below it the orifice is choked.
pub const CRITICAL_PRESSURE_RATIO: f64 = 0.528;
/// Pa per MPa.
pub const PA_PER_MPA: f64 = 1.0e6;
/// Millimetres per metre.
pub const MM_PER_M: f64 = 1.0e3;
/// Metres per millimetre (a multiplication is cheaper than a division in the integrator).
pub const M_PER_MM: f64 = 1.0e-3;
