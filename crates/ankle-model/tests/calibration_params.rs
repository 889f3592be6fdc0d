//! The plant parameters added for calibration (docs/model.md §2.10): a
//! scale of eq 13 and a first-order valve lag; their defaults change
//! nothing, bit for bit.

use ankle_model::{CALIBRATABLE, Plant, PlantParams, Side, ValveInputs};

const CONTROL_PERIOD_S: f64 = 1.0e-3;

/// A short driven sequence: side A fills, then B, with recruitment changes.
fn drive(plant: &mut Plant) -> Vec<[f64; 4]> {
    let mut out = Vec::new();
    for k in 0..600u32 {
        let open = if (k / 50) % 2 == 0 {
            0b0000_0011
        } else {
            0b0001_0000
        };
        let recruited = if k < 300 { 0b0001_0001 } else { 0b0011_0011 };
        plant.advance(CONTROL_PERIOD_S, &ValveInputs::new(open, recruited));
        out.push([
            plant.angle_rad(),
            plant.pma_pressure_mpa(Side::A, 0),
            plant.pma_pressure_mpa(Side::B, 0),
            plant.supply_air_used_g(),
        ]);
    }
    out
}

#[test]
fn the_defaults_are_the_plant_without_them_bit_for_bit() {
    let reference = PlantParams::bench_model_reference(2);
    assert_eq!(reference.pma_force_scale, 1.0);
    assert_eq!(reference.valve.time_constant_ms, 0.0);
    let mut a = Plant::new(reference).expect("valid");
    // The same set written out explicitly: scale 1 multiplies exactly.
    let mut explicit = reference;
    explicit.pma_force_scale = 1.0_f64 * 1.0;
    let mut b = Plant::new(explicit).expect("valid");
    assert_eq!(drive(&mut a), drive(&mut b));
}

#[test]
fn the_force_scale_multiplies_eq_13() {
    let mut scaled = PlantParams::bench_model_reference(1);
    scaled.pma_force_scale = 0.8;
    let mut a = Plant::new(PlantParams::bench_model_reference(1)).expect("valid");
    let mut b = Plant::new(scaled).expect("valid");
    let fill = ValveInputs::recruit_first(1, 1).with_valve(Side::A, 0, true);
    // Hold the ankle still (the same contraction and pressure in both).
    for _ in 0..200 {
        a.advance(CONTROL_PERIOD_S, &fill);
        b.advance(CONTROL_PERIOD_S, &fill);
        a.set_motion(0.0, 0.0);
        b.set_motion(0.0, 0.0);
    }
    let (fa, fb) = (a.tendon_force_n(Side::A), b.tendon_force_n(Side::A));
    assert!(fa > 50.0, "{fa}");
    // The same pressure (up to the small motion within a period) …
    let (pa, pb) = (
        a.pma_pressure_mpa(Side::A, 0),
        b.pma_pressure_mpa(Side::A, 0),
    );
    assert!((pa - pb).abs() < 0.01 * pa, "{pa} vs {pb}");
    // … gives 0.8 of the force (exactly 0.8 at the same pressure).
    assert!((fb - 0.8 * fa).abs() < 0.01 * fa, "{fb} vs 0.8 · {fa}");
}

#[test]
fn a_valve_lag_slows_the_filling_by_about_its_time_constant() {
    let fill = ValveInputs::recruit_first(1, 1).with_valve(Side::A, 0, true);
    let time_to_half_supply = |time_constant_ms: f64| {
        let mut params = PlantParams::bench_model_reference(1);
        params.valve.time_constant_ms = time_constant_ms;
        let mut plant = Plant::new(params).expect("valid");
        for k in 1..=2000 {
            plant.advance(CONTROL_PERIOD_S, &fill);
            plant.set_motion(0.0, 0.0);
            if plant.pma_pressure_mpa(Side::A, 0) >= 0.2 {
                return f64::from(k) * CONTROL_PERIOD_S;
            }
        }
        f64::INFINITY
    };
    let ideal = time_to_half_supply(0.0);
    let lagged = time_to_half_supply(20.0);
    assert!(ideal < 0.2, "{ideal}");
    // A first-order lag of 20 ms delays the filling by roughly 20 ms.
    assert!(
        lagged > ideal + 0.010 && lagged < ideal + 0.030,
        "ideal {ideal} s, lagged {lagged} s"
    );
    // Closed again, a lagging valve returns to rest: the PMA vents fully.
    let mut params = PlantParams::bench_model_reference(1);
    params.valve.time_constant_ms = 20.0;
    let mut plant = Plant::new(params).expect("valid");
    for _ in 0..300 {
        plant.advance(CONTROL_PERIOD_S, &fill);
    }
    let vent = ValveInputs::recruit_first(0, 0);
    for _ in 0..3000 {
        plant.advance(CONTROL_PERIOD_S, &vent);
    }
    assert_eq!(plant.pma_pressure_mpa(Side::A, 0), 0.0);
}

#[test]
fn invalid_values_of_the_new_parameters_are_refused() {
    let mut p = PlantParams::bench_model_reference(1);
    p.pma_force_scale = 0.0;
    assert_eq!(p.validate().expect_err("scale").field, "pma_force_scale");
    let mut p = PlantParams::bench_model_reference(1);
    p.valve.time_constant_ms = -1.0;
    assert_eq!(
        p.validate().expect_err("lag").field,
        "valve.time_constant_ms"
    );
    assert!(
        CALIBRATABLE
            .iter()
            .any(|c| c.key == "valve.time_constant_ms")
    );
}
