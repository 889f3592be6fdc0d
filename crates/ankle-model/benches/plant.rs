//! Criterion bench: one control period (1 ms = 10 RK4 steps at 0.1 ms) of the plant.

use ankle_model::{Plant, PlantParams, Side, ValveInputs};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn one_control_period(c: &mut Criterion) {
    let params = PlantParams::bench_model_reference(4);
    let mut plant = Plant::new(params).expect("reference parameters are valid");
    // Agonist A: 2 recruited, one open; antagonist B: 1 recruited, vented.
    let inputs = ValveInputs::new(0, 0b0001_0011).with_valve(Side::A, 0, true);
    c.bench_function("plant_control_period_1ms_multi_pma_4", |b| {
        b.iter(|| {
            plant.advance(black_box(1.0e-3), black_box(&inputs));
            if plant.time_s() > 2.0 {
                plant.reset(0.0);
            }
            black_box(plant.angle_rad())
        })
    });
}

criterion_group!(benches, one_control_period);
criterion_main!(benches);
