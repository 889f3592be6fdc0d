//! Accuracy of the coarse physics step (the bench profiles' 1 ms) against
//! the fine reference (0.1 ms), open loop, and the integrator's stability
//! guard for stiff mechanics.

use ankle_model::{Plant, PlantParams, Side, ValveInputs, mechanical_rate_bound_per_s};

const CONTROL_PERIOD_S: f64 = 1.0e-3;
const FINE_STEP_S: f64 = 1.0e-4;
const COARSE_STEP_S: f64 = 1.0e-3;
/// The 20 Hz PWM carrier, in control periods.
const PWM_PERIODS: u32 = 50;

/// Largest differences between two runs.
#[derive(Debug, Default)]
struct Gap {
    angle_deg: f64,
    pressure_kpa: f64,
    force_n: f64,
}

/// Runs `params` for `seconds` with a PWM drive whose duty sweeps over
/// 10..90 % on side A and 90..10 % on side B (2 PMAs recruited on A, 1 on
/// B; the third PMA of A is slack and pulsed too); samples every period.
fn pwm_run(params: PlantParams, seconds: f64) -> Vec<(f64, [f64; 3], f64)> {
    let mut plant = Plant::new(params).expect("valid");
    let recruited = ValveInputs::new(0, 0b0001_0011).recruited_mask;
    let periods = (seconds / CONTROL_PERIOD_S).round() as u32;
    let mut out = Vec::new();
    for k in 0..periods {
        let cycle = k / PWM_PERIODS;
        let phase = k % PWM_PERIODS;
        let duty_a = 5 + (cycle * 9) % 40; // periods of the 50 open on A
        let duty_b = PWM_PERIODS - duty_a;
        let mut open = 0u8;
        if phase < duty_a {
            open |= 0b0000_0111;
        }
        if phase < duty_b {
            open |= 0b0001_0000;
        }
        plant.advance(CONTROL_PERIOD_S, &ValveInputs::new(open, recruited));
        out.push((
            plant.angle_rad().to_degrees(),
            [
                plant.pma_pressure_mpa(Side::A, 0),
                plant.pma_pressure_mpa(Side::A, 2),
                plant.pma_pressure_mpa(Side::B, 0),
            ],
            plant.net_tendon_force_n(),
        ));
    }
    out
}

fn gap(params: PlantParams, seconds: f64) -> Gap {
    let mut fine = params;
    fine.physics_step_s = FINE_STEP_S;
    let mut coarse = params;
    coarse.physics_step_s = COARSE_STEP_S;
    let (a, b) = (pwm_run(fine, seconds), pwm_run(coarse, seconds));
    let mut g = Gap::default();
    for ((angle_a, p_a, f_a), (angle_b, p_b, f_b)) in a.iter().zip(&b) {
        g.angle_deg = g.angle_deg.max((angle_a - angle_b).abs());
        for (x, y) in p_a.iter().zip(p_b) {
            g.pressure_kpa = g.pressure_kpa.max((x - y).abs() * 1e3);
        }
        g.force_n = g.force_n.max((f_a - f_b).abs());
    }
    let swing = a.iter().map(|s| s.0).fold(f64::MIN, f64::max)
        - a.iter().map(|s| s.0).fold(f64::MAX, f64::min);
    println!("{g:?} swing {swing}°");
    g
}

/// Open loop (no controller to hide errors), 4 s of a 20 Hz PWM with a
/// sweeping duty (a 14–15° swing): the 1 ms step follows the 0.1 ms one to
/// within 0.001° of angle, 0.01 kPa of pressure and 0.01 N of net force
/// (measured: 5e-5°, 5e-4 kPa, 8e-4 N; with every effect on 1.4e-4°,
/// 1.3e-3 kPa, 2.9e-3 N), for the paper's plant.
#[test]
fn coarse_step_follows_the_fine_step_for_the_paper_plant() {
    let g = gap(PlantParams::bench_model_reference(4), 4.0);
    assert!(g.angle_deg < 0.001, "{g:?}");
    assert!(g.pressure_kpa < 0.01, "{g:?}");
    assert!(g.force_n < 0.01, "{g:?}");
}

/// The same with every optional effect on: a 2.5 ms valve dead time (not a
/// multiple of either step: the period is split at the switching instant),
/// 3 N PMA hysteresis and 0.2 N m joint friction (whose tanh slopes make
/// the plant refine its step below 1 ms).
#[test]
fn coarse_step_follows_the_fine_step_with_every_effect_on() {
    let mut params = PlantParams::bench_model_reference(4);
    params.valve.dead_time_ms = 2.5;
    params.pma_hysteresis_n = 3.0;
    params.ankle.friction_nm = 0.2;
    let g = gap(params, 4.0);
    assert!(g.angle_deg < 0.001, "{g:?}");
    assert!(g.pressure_kpa < 0.01, "{g:?}");
    assert!(g.force_n < 0.01, "{g:?}");
}

/// With the bench profiles' 3 kg load the mechanics allow a step of
/// 1/|λ|max ≈ 4 ms, so the plant takes the configured 1 ms.
#[test]
fn the_paper_plant_takes_the_configured_step() {
    let mut params = PlantParams::bench_model_reference(4);
    let bound = mechanical_rate_bound_per_s(&params);
    assert!(bound > 150.0 && bound < 300.0, "|λ|max = {bound} 1/s");
    params.physics_step_s = COARSE_STEP_S;
    let plant = Plant::new(params).expect("valid");
    assert_eq!(plant.integration_step_s(), COARSE_STEP_S);
}

/// Without a load the foot's inertia is 18× smaller and the end stops'
/// damping alone gives |λ| ≈ 4000 1/s: a 1 ms RK4 step (h|λ| > 2.78) is
/// outside RK4's stability region while the foot is in a stop. The plant refines its step, and slamming the
/// foot into the +35° stop (thrown at it at 20 rad/s from 34°, vented)
/// stays bounded and matches the 0.1 ms run within 0.05° (measured 0.03°;
/// with the step guard removed the gap is 0.73°).
#[test]
fn a_light_foot_against_the_end_stop_stays_stable_at_the_coarse_step() {
    let mut params = PlantParams::bench_model_reference(1);
    params.ankle.load_mass_kg = 0.0;
    params.physics_step_s = COARSE_STEP_S;
    assert!(mechanical_rate_bound_per_s(&params) * COARSE_STEP_S > 2.8);
    let run = |step_s: f64| {
        let mut p = params;
        p.physics_step_s = step_s;
        let mut plant = Plant::new(p).expect("valid");
        assert!(plant.integration_step_s() * mechanical_rate_bound_per_s(&p) <= 1.0 + 1e-12);
        plant.set_motion(34.0_f64.to_radians(), 20.0);
        let vented = ValveInputs::recruit_first(1, 1);
        let mut angles_deg = Vec::new();
        for _ in 0..1000 {
            plant.advance(CONTROL_PERIOD_S, &vented);
            angles_deg.push(plant.angle_rad().to_degrees());
        }
        angles_deg
    };
    let (fine, coarse) = (run(FINE_STEP_S), run(COARSE_STEP_S));
    let peak = coarse.iter().copied().fold(f64::MIN, f64::max);
    println!(
        "peak {peak}°, coarse vs fine {:?}",
        fine.iter()
            .zip(&coarse)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    );
    assert!(peak > 35.0 && peak < 37.0, "peak {peak}°");
    let worst = fine
        .iter()
        .zip(&coarse)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst < 0.05, "coarse vs fine: {worst}°");
}
