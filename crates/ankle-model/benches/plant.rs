//! Criterion bench: one control period (1 ms: 1 RK4 step at the profiles'
//! 1 ms physics step, 10 at the 0.1 ms reference step) of
//! the plant, with the valves driven like a 20 Hz PWM at 50 % duty (25 ms
//! open, 25 ms closed), so that the chambers fill and vent as in a run.

use ankle_model::{Plant, PlantParams, ValveInputs};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

const CONTROL_PERIOD_S: f64 = 1.0e-3;
const PWM_PERIODS: u32 = 50;

/// Benchmarks `pmas_per_side` PMAs per side with `recruited_mask` engaged
/// and the valves of `pwm_mask` switched by the PWM, at `physics_step_s`.
fn bench_case(
    c: &mut Criterion,
    name: &str,
    pmas_per_side: usize,
    recruited_mask: u8,
    pwm_mask: u8,
    physics_step_s: f64,
) {
    let mut params = PlantParams::bench_model_reference(pmas_per_side);
    params.physics_step_s = physics_step_s;
    let mut plant = Plant::new(params).expect("reference parameters are valid");
    let open = ValveInputs::new(pwm_mask, recruited_mask);
    let closed = ValveInputs::new(0, recruited_mask);
    let mut period = 0u32;
    c.bench_function(name, |b| {
        b.iter(|| {
            let inputs = if period % PWM_PERIODS < PWM_PERIODS / 2 {
                &open
            } else {
                &closed
            };
            plant.advance(black_box(CONTROL_PERIOD_S), black_box(inputs));
            period = period.wrapping_add(1);
            black_box(plant.angle_rad())
        })
    });
}

fn one_control_period(c: &mut Criterion) {
    // S-PMA: A0 and B0 engaged, A0 pulsed.
    bench_case(c, "plant_1ms_s_pma", 1, 0b0001_0001, 0b0000_0001, 1.0e-4);
    // Multi-PMA N = 4 near a peak: 2 agonists pulsed, 1 antagonist vented.
    bench_case(
        c,
        "plant_1ms_multi_pma_4_n2",
        4,
        0b0001_0011,
        0b0000_0011,
        1.0e-4,
    );
    // Worst case: all 8 PMAs engaged, the 4 of side A pulsed.
    bench_case(
        c,
        "plant_1ms_multi_pma_4_all",
        4,
        0b1111_1111,
        0b0000_1111,
        1.0e-4,
    );
    // The profiles' 1 ms physics step (1 RK4 step per period).
    bench_case(
        c,
        "plant_1ms_s_pma_step_1ms",
        1,
        0b0001_0001,
        0b0000_0001,
        1.0e-3,
    );
    bench_case(
        c,
        "plant_1ms_multi_pma_4_n2_step_1ms",
        4,
        0b0001_0011,
        0b0000_0011,
        1.0e-3,
    );
    bench_case(
        c,
        "plant_1ms_multi_pma_4_all_step_1ms",
        4,
        0b1111_1111,
        0b0000_1111,
        1.0e-3,
    );
    // The N = 4 case at a 0.2 ms physics step (5 RK4 steps per period).
    bench_case(
        c,
        "plant_1ms_multi_pma_4_n2_step_0_2ms",
        4,
        0b0001_0011,
        0b0000_0011,
        2.0e-4,
    );
}

criterion_group!(benches, one_control_period);
criterion_main!(benches);
