//! The PMA static force model (eq 13) and the drive kinematics (eq 16–18)
//! as the force-matching recruitment needs them, and the load-torque
//! estimate of eq 9–12, as extension traits of the protocol's
//! [`ActuatorModel`] and [`LoadModel`] (the configuration arrives in the
//! wire's types; the core evaluates it).

use crate::board::Side;
use crate::config::{ActuatorModel, LoadModel};

/// Gravitational acceleration used by the load estimate, m/s².
pub const GRAVITY_M_S2: f32 = 9.81;

/// Eq 13 and eq 17 on an [`ActuatorModel`].
pub trait PmaForce {
    /// a(ε) = a2 + a1 ε + a0 ε² of eq 13, N/MPa (ε in mm).
    fn a_n_per_mpa(&self, contraction_mm: f32) -> f32;
    /// b(ε) = b4 + b3 ε + b2 ε² + b1 ε³ + b0 ε⁴ of eq 13, N (ε in mm).
    fn b_n(&self, contraction_mm: f32) -> f32;
    /// Static force of one PMA, F(ε, p) = a(ε) p + b(ε), clamped at ≥ 0
    /// (a PMA cannot push), eq 13. ε in mm, p in MPa gauge, F in N.
    fn force_n(&self, contraction_mm: f32, pressure_mpa: f32) -> f32;
    /// Contraction of `side`'s PMAs at ankle angle θ, eq 17:
    /// ε_A = ε0 + r θ, ε_B = ε0 − r θ, in mm (θ in degrees here).
    fn contraction_mm(&self, side: Side, angle_deg: f32) -> f32;
    /// Most force one PMA of `side` can give at angle θ: F(ε_side(θ), p_supply)
    /// (eq 13 with eq 17), N.
    fn max_force_n(&self, side: Side, angle_deg: f32) -> f32;
}

/// Eq 9–11 on a [`LoadModel`].
pub trait LoadTorque {
    /// Gravity torque of foot and load, T_m(θ) = ((m1 + 2 m2) / 2) g d1 sin θ
    /// (defined with eq 10), N·m; positive for θ > 0 (it pulls the ankle back to 0).
    fn gravity_torque_nm(&self, angle_deg: f32) -> f32;
    /// Torque the drive must give to follow θd: T = T_m(θ) + J θ̈d + c θ̇d
    /// (eq 9 solved for T, with the disturbance τ_d = 0), N·m.
    fn required_torque_nm(
        &self,
        angle_deg: f32,
        desired_velocity_deg_s: f32,
        desired_accel_deg_s2: f32,
    ) -> f32;
}

impl PmaForce for ActuatorModel {
    fn a_n_per_mpa(&self, contraction_mm: f32) -> f32 {
        let [a0, a1, a2] = self.a;
        let e = contraction_mm;
        a2 + e * (a1 + e * a0)
    }

    fn b_n(&self, contraction_mm: f32) -> f32 {
        let [b0, b1, b2, b3, b4] = self.b;
        let e = contraction_mm;
        b4 + e * (b3 + e * (b2 + e * (b1 + e * b0)))
    }

    fn force_n(&self, contraction_mm: f32, pressure_mpa: f32) -> f32 {
        let f = self.a_n_per_mpa(contraction_mm) * pressure_mpa + self.b_n(contraction_mm);
        if f > 0.0 { f } else { 0.0 }
    }

    fn contraction_mm(&self, side: Side, angle_deg: f32) -> f32 {
        let r_theta_mm = self.pulley_radius_m * 1000.0 * angle_deg.to_radians();
        self.pretension_mm + side.direction() * r_theta_mm
    }

    fn max_force_n(&self, side: Side, angle_deg: f32) -> f32 {
        self.force_n(self.contraction_mm(side, angle_deg), self.supply_mpa)
    }
}

impl LoadTorque for LoadModel {
    fn gravity_torque_nm(&self, angle_deg: f32) -> f32 {
        let m = (self.foot_mass_kg + 2.0 * self.load_mass_kg) / 2.0;
        m * GRAVITY_M_S2 * self.sole_distance_m * libm::sinf(angle_deg.to_radians())
    }

    fn required_torque_nm(
        &self,
        angle_deg: f32,
        desired_velocity_deg_s: f32,
        desired_accel_deg_s2: f32,
    ) -> f32 {
        self.gravity_torque_nm(angle_deg)
            + self.inertia_kgm2 * desired_accel_deg_s2.to_radians()
            + self.damping_nms_per_rad * desired_velocity_deg_s.to_radians()
    }
}
