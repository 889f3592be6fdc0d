//! Ankle kinematics and dynamics: eq 9–12 (Lagrange model of foot and load),
//! eq 16–18 (contraction and torque), end stops and joint friction.

use serde::{Deserialize, Serialize};

use crate::consts::MM_PER_M;
use crate::params::AnkleParams;

/// One side of the antagonistic pair.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Side {
    /// Side A: the agonist of positive (counter-clockwise) rotation.
    A,
    /// Side B: the agonist of negative rotation.
    B,
}

impl Side {
    /// Both sides, A first.
    pub const BOTH: [Side; 2] = [Side::A, Side::B];

    /// 0 for A, 1 for B (index into `[side][pma]` arrays).
    pub fn index(self) -> usize {
        match self {
            Side::A => 0,
            Side::B => 1,
        }
    }

    /// +1 for A, −1 for B: the sign of r θ in eq 17 and of F in eq 18.
    pub fn sign(self) -> f64 {
        match self {
            Side::A => 1.0,
            Side::B => -1.0,
        }
    }
}

/// Contraction of a side's PMAs, mm (eq 17): ε_A = ε0 + r θ, ε_B = ε0 − r θ.
pub fn contraction_mm(ankle: &AnkleParams, side: Side, angle_rad: f64) -> f64 {
    ankle.pretension_mm + side.sign() * ankle.pulley_radius_m * angle_rad * MM_PER_M
}

/// Contraction rate of a side's PMAs, mm/s (time derivative of eq 17).
pub fn contraction_rate_mm_per_s(
    ankle: &AnkleParams,
    side: Side,
    angular_velocity_rad_s: f64,
) -> f64 {
    side.sign() * ankle.pulley_radius_m * angular_velocity_rad_s * MM_PER_M
}

/// Torque of the PMAs on the shaft, N m (eq 18): T = (F_A − F_B) r.
pub fn pma_torque_nm(ankle: &AnkleParams, force_a_n: f64, force_b_n: f64) -> f64 {
    (force_a_n - force_b_n) * ankle.pulley_radius_m
}

/// Torque of the mechanical end stops at ±`end_stop_deg`, N m: a stiff
/// spring with damping while the foot is past a stop; it only pushes back,
/// never pulls the foot into the stop.
pub fn end_stop_torque_nm(ankle: &AnkleParams, angle_rad: f64, angular_velocity_rad_s: f64) -> f64 {
    let limit_rad = ankle.end_stop_deg.to_radians();
    let k = ankle.end_stop_stiffness_nm_per_rad;
    let c = ankle.end_stop_damping_nms_per_rad;
    if angle_rad > limit_rad {
        (-(k * (angle_rad - limit_rad) + c * angular_velocity_rad_s)).min(0.0)
    } else if angle_rad < -limit_rad {
        (-(k * (angle_rad + limit_rad) + c * angular_velocity_rad_s)).max(0.0)
    } else {
        0.0
    }
}

/// Coulomb friction of the joint, N m: −T_f tanh(θ̇ / ω_s) (a smooth sign,
/// so that the fixed-step integrator sees no discontinuity).
pub fn friction_torque_nm(ankle: &AnkleParams, angular_velocity_rad_s: f64) -> f64 {
    if ankle.friction_nm == 0.0 {
        return 0.0;
    }
    -ankle.friction_nm * (angular_velocity_rad_s / ankle.coulomb_smoothing_rad_s).tanh()
}

/// Angular acceleration θ̈, rad/s² (eq 9–12 combined):
/// J θ̈ = T − T_m(θ) − c θ̇ − τ_d (+ end stops + friction),
/// with J = J1 + (m1 d1² + 4 m2 d1²)/4 + J_P passed in as `inertia_kg_m2`.
pub fn angular_acceleration_rad_s2(
    ankle: &AnkleParams,
    inertia_kg_m2: f64,
    pma_torque_nm: f64,
    angle_rad: f64,
    angular_velocity_rad_s: f64,
) -> f64 {
    let net_nm = pma_torque_nm
        - ankle.gravity_torque_nm(angle_rad)
        - ankle.damping_nms_per_rad * angular_velocity_rad_s
        - ankle.disturbance_nm
        + end_stop_torque_nm(ankle, angle_rad, angular_velocity_rad_s)
        + friction_torque_nm(ankle, angular_velocity_rad_s);
    net_nm / inertia_kg_m2
}

/// The mechanical constants of [`angular_acceleration_rad_s2`] worked out
/// once (the integrator evaluates θ̈ four times per RK4 step): the same
/// equations, with sin θ as the only transcendental function left.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Mechanics {
    gravity_amplitude_nm: f64,
    damping_nms_per_rad: f64,
    disturbance_nm: f64,
    end_stop_limit_rad: f64,
    end_stop_stiffness_nm_per_rad: f64,
    end_stop_damping_nms_per_rad: f64,
    friction_nm: f64,
    inverse_smoothing_s_per_rad: f64,
    inverse_inertia_per_kg_m2: f64,
}

impl Mechanics {
    /// Constants of eq 9–12 for `ankle` with total inertia `inertia_kg_m2`.
    pub(crate) fn new(ankle: &AnkleParams, inertia_kg_m2: f64) -> Self {
        Self {
            gravity_amplitude_nm: ankle.gravity_torque_amplitude_nm(),
            damping_nms_per_rad: ankle.damping_nms_per_rad,
            disturbance_nm: ankle.disturbance_nm,
            end_stop_limit_rad: ankle.end_stop_deg.to_radians(),
            end_stop_stiffness_nm_per_rad: ankle.end_stop_stiffness_nm_per_rad,
            end_stop_damping_nms_per_rad: ankle.end_stop_damping_nms_per_rad,
            friction_nm: ankle.friction_nm,
            inverse_smoothing_s_per_rad: 1.0 / ankle.coulomb_smoothing_rad_s,
            inverse_inertia_per_kg_m2: 1.0 / inertia_kg_m2,
        }
    }

    /// θ̈, rad/s², as [`angular_acceleration_rad_s2`] (eq 9–12, end stops,
    /// friction).
    #[inline]
    pub(crate) fn angular_acceleration_rad_s2(
        &self,
        pma_torque_nm: f64,
        angle_rad: f64,
        angular_velocity_rad_s: f64,
    ) -> f64 {
        let mut net_nm = pma_torque_nm
            - self.gravity_amplitude_nm * angle_rad.sin()
            - self.damping_nms_per_rad * angular_velocity_rad_s
            - self.disturbance_nm;
        let limit = self.end_stop_limit_rad;
        if angle_rad > limit || angle_rad < -limit {
            let past_rad = if angle_rad > limit {
                angle_rad - limit
            } else {
                angle_rad + limit
            };
            let push_nm = -(self.end_stop_stiffness_nm_per_rad * past_rad
                + self.end_stop_damping_nms_per_rad * angular_velocity_rad_s);
            net_nm += if angle_rad > limit {
                push_nm.min(0.0)
            } else {
                push_nm.max(0.0)
            };
        }
        if self.friction_nm != 0.0 {
            net_nm -= self.friction_nm
                * (angular_velocity_rad_s * self.inverse_smoothing_s_per_rad).tanh();
        }
        net_nm * self.inverse_inertia_per_kg_m2
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::PlantParams;

    /// The precomputed form gives the public eq 9–12 function's θ̈ (to
    /// rounding) inside, at and past both end stops, with friction.
    #[test]
    fn mechanics_matches_the_public_equation() {
        let mut ankle = PlantParams::bench_model_reference(4).ankle;
        ankle.friction_nm = 0.2;
        ankle.disturbance_nm = 0.1;
        let inertia = ankle.total_inertia_kg_m2();
        let mechanics = Mechanics::new(&ankle, inertia);
        for angle_deg in [-40.0, -35.0, -20.0, 0.0, 3.0, 34.9, 36.0, 45.0] {
            for velocity in [-2.0, -0.005, 0.0, 0.004, 1.5] {
                let angle: f64 = f64::to_radians(angle_deg);
                let expected = angular_acceleration_rad_s2(&ankle, inertia, 0.7, angle, velocity);
                let got = mechanics.angular_acceleration_rad_s2(0.7, angle, velocity);
                assert!(
                    (got - expected).abs() <= 1e-12 * expected.abs().max(1.0),
                    "θ = {angle_deg}°, θ̇ = {velocity}: {got} vs {expected}"
                );
            }
        }
    }
}
