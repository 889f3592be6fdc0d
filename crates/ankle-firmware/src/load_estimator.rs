//! Online estimate of the load (eq 9–12) from the force transducer, for the
//! model-based law ([`crate::law::model_based`]).
//!
//! # Model
//! Eq 9 with the drive torque T = r (F_A − F_B) (eq 18) read by the force
//! transducer, solved for the gravity term:
//!
//! G sin θ = r F_meas − J θ̈ − c θ̇,  G = ((m1 + 2 m2) / 2) g d1 (T_m, defined with eq 10).
//!
//! G is the one unknown that matters: the load m2 enters T_m through G and J
//! through 4 m2 d1² / 4 = m2 d1² (eq 10), and at the bench's speeds the
//! inertia term is < 10 % of the gravity term (J θ̈ ≤ 0.13 N·m at
//! 20 sin 2t against G sin 20° ≈ 1.9 N·m at 3 kg). θ̈ is taken as θ̈d (a
//! numerical second derivative of the encoder would be noise); the error
//! J (θ̈ − θ̈d) has no mean over a tracked cycle.
//!
//! # Estimator
//! Scalar least squares with exponential forgetting, regressor φ = sin θ,
//! measurement y = r F_meas − Ĵ θ̈d − c θ̇, regularised by the configured
//! (told) load as a prior worth `prior_weight` samples of φ² = 1:
//!
//! Ĝ = (Σ λ^(k−i) y_i φ_i + w0 G0) / (Σ λ^(k−i) φ_i² + w0).
//!
//! At the start Ĝ = G0; once the ankle has swung, the data outweigh the
//! prior. Force-sensor noise of standard deviation σ enters Ĝ with a
//! standard deviation of about r σ / √(n_eff · mean φ²) — with a 2 s memory
//! (n_eff ≈ 2000 samples) and ±20° swings, σ = 2 N gives ≈ 0.01 N·m on
//! G ≈ 5.5 N·m. Four multiplications, four additions and one division per
//! period (everything else is computed once, at `new`).

use crate::config::LoadModel;
use crate::pma::GRAVITY_M_S2;

/// Largest load mass the estimate may report, kg (keeps Ĵ sane on a fault).
pub const MAX_ESTIMATED_LOAD_KG: f32 = 20.0;

/// The load estimator (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoadEstimator {
    prior: LoadModel,
    prior_gravity_nm: f32,
    prior_weight: f32,
    /// w0 · G0, the prior's share of the numerator.
    prior_term_nm: f32,
    forgetting: f32,
    /// Bounds of Ĝ: no load and [`MAX_ESTIMATED_LOAD_KG`].
    gravity_range_nm: (f32, f32),
    /// d1 / g: Ĵ − J_prior per N·m of Ĝ − G0 (eq 10, module docs).
    inertia_per_gravity_s2: f32,
    sum_y_phi: f32,
    sum_phi_sq: f32,
    gravity_nm: f32,
    inertia_kgm2: f32,
    /// Ĵ · π / 180: the inertia torque per deg/s² of θ̈, N·m·s².
    inertia_nms2_per_deg: f32,
    /// c · π / 180: the damping torque per deg/s of θ̇, N·m·s.
    damping_nms_per_deg: f32,
}

/// Radians per degree.
const RAD_PER_DEG: f32 = core::f32::consts::PI / 180.0;

impl LoadEstimator {
    /// An estimator starting from the configured load `prior`, with a
    /// memory of `memory_s` (forgetting factor λ = 1 − dt / memory) at the
    /// control period `dt_s`, and the prior worth `prior_weight` samples.
    /// Everything that does not change during a run (the bounds of Ĝ, d1 / g,
    /// w0 G0) is computed here, so a period costs one division.
    pub fn new(prior: LoadModel, memory_s: f32, dt_s: f32, prior_weight: f32) -> Self {
        let prior_gravity_nm = gravity_coefficient_nm(&prior);
        let forgetting = if memory_s > dt_s {
            1.0 - dt_s / memory_s
        } else {
            0.0
        };
        let prior_weight = prior_weight.max(1e-3);
        let with_load = |load_mass_kg| LoadModel {
            load_mass_kg,
            ..prior
        };
        Self {
            prior,
            prior_gravity_nm,
            prior_weight,
            prior_term_nm: prior_weight * prior_gravity_nm,
            forgetting,
            gravity_range_nm: (
                gravity_coefficient_nm(&with_load(0.0)),
                gravity_coefficient_nm(&with_load(MAX_ESTIMATED_LOAD_KG)),
            ),
            inertia_per_gravity_s2: prior.sole_distance_m / GRAVITY_M_S2,
            sum_y_phi: 0.0,
            sum_phi_sq: 0.0,
            gravity_nm: prior_gravity_nm,
            inertia_kgm2: prior.inertia_kgm2,
            inertia_nms2_per_deg: prior.inertia_kgm2 * RAD_PER_DEG,
            damping_nms_per_deg: prior.damping_nms_per_rad * RAD_PER_DEG,
        }
    }

    /// Add one period: measured angle θ (deg), rate θ̇ (deg/s), transducer
    /// F_A − F_B (N), desired acceleration θ̈d (deg/s²), pulley radius r (m).
    pub fn update(
        &mut self,
        angle_deg: f32,
        velocity_deg_s: f32,
        force_n: f32,
        desired_accel_deg_s2: f32,
        pulley_radius_m: f32,
    ) {
        if !(force_n.is_finite() && angle_deg.is_finite() && velocity_deg_s.is_finite()) {
            return;
        }
        let phi = crate::trig::sin(angle_deg.to_radians());
        let y = pulley_radius_m * force_n
            - self.inertia_nms2_per_deg * desired_accel_deg_s2
            - self.damping_nms_per_deg * velocity_deg_s;
        let lambda = self.forgetting;
        self.sum_y_phi = lambda * self.sum_y_phi + y * phi;
        self.sum_phi_sq = lambda * self.sum_phi_sq + phi * phi;
        let g = (self.sum_y_phi + self.prior_term_nm) / (self.sum_phi_sq + self.prior_weight);
        let (lo, hi) = self.gravity_range_nm;
        self.gravity_nm = g.clamp(lo, hi);
        // Ĵ = J_prior + (m̂2 − m2_prior) d1², m̂2 − m2_prior = (Ĝ − G0) / (g d1).
        self.inertia_kgm2 = (self.prior.inertia_kgm2
            + (self.gravity_nm - self.prior_gravity_nm) * self.inertia_per_gravity_s2)
            .max(self.prior.inertia_kgm2 * 0.1);
        self.inertia_nms2_per_deg = self.inertia_kgm2 * RAD_PER_DEG;
    }

    /// Ĝ, the gravity torque amplitude ((m1 + 2 m2)/2) g d1 (T_m, defined with eq 10), N·m.
    pub fn gravity_coefficient_nm(&self) -> f32 {
        self.gravity_nm
    }

    /// The load mass m̂2 = (2 Ĝ / (g d1) − m1) / 2, kg.
    pub fn load_mass_kg(&self) -> f32 {
        let d1 = self.prior.sole_distance_m;
        if d1 <= 0.0 {
            return self.prior.load_mass_kg;
        }
        (2.0 * self.gravity_nm / (GRAVITY_M_S2 * d1) - self.prior.foot_mass_kg) / 2.0
    }

    /// Ĵ = J_prior + (m̂2 − m2_prior) d1² (eq 10: the load adds 4 m2 d1² / 4), kg·m².
    pub fn inertia_kgm2(&self) -> f32 {
        self.inertia_kgm2
    }

    /// The damping c of the load model (not estimated), N·m·s/rad.
    pub fn damping_nms_per_rad(&self) -> f32 {
        self.prior.damping_nms_per_rad
    }

    /// The load model with the estimated mass: T_m, J and c for eq 9.
    pub fn load_model(&self) -> LoadModel {
        LoadModel {
            load_mass_kg: self.load_mass_kg(),
            inertia_kgm2: self.inertia_kgm2(),
            ..self.prior
        }
    }

    /// Eq 9 solved for T with the estimate, τ_d = 0: Ĝ sin θ + Ĵ θ̈d + c θ̇d
    /// (θ in degrees, rates in deg/s and deg/s²), N·m — what
    /// `load_model().required_torque_nm(…)` gives, without rebuilding the
    /// model (no division) and with the control loop's sine ([`crate::trig`]).
    pub fn required_torque_nm(
        &self,
        angle_deg: f32,
        desired_velocity_deg_s: f32,
        desired_accel_deg_s2: f32,
    ) -> f32 {
        self.gravity_nm * crate::trig::sin(angle_deg.to_radians())
            + self.inertia_nms2_per_deg * desired_accel_deg_s2
            + self.damping_nms_per_deg * desired_velocity_deg_s
    }
}

/// G = ((m1 + 2 m2) / 2) g d1 of eq 10 (T_m), N·m.
pub fn gravity_coefficient_nm(load: &LoadModel) -> f32 {
    (load.foot_mass_kg + 2.0 * load.load_mass_kg) / 2.0 * GRAVITY_M_S2 * load.sole_distance_m
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pma::LoadTorque;

    /// G for 3 kg: (0.5 + 6) / 2 · 9.81 · 0.172 = 5.4839 N·m (eq 10 by hand).
    #[test]
    fn gravity_coefficient_is_eq_11() {
        let g = gravity_coefficient_nm(&LoadModel::paper(3.0));
        assert!((g - 5.4839).abs() < 1e-3, "{g}");
    }

    /// Told 3 kg, the transducer reads what 5 kg needs along 20 sin t
    /// (r F = G₅ sin θ + J₅ θ̈ + c θ̇): after 4 s the estimate is 5 kg less
    /// the prior's pull (weight 5 against Σ λ^k sin²θ ≈ 120: ≈ 0.1 kg).
    #[test]
    fn converges_to_a_load_it_was_not_told() {
        let truth = LoadModel::paper(5.0);
        let mut est = LoadEstimator::new(LoadModel::paper(3.0), 2.0, 1e-3, 5.0);
        let r = 0.045;
        for k in 0..4000 {
            let t = k as f32 * 1e-3;
            let (angle, rate, accel) = (
                20.0 * libm::sinf(t),
                20.0 * libm::cosf(t),
                -20.0 * libm::sinf(t),
            );
            let force = truth.required_torque_nm(angle, rate, accel) / r;
            est.update(angle, rate, force, accel, r);
        }
        let m = est.load_mass_kg();
        assert!(m > 4.8 && m < 5.0, "{m}");
        let j = |kg: f32| LoadModel::paper(kg).inertia_kgm2;
        assert!((est.inertia_kgm2() - j(m)).abs() < 1e-6);
    }

    /// Without excitation (θ = 0) the prior stands; NaN readings are ignored.
    #[test]
    fn keeps_the_prior_without_excitation_and_ignores_bad_readings() {
        let mut est = LoadEstimator::new(LoadModel::paper(3.0), 2.0, 1e-3, 5.0);
        for _ in 0..1000 {
            est.update(0.0, 0.0, 0.0, 0.0, 0.045);
        }
        est.update(10.0, 0.0, f32::NAN, 0.0, 0.045);
        assert!((est.load_mass_kg() - 3.0).abs() < 1e-4);
    }
}
