//! Each equation of docs/model.md §2 against values computed by hand from
//! the paper's numbers (the arithmetic is written out in each test).

use ankle_model::ankle::{contraction_mm, end_stop_torque_nm, friction_torque_nm, pma_torque_nm};
use ankle_model::flow::{pressure_rate_pa_per_s, valve_mass_flow_kg_per_s};
use ankle_model::{
    ChamberVolume, Encoder, ForceSensor, Orifice, PlantParams, PmaForceCoefficients, Side,
};

const TABLE_1: PmaForceCoefficients = PmaForceCoefficients::PAPER_TABLE_1;

fn assert_close(actual: f64, expected: f64, tolerance: f64) {
    assert!(
        (actual - expected).abs() <= tolerance,
        "actual {actual} expected {expected} (tolerance {tolerance})"
    );
}

/// Eq 13, Table 1. By hand: F(0, 0.4) = 355.3·0.4 − 9.032 = 133.088;
/// F(10, 0.4): a = 355.3 − 72.47 − 5.7 = 277.13, b = −9.032 − 24.28 + 13.2
/// − 2.31 + 0.175 = −22.247, F = 110.852 − 22.247 = 88.605; likewise
/// F(20, 0.4) = 54.552 and F(30, 0.4) = 23.369 (docs/model.md §2.2).
#[test]
fn eq13_static_force_matches_hand_values() {
    assert_close(TABLE_1.force_n(0.0, 0.4), 133.088, 1e-9);
    assert_close(TABLE_1.force_n(10.0, 0.4), 88.605, 1e-9);
    assert_close(TABLE_1.force_n(20.0, 0.4), 54.552, 1e-9);
    assert_close(TABLE_1.force_n(30.0, 0.4), 23.369, 1e-9);
}

/// Eq 13 clamped at ≥ 0: F(38, 0.4) = −1.910 by the polynomial → 0; F
/// crosses 0 between 37 mm (1.281 N) and 38 mm.
#[test]
fn eq13_force_is_clamped_and_vanishes_near_37_mm() {
    assert_close(TABLE_1.force_n(37.0, 0.4), 1.2805875, 1e-9);
    assert_eq!(TABLE_1.force_n(38.0, 0.4), 0.0);
    assert_eq!(TABLE_1.force_n(60.0, 0.4), 0.0);
}

/// Exhausted PMA (p = 0) gives max(0, b(ε)): b(5) = −18.150 → 0, b(−10) =
/// −9.032 + 24.28 + 13.2 + 2.31 + 0.175 = 30.933 N (stretched: elastic pull).
#[test]
fn eq13_exhausted_pma_gives_positive_part_of_b() {
    assert_eq!(TABLE_1.force_n(5.0, 0.0), 0.0);
    assert_close(TABLE_1.force_n(-10.0, 0.0), 30.933, 1e-9);
    assert_close(TABLE_1.elastic_force_n(5.0), -18.1498125, 1e-9);
}

fn reference_chamber() -> ChamberVolume {
    ChamberVolume::new(&PlantParams::bench_model_reference(1).pma_geometry)
}

/// Eq 21 with sin²α0, cos²α0: V(0) = π D0² L0 / 4 = π·0.0125²·0.2/4 =
/// 2.45437e−5 m³ for any braid angle.
#[test]
fn eq21_rest_volume_is_the_cylinder() {
    let expected_m3 = std::f64::consts::PI * 0.0125_f64.powi(2) * 0.2 / 4.0;
    assert_close(reference_chamber().volume_m3(0.0), expected_m3, 1e-15);
    assert_close(expected_m3, 2.454_369_26e-5, 1e-13);
}

/// Eq 21: V̇ is the time derivative of V (checked against a central
/// difference) and V grows as the PMA contracts at α0 = 25°
/// (3 cos²α0 − 1 = 1.464 > 0 at ε = 0).
#[test]
fn eq21_volume_rate_is_derivative_of_volume() {
    let chamber = reference_chamber();
    for eps_mm in [-10.0, 0.0, 10.0, 25.0] {
        let h_mm = 1e-4;
        let numeric =
            (chamber.volume_m3(eps_mm + h_mm) - chamber.volume_m3(eps_mm - h_mm)) / (2.0 * h_mm);
        // ε̇ = 1 mm/s → V̇ in m³/s equals dV/dε per mm.
        assert_close(chamber.volume_rate_m3_per_s(eps_mm, 1.0), numeric, 1e-12);
    }
    assert!(chamber.volume_m3(10.0) > chamber.volume_m3(0.0));
}

/// Eq 21 never goes below the minimum chamber volume (1 cm³ in the
/// reference set); there V̇ = 0.
#[test]
fn eq21_volume_is_floored() {
    let chamber = reference_chamber();
    assert!(chamber.geometric_volume_m3(-22.0) < 1.0e-6);
    assert_close(chamber.volume_m3(-22.0), 1.0e-6, 1e-18);
    assert_eq!(chamber.volume_rate_m3_per_s(-22.0, 5.0), 0.0);
}

fn reference_valve() -> Orifice {
    Orifice::new(1.0, 0.7)
}

/// Eq 23 choked: C_d S p_i/√(RT) · √(2k/(k+1)(2/(k+1))^(2/(k−1))) with
/// S = π(1 mm)²/4 = 7.854e−7 m², √(RT) = √(287·293) = 289.98, the root
/// = 0.684731, p_i = 0.4 MPa gauge = 501 325 Pa: q = 6.50808e−4 kg/s.
#[test]
fn eq23_choked_flow_from_the_supply() {
    let q = reference_valve().mass_flow_kg_per_s(501_325.0, 101_325.0);
    assert_close(q, 6.508_079e-4, 1e-9);
}

/// Eq 23 subsonic at p_o/p_i = 0.9: root √(7 (0.9^(10/7) − 0.9^(12/7))) =
/// 0.422581, q = 4.01645e−4 kg/s at p_i = 501 325 Pa.
#[test]
fn eq23_subsonic_flow() {
    let q = reference_valve().mass_flow_kg_per_s(501_325.0, 0.9 * 501_325.0);
    assert_close(q, 4.016_450e-4, 1e-9);
}

/// Eq 23 at the critical ratio p_cr = 0.528 the two branches meet (the exact
/// critical ratio for k = 1.4 is 0.52828): relative gap < 1e−5, and the
/// flow rises monotonically as the ratio falls to p_cr, then stays constant.
#[test]
fn eq23_choked_and_subsonic_meet_at_the_critical_ratio() {
    let valve = reference_valve();
    let p_in = 501_325.0;
    let just_subsonic = valve.mass_flow_kg_per_s(p_in, 0.528 * p_in);
    let just_choked = valve.mass_flow_kg_per_s(p_in, 0.527_999 * p_in);
    assert!((just_subsonic - just_choked).abs() / just_choked < 1e-5);
    assert_eq!(
        valve.mass_flow_kg_per_s(p_in, 0.3 * p_in),
        valve.mass_flow_kg_per_s(p_in, 0.1 * p_in)
    );
    let mut previous = 0.0;
    for ratio in [0.99, 0.9, 0.8, 0.7, 0.6, 0.53] {
        let q = valve.mass_flow_kg_per_s(p_in, ratio * p_in);
        assert!(q > previous, "flow must rise as p_o/p_i falls ({ratio})");
        previous = q;
    }
}

/// Eq 22–23: no flow when upstream ≤ downstream or when u = 0; the net
/// inflow runs both ways through an open port.
#[test]
fn eq22_flow_is_zero_without_pressure_drop_or_closed_valve() {
    let valve = reference_valve();
    assert_eq!(valve.mass_flow_kg_per_s(101_325.0, 101_325.0), 0.0);
    assert_eq!(valve.mass_flow_kg_per_s(101_325.0, 501_325.0), 0.0);
    assert_eq!(
        valve_mass_flow_kg_per_s(&valve, false, 501_325.0, 101_325.0),
        0.0
    );
    assert!(valve_mass_flow_kg_per_s(&valve, true, 501_325.0, 101_325.0) > 0.0);
    let into_chamber = valve.net_inflow_kg_per_s(501_325.0, 101_325.0);
    let out_of_chamber = valve.net_inflow_kg_per_s(101_325.0, 501_325.0);
    assert!(into_chamber > 0.0 && out_of_chamber < 0.0);
}

/// Eq 20 with V̇ = 0: ṗ = k R T q / V = 1.4·287·293·1e−4 / 2.45437e−5 =
/// 4.79665e5 Pa/s for q = 0.1 g/s into the rest volume; with q = 0 and V
/// growing, p falls: ṗ = −k p V̇/V.
#[test]
fn eq20_pressure_rate() {
    let v0 = std::f64::consts::PI * 0.0125_f64.powi(2) * 0.2 / 4.0;
    assert_close(
        pressure_rate_pa_per_s(101_325.0, v0, 0.0, 1.0e-4),
        479_664.58,
        0.01,
    );
    let expected = -1.4 * 200_000.0 * 1.0e-6 / v0;
    assert_close(
        pressure_rate_pa_per_s(200_000.0, v0, 1.0e-6, 0.0),
        expected,
        1e-6,
    );
}

/// Eq 17 with r = 0.045 m, ε0 = 2 mm at θ = 0.1 rad: r θ = 4.5 mm, so
/// ε_A = 6.5 mm, ε_B = −2.5 mm. Eq 18: T = (F_A − F_B) r = (100 − 40)·0.045
/// = 2.7 N m.
#[test]
fn eq17_18_contraction_and_torque() {
    let ankle = PlantParams::bench_model_reference(1).ankle;
    assert_close(contraction_mm(&ankle, Side::A, 0.1), 6.5, 1e-12);
    assert_close(contraction_mm(&ankle, Side::B, 0.1), -2.5, 1e-12);
    assert_close(pma_torque_nm(&ankle, 100.0, 40.0), 2.7, 1e-12);
}

/// Eq 9–11: J1 = m1 d1²/12 = 0.5·0.172²/12 = 1.232667e−3; (m1 d1² + 4 m2
/// d1²)/4 = (0.5 + 12)·0.029584/4 = 0.09245; J_P = ½·0.2·0.045² = 2.025e−4;
/// J = 0.0938852 kg m². T_m amplitude ((0.5 + 6)/2)·9.81·0.172 = 5.48379 N m.
#[test]
fn eq9_12_inertia_and_gravity_torque() {
    let ankle = PlantParams::bench_model_reference(1).ankle;
    assert_close(ankle.foot_inertia_kg_m2(), 1.232_666_7e-3, 1e-10);
    assert_close(ankle.wheel_inertia_kg_m2(), 2.025e-4, 1e-12);
    assert_close(ankle.total_inertia_kg_m2(), 0.093_885_17, 1e-8);
    assert_close(
        ankle.gravity_torque_nm(std::f64::consts::FRAC_PI_2),
        5.48379,
        1e-9,
    );
    assert_close(
        ankle.gravity_torque_nm(-0.5),
        -5.48379 * 0.5_f64.sin(),
        1e-9,
    );
}

/// End stops at ±35°: no torque inside, a restoring torque past them
/// (5000 N m/rad · 1° = 87.27 N m), never one that pulls into the stop.
#[test]
fn end_stops_push_back_only() {
    let ankle = PlantParams::bench_model_reference(1).ankle;
    assert_eq!(end_stop_torque_nm(&ankle, 34.0_f64.to_radians(), 1.0), 0.0);
    assert_close(
        end_stop_torque_nm(&ankle, 36.0_f64.to_radians(), 0.0),
        -87.266_46,
        1e-4,
    );
    assert!(end_stop_torque_nm(&ankle, -36.0_f64.to_radians(), 0.0) > 0.0);
    assert_eq!(
        end_stop_torque_nm(&ankle, 35.1_f64.to_radians(), -100.0),
        0.0
    );
}

/// Coulomb friction opposes the motion and is off by default.
#[test]
fn friction_opposes_motion() {
    let mut ankle = PlantParams::bench_model_reference(1).ankle;
    assert_eq!(friction_torque_nm(&ankle, 1.0), 0.0);
    ankle.friction_nm = 0.3;
    assert_close(friction_torque_nm(&ankle, 1.0), -0.3, 1e-9);
    assert_close(friction_torque_nm(&ankle, -1.0), 0.3, 1e-9);
}

/// Encoder: 10 000 counts/rev: θ = π/2 → 2500; 1.6 counts → 2, 1.4 → 1;
/// −0.4 counts → 0; glitch offset adds.
#[test]
fn encoder_quantises_to_10000_counts_per_rev() {
    let mut encoder = Encoder::new(10_000);
    let count_rad = std::f64::consts::TAU / 10_000.0;
    assert_eq!(encoder.counts(std::f64::consts::FRAC_PI_2), 2500);
    assert_eq!(encoder.counts(1.6 * count_rad), 2);
    assert_eq!(encoder.counts(1.4 * count_rad), 1);
    assert_eq!(encoder.counts(-0.4 * count_rad), 0);
    assert_eq!(encoder.counts(-20.0_f64.to_radians()), -556);
    encoder.set_glitch_offset_counts(7);
    assert_eq!(encoder.counts(std::f64::consts::FRAC_PI_2), 2507);
    assert_close(encoder.angle_rad(2500), std::f64::consts::FRAC_PI_2, 1e-12);
}

/// Force sensor: bias adds; the noise has the configured spread; the same
/// seed gives the same readings; a frozen sensor repeats itself.
#[test]
fn force_sensor_bias_noise_seed_and_freeze() {
    let mut exact = ForceSensor::new(1.5, 0.0, 1).expect("valid");
    assert_eq!(exact.read_n(10.0), 11.5);

    let mut a = ForceSensor::new(0.0, 2.0, 7).expect("valid");
    let mut b = ForceSensor::new(0.0, 2.0, 7).expect("valid");
    let mut c = ForceSensor::new(0.0, 2.0, 8).expect("valid");
    let readings_a: Vec<f64> = (0..2000).map(|_| a.read_n(0.0)).collect();
    let readings_b: Vec<f64> = (0..2000).map(|_| b.read_n(0.0)).collect();
    let readings_c: Vec<f64> = (0..2000).map(|_| c.read_n(0.0)).collect();
    assert_eq!(readings_a, readings_b);
    assert_ne!(readings_a, readings_c);
    let mean = readings_a.iter().sum::<f64>() / 2000.0;
    let std = (readings_a.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / 1999.0).sqrt();
    assert!(mean.abs() < 0.2, "mean {mean}");
    assert!((std - 2.0).abs() < 0.15, "std {std}");

    a.set_frozen(true);
    let held = a.read_n(50.0);
    assert_eq!(held, readings_a[1999]);
    assert_eq!(a.read_n(-50.0), held);
    a.set_frozen(false);
    assert!(a.read_n(50.0) > 40.0);
    assert!(ForceSensor::new(0.0, -1.0, 0).is_err());
}
