//! Behaviour of the integrated plant: energy and sign sanity, air, valves,
//! faults, determinism.

use ankle_model::{MAX_PMAS_PER_SIDE, Plant, PlantParams, Sensors, Side, ValveFault, ValveInputs};

const CONTROL_PERIOD_S: f64 = 1.0e-3;

fn plant(pmas_per_side: usize) -> Plant {
    Plant::new(PlantParams::bench_model_reference(pmas_per_side)).expect("reference set is valid")
}

fn run(plant: &mut Plant, inputs: &ValveInputs, seconds: f64) {
    let periods = (seconds / CONTROL_PERIOD_S).round() as usize;
    for _ in 0..periods {
        plant.advance(CONTROL_PERIOD_S, inputs);
    }
}

/// A vented ankle released at 20° settles at the bottom θ = 0 and never
/// gains energy: E = ½Jθ̇² + ((m1+2m2)/2) g d1 (1 − cos θ) is non-increasing
/// at every control period. With the calibrated c = 1.5 N m s/rad the swing
/// is overdamped (ζ = c / (2 √(J T_m)) = 1.5 / (2 √(0.0939 · 5.484)) = 1.05),
/// so the test lowers c to 0.3 (ζ = 0.21) to make it swing through the bottom.
#[test]
fn vented_ankle_settles_at_bottom_and_never_gains_energy() {
    let mut params = PlantParams::bench_model_reference(1);
    params.ankle.damping_nms_per_rad = 0.3;
    let mut plant = Plant::new(params).expect("valid");
    plant.reset(20.0_f64.to_radians());
    let vented = ValveInputs::default();
    let mut energy = plant.mechanical_energy_j();
    assert!(energy > 0.3, "starts with potential energy: {energy}");
    let mut crossed_zero = false;
    for _ in 0..10_000 {
        plant.advance(CONTROL_PERIOD_S, &vented);
        let now = plant.mechanical_energy_j();
        assert!(now <= energy + 1e-12, "energy rose from {energy} to {now}");
        energy = now;
        crossed_zero |= plant.angle_rad() < 0.0;
    }
    assert!(
        crossed_zero,
        "an underdamped pendulum overshoots the bottom"
    );
    assert!(plant.angle_rad().abs() < 1e-3_f64.to_radians());
    assert!(energy < 1e-9);
}

/// With one exhausted PMA recruited on each side, the ankle still settles
/// at θ = 0 (both sides at ε0 = 2 mm, where b(ε) < 0 gives no force).
#[test]
fn vented_recruited_pair_settles_at_bottom() {
    let mut plant = plant(2);
    plant.reset((-15.0_f64).to_radians());
    run(&mut plant, &ValveInputs::recruit_first(1, 1), 5.0);
    assert!(
        plant.angle_rad().abs() < 0.01_f64.to_radians(),
        "θ = {}",
        plant.angle_rad()
    );
}

/// Inflating side A rotates the ankle positive and side A's pressure rises
/// towards the supply; inflating side B rotates it negative.
#[test]
fn inflating_a_rotates_positive_and_b_negative() {
    let mut a = plant(1);
    let inflate_a = ValveInputs::recruit_first(1, 1).with_valve(Side::A, 0, true);
    run(&mut a, &inflate_a, 0.5);
    assert!(
        a.angle_rad() > 5.0_f64.to_radians(),
        "θ = {}",
        a.angle_rad()
    );
    assert!(a.pma_pressure_mpa(Side::A, 0) > 0.3);
    assert!(a.pma_pressure_mpa(Side::A, 0) <= 0.4 + 1e-3);
    assert!(a.net_tendon_force_n() > 0.0);

    let mut b = plant(1);
    let inflate_b = ValveInputs::recruit_first(1, 1).with_valve(Side::B, 0, true);
    run(&mut b, &inflate_b, 0.5);
    assert!(
        b.angle_rad() < -5.0_f64.to_radians(),
        "θ = {}",
        b.angle_rad()
    );
}

/// At equilibrium with side A inflated to 0.4 MPa, the PMA torque balances
/// gravity (eq 9–12 at θ̈ = θ̇ = 0): (F_A − F_B) r = T_m(θ).
#[test]
fn static_equilibrium_balances_gravity() {
    let mut plant = plant(1);
    let inputs = ValveInputs::recruit_first(1, 1).with_valve(Side::A, 0, true);
    run(&mut plant, &inputs, 3.0);
    assert!(plant.angular_velocity_rad_s().abs() < 1e-6);
    let gravity = plant.params().ankle.gravity_torque_nm(plant.angle_rad());
    assert!((plant.pma_torque_nm() - gravity).abs() < 1e-4);
    assert!((plant.pma_pressure_mpa(Side::A, 0) - 0.4).abs() < 1e-4);
}

/// More recruited PMAs on the agonist lift the load further.
#[test]
fn more_recruited_pmas_lift_further() {
    let angle_with = |n: usize| {
        let mut plant = plant(4);
        let mut inputs = ValveInputs::recruit_first(n, 1);
        for pma in 0..n {
            inputs = inputs.with_valve(Side::A, pma, true);
        }
        run(&mut plant, &inputs, 2.0);
        plant.angle_rad()
    };
    let (one, two, four) = (angle_with(1), angle_with(2), angle_with(4));
    assert!(one < two && two < four, "{one} {two} {four}");
}

/// A valve opened to a non-recruited PMA inflates it but gives no force.
#[test]
fn slack_pma_inflates_without_force() {
    let mut plant = plant(2);
    let inputs = ValveInputs::recruit_first(1, 1).with_valve(Side::A, 1, true);
    run(&mut plant, &inputs, 0.5);
    assert!(plant.pma_pressure_mpa(Side::A, 1) > 0.35);
    assert_eq!(plant.tendon_force_n(Side::A), 0.0);
    assert!(plant.angle_rad().abs() < 1e-9);
}

/// Supply air is counted only while filling; closing every valve vents the
/// PMAs back to 0 MPa gauge without drawing more air.
#[test]
fn supply_air_counts_filling_only() {
    let mut plant = plant(1);
    run(&mut plant, &ValveInputs::recruit_first(1, 1), 0.2);
    assert_eq!(plant.supply_air_used_g(), 0.0);
    run(
        &mut plant,
        &ValveInputs::recruit_first(1, 1).with_valve(Side::A, 0, true),
        0.5,
    );
    let used = plant.supply_air_used_g();
    // A 24.5 cm³ chamber at 0.4 MPa gauge holds about 0.15 g of air.
    assert!(used > 0.1 && used < 0.5, "used {used} g");
    run(&mut plant, &ValveInputs::recruit_first(1, 1), 1.0);
    assert_eq!(plant.supply_air_used_g(), used);
    assert!(plant.pma_pressure_mpa(Side::A, 0).abs() < 1e-3);
}

/// Each switching of a valve counts once.
#[test]
fn valve_switchings_are_counted() {
    let mut plant = plant(2);
    let base = ValveInputs::recruit_first(2, 1);
    let open = base
        .with_valve(Side::A, 0, true)
        .with_valve(Side::A, 1, true);
    for _ in 0..3 {
        plant.advance(CONTROL_PERIOD_S, &open);
        plant.advance(CONTROL_PERIOD_S, &base);
    }
    assert_eq!(plant.valve_switch_count(), 12);
}

/// A valve dead time of 5 ms delays the opening by 5 control periods.
#[test]
fn dead_time_delays_the_valve() {
    let mut params = PlantParams::bench_model_reference(1);
    params.valve.dead_time_ms = 5.0;
    let mut plant = Plant::new(params).expect("valid");
    let open = ValveInputs::recruit_first(1, 1).with_valve(Side::A, 0, true);
    for _ in 0..5 {
        plant.advance(CONTROL_PERIOD_S, &open);
        assert_eq!(
            plant.valve_open_mask(),
            0,
            "still closed at {} s",
            plant.time_s()
        );
        assert_eq!(plant.pma_pressure_mpa(Side::A, 0), 0.0);
    }
    plant.advance(CONTROL_PERIOD_S, &open);
    assert_eq!(plant.valve_open_mask(), 0b1);
    assert!(plant.pma_pressure_mpa(Side::A, 0) > 0.0);
}

/// A valve stuck closed never fills its PMA; one stuck open fills it
/// without a command.
#[test]
fn stuck_valves_ignore_commands() {
    let mut params = PlantParams::bench_model_reference(2);
    params.faults.valve_faults[0][0] = ValveFault::StuckClosed;
    params.faults.valve_faults[1][1] = ValveFault::StuckOpen;
    let mut plant = Plant::new(params).expect("valid");
    let inputs = ValveInputs::recruit_first(2, 2).with_valve(Side::A, 0, true);
    run(&mut plant, &inputs, 0.3);
    // Only the compression of the vented chamber as side A stretches.
    assert!(plant.pma_pressure_mpa(Side::A, 0).abs() < 0.005);
    assert!(plant.pma_pressure_mpa(Side::B, 1) > 0.3);
    assert!(plant.angle_rad() < 0.0);
}

/// A leak orifice holds an open PMA below the supply pressure and empties a
/// closed one.
#[test]
fn leak_holds_pressure_below_supply() {
    let mut params = PlantParams::bench_model_reference(1);
    params.faults.leak_diameter_mm[0][0] = 0.8;
    let mut leaky = Plant::new(params).expect("valid");
    let mut tight = plant(1);
    let inputs = ValveInputs::recruit_first(1, 1).with_valve(Side::A, 0, true);
    run(&mut leaky, &inputs, 2.0);
    run(&mut tight, &inputs, 2.0);
    let (p_leaky, p_tight) = (
        leaky.pma_pressure_mpa(Side::A, 0),
        tight.pma_pressure_mpa(Side::A, 0),
    );
    assert!(p_leaky < p_tight - 0.02, "leaky {p_leaky} tight {p_tight}");
    assert!(leaky.angle_rad() < tight.angle_rad());
}

/// The end stop holds the foot near 35° when all four PMAs of side A pull
/// with no load and no antagonist engaged.
#[test]
fn end_stop_limits_rotation() {
    let mut params = PlantParams::bench_model_reference(4);
    params.ankle.load_mass_kg = 0.0;
    let mut plant = Plant::new(params).expect("valid");
    let mut inputs = ValveInputs::recruit_first(4, 0);
    for pma in 0..MAX_PMAS_PER_SIDE {
        inputs = inputs.with_valve(Side::A, pma, true);
    }
    let mut max_deg: f64 = 0.0;
    for _ in 0..2000 {
        plant.advance(CONTROL_PERIOD_S, &inputs);
        max_deg = max_deg.max(plant.angle_rad().to_degrees());
    }
    assert!(max_deg > 34.9 && max_deg < 36.5, "max {max_deg}°");
}

/// Coulomb friction only takes energy out, and the foot comes to rest
/// within the band where gravity cannot beat it:
/// |θ| ≤ asin(T_f / T_m amplitude) = asin(0.2 / 5.484) = 2.09°.
#[test]
fn friction_dissipates_and_holds_within_its_band() {
    let mut params = PlantParams::bench_model_reference(1);
    params.ankle.friction_nm = 0.2;
    params.ankle.damping_nms_per_rad = 0.3;
    let mut plant = Plant::new(params).expect("valid");
    plant.reset(20.0_f64.to_radians());
    let mut energy = plant.mechanical_energy_j();
    for _ in 0..5000 {
        plant.advance(CONTROL_PERIOD_S, &ValveInputs::default());
        let now = plant.mechanical_energy_j();
        assert!(now <= energy + 1e-12, "energy rose from {energy} to {now}");
        energy = now;
    }
    assert!(plant.angular_velocity_rad_s().abs() < 1e-3);
    assert!(plant.angle_rad().abs() < (0.2_f64 / 5.48379).asin() + 1e-4);
}

/// PMA hysteresis of h = 4 N: a shortening PMA pulls h/2 less than the
/// static model, a lengthening one h/2 more.
#[test]
fn hysteresis_splits_the_force_by_direction() {
    let mut params = PlantParams::bench_model_reference(1);
    params.pma_hysteresis_n = 4.0;
    let mut plant = Plant::new(params).expect("valid");
    let inputs = ValveInputs::recruit_first(1, 0).with_valve(Side::A, 0, true);
    run(&mut plant, &inputs, 2.0);
    let angle = plant.angle_rad();
    let p_mpa = plant.pma_pressure_mpa(Side::A, 0);
    let eps_mm = plant.contraction_mm(Side::A);
    let static_n = params.pma_force.force_n(eps_mm, p_mpa);
    plant.set_motion(angle, 1.0); // side A shortening
    assert!((plant.tendon_force_n(Side::A) - (static_n - 2.0)).abs() < 1e-6);
    plant.set_motion(angle, -1.0); // side A lengthening
    assert!((plant.tendon_force_n(Side::A) - (static_n + 2.0)).abs() < 1e-6);
}

/// The physics step, not the caller's period, sets the integration: 1 ms in
/// one call or in ten 0.1 ms calls gives the same state.
#[test]
fn advance_is_independent_of_the_control_period() {
    let inputs = ValveInputs::recruit_first(1, 1).with_valve(Side::A, 0, true);
    let mut coarse = plant(1);
    let mut fine = plant(1);
    for _ in 0..200 {
        coarse.advance(1.0e-3, &inputs);
        for _ in 0..10 {
            fine.advance(1.0e-4, &inputs);
        }
    }
    assert!((coarse.angle_rad() - fine.angle_rad()).abs() < 1e-12);
    assert!((coarse.time_s() - 0.2).abs() < 1e-9);
}

/// Same parameters, inputs and seed → identical plant and sensor readings.
#[test]
fn same_seed_same_run() {
    let record = |seed: u64| {
        let mut params = PlantParams::bench_model_reference(4);
        params.sensors.force_noise_std_n = 0.5;
        let mut plant = Plant::new(params).expect("valid");
        let mut sensors = Sensors::new(&params.sensors, seed).expect("valid");
        let mut samples = Vec::new();
        for period in 0..1500u32 {
            let open = period % 50 < 30;
            let inputs = ValveInputs::recruit_first(2, 1)
                .with_valve(Side::A, 0, open)
                .with_valve(Side::A, 1, open);
            plant.advance(CONTROL_PERIOD_S, &inputs);
            samples.push((
                sensors.encoder.counts(plant.angle_rad()),
                sensors.force.read_n(plant.net_tendon_force_n()).to_bits(),
                plant.snapshot(),
            ));
        }
        samples
    };
    assert_eq!(record(3), record(3));
    assert_ne!(record(3), record(4));
}

/// Out-of-range parameters are rejected with their name.
#[test]
fn invalid_parameters_are_rejected() {
    let mut params = PlantParams::bench_model_reference(5);
    assert_eq!(Plant::new(params).unwrap_err().field, "pmas_per_side");
    params.pmas_per_side = 2;
    params.physics_step_s = 0.0;
    assert_eq!(Plant::new(params).unwrap_err().field, "physics_step_s");
    params.physics_step_s = 1e-4;
    params.valve.discharge_coefficient = f64::NAN;
    let err = Plant::new(params).unwrap_err();
    assert_eq!(err.field, "valve.discharge_coefficient");
    assert!(err.to_string().contains("valve.discharge_coefficient"));
}

/// Random valve and recruitment patterns (seeded) for 3 s on N = 4: the
/// state stays finite, the foot within the end stops (+2°), every gauge
/// pressure within [−0.1, 0.5] MPa (supply 0.4 plus compression), and the
/// supply air never decreases.
#[test]
fn random_inputs_keep_the_state_physical() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(11);
    let mut plant = plant(4);
    let mut inputs = ValveInputs::default();
    let mut air_g = 0.0;
    for period in 0..3000 {
        if period % 7 == 0 {
            inputs = ValveInputs::new(rng.random(), rng.random());
        }
        plant.advance(CONTROL_PERIOD_S, &inputs);
        let snap = plant.snapshot();
        assert!(snap.angle_rad.is_finite() && snap.angular_velocity_rad_s.is_finite());
        assert!(
            snap.angle_rad.abs().to_degrees() < 37.0,
            "θ = {}°",
            snap.angle_rad.to_degrees()
        );
        for side in snap.pressure_mpa {
            for p in side {
                assert!((-0.1..=0.5).contains(&p), "p = {p} MPa at period {period}");
            }
        }
        assert!(snap.supply_air_used_g >= air_g);
        air_g = snap.supply_air_used_g;
    }
}

/// Out-of-range PMA indices are ignored, never a panic.
#[test]
fn out_of_range_pma_indices_are_ignored() {
    let inputs = ValveInputs::default()
        .with_valve(Side::B, 4, true)
        .with_valve(Side::A, 99, true);
    assert_eq!(inputs.open_mask, 0);
    assert!(!inputs.is_open(Side::A, 7));
    let plant = plant(2);
    assert_eq!(plant.pma_pressure_mpa(Side::A, 3), 0.0);
    assert_eq!(ankle_model::pma_bit(Side::B, 3), 0b1000_0000);
}
