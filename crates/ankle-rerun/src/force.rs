//! Per-side PMA force, estimated host-side from the telemetry (eq 13, 16–18).
//!
//! The force transducer only measures the net tendon force F_A − F_B; the wire
//! does not carry F_A and F_B separately. What it does carry is each side's
//! pressure, the number of recruited PMAs and the angle, which with the PMA
//! static force model (eq 13) and the drive kinematics (eq 16) give each side's
//! force. These are *model estimates*, logged beside the measured net force.

use ankle_protocol::{ActuatorModel, Telemetry};

/// Contraction ε of side A, millimetres: ε_A = ε0 + r θ (eq 16).
pub fn contraction_a_mm(actuator: &ActuatorModel, angle_rad: f64) -> f64 {
    f64::from(actuator.pretension_mm) + f64::from(actuator.pulley_radius_m) * angle_rad * 1000.0
}

/// Contraction ε of side B, millimetres: ε_B = ε0 − r θ (eq 16).
pub fn contraction_b_mm(actuator: &ActuatorModel, angle_rad: f64) -> f64 {
    f64::from(actuator.pretension_mm) - f64::from(actuator.pulley_radius_m) * angle_rad * 1000.0
}

/// Static force of one PMA, newtons: F(ε, p) = a(ε) p + b(ε), clamped at ≥ 0
/// (eq 13, Table 1; ε in mm, p in MPa gauge). A PMA cannot push.
pub fn pma_force_n(actuator: &ActuatorModel, contraction_mm: f64, pressure_mpa: f64) -> f64 {
    let e = contraction_mm;
    let [a0, a1, a2] = actuator.a.map(f64::from);
    let [b0, b1, b2, b3, b4] = actuator.b.map(f64::from);
    let a = a2 + a1 * e + a0 * e * e;
    let b = b4 + e * (b3 + e * (b2 + e * (b1 + e * b0)));
    (a * pressure_mpa + b).max(0.0)
}

/// Model estimate of each side's total force (F_A, F_B), newtons (eq 13, 17):
/// the recruited PMAs of a side share that side's pressure, so
/// F_side = n_side · F(ε_side, p_side). Non-recruited PMAs are slack (0 N).
pub fn side_forces_n(actuator: &ActuatorModel, t: &Telemetry) -> (f64, f64) {
    let angle_rad = t.angle_deg().to_radians();
    let f_a = f64::from(t.recruited_a)
        * pma_force_n(
            actuator,
            contraction_a_mm(actuator, angle_rad),
            t.pressure_a_mpa(),
        );
    let f_b = f64::from(t.recruited_b)
        * pma_force_n(
            actuator,
            contraction_b_mm(actuator, angle_rad),
            t.pressure_b_mpa(),
        );
    (f_a, f_b)
}

#[cfg(test)]
mod tests {
    use super::*;

    const PAPER: ActuatorModel = ActuatorModel::PAPER;

    #[test]
    fn eq13_matches_the_sanity_values_of_the_bench_model() {
        // docs/model.md §2.2: F(0, 0.4) = 133.088 N, F(10, 0.4) = 88.605 N,
        // F(20, 0.4) = 54.552 N, F(30, 0.4) = 23.369 N (f32 coefficients).
        for (eps, want) in [
            (0.0, 133.088),
            (10.0, 88.605),
            (20.0, 54.552),
            (30.0, 23.369),
        ] {
            let got = pma_force_n(&PAPER, eps, 0.4);
            assert!(
                (got - want).abs() < 2e-3,
                "F({eps}, 0.4) = {got}, want {want}"
            );
        }
    }

    #[test]
    fn force_is_clamped_at_zero_past_full_contraction() {
        assert_eq!(pma_force_n(&PAPER, 40.0, 0.4), 0.0);
    }

    #[test]
    fn side_forces_scale_with_recruitment_and_follow_kinematics() {
        let t = Telemetry {
            encoder_counts: 0,
            pressure_a_kpa: 400,
            pressure_b_kpa: 0,
            recruited_a: 2,
            recruited_b: 1,
            ..Telemetry::default()
        };
        let (f_a, f_b) = side_forces_n(&PAPER, &t);
        let one = pma_force_n(&PAPER, 2.0, 0.4);
        assert!((f_a - 2.0 * one).abs() < 1e-9);
        // Side B exhausted at ε0 = 2 mm: b(2) < 0, so slack (0 N).
        assert_eq!(f_b, 0.0);
        // Positive rotation contracts side A (ε_A grows), so its force drops.
        let turned = Telemetry {
            encoder_counts: 278, // ≈ +10°
            ..t
        };
        let (f_a_turned, _) = side_forces_n(&PAPER, &turned);
        assert!(f_a_turned < f_a);
    }
}
