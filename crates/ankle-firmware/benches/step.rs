//! Cost of one `Controller::step` (one 1 ms control period) on the host.
//!
//! The board is a cheap synthetic one (the encoder follows the reference
//! with a lag, force and pressures vary smoothly) so the measured time is the
//! core's, not a plant's. Cases: a plain period and a recruitment period
//! (first of a PWM period), Multi-PMA N = 4, sine reference: the paper's
//! law with both load-force sources, and the model-based law
//! (`ControllerKind::ModelBased`, named `model_law`). The estimated
//! Cortex-M3 cost is in the crate docs (`src/lib.rs`, "Cycle budget") and
//! `src/law/model_based.rs` ("Cost").
//!
//! Run: `cargo bench -p ankle-firmware --bench step`.

use std::hint::black_box;

use ankle_firmware::scripted_board::ScriptedBoard;
use ankle_firmware::{
    ControlConfig, Controller, ControllerKind, LoadForceSource, Mode, Parametric, Trajectory,
};
use criterion::{Criterion, criterion_group, criterion_main};

/// One control period later on the crate's test double, with synthetic
/// readings of a sine-tracking ankle (set outside the timed step).
fn advance(board: &mut ScriptedBoard) {
    board.now_us += 1_000;
    let t = board.now_us as f64 * 1e-6;
    board.counts = (19.0 * (t - 0.05).sin() / 0.036) as i32;
    let t = t as f32;
    board.force_n = 40.0 * t.sin();
    board.pressure_a_mpa = 0.2 + 0.1 * t.sin();
    board.pressure_b_mpa = 0.2 - 0.1 * t.sin();
}

fn running_controller(
    source: LoadForceSource,
    kind: ControllerKind,
) -> (Controller, ScriptedBoard) {
    let mut cfg = ControlConfig::paper(Mode::MultiPma, 4);
    cfg.load_force_source = source;
    cfg.controller = kind;
    cfg.heartbeat_timeout_ms = 0;
    let mut ctl = Controller::with_config(cfg).expect("valid paper config");
    ctl.set_trajectory(Trajectory::Parametric(Parametric::Sine {
        amplitude_deg: 20.0,
        omega_rad_s: 1.0,
        offset_deg: 0.0,
        duration_s: 1.0e6,
    }))
    .expect("valid trajectory");
    ctl.arm().expect("arm");
    ctl.start().expect("start");
    let mut board = ScriptedBoard::new();
    board.now_us = 999_000;
    advance(&mut board);
    (ctl, board)
}

fn bench_step(c: &mut Criterion) {
    for (name, source, kind) in [
        (
            "transducer",
            LoadForceSource::Transducer,
            ControllerKind::Paper,
        ),
        ("model", LoadForceSource::Model, ControllerKind::Paper),
        (
            "model_law",
            LoadForceSource::Transducer,
            ControllerKind::ModelBased,
        ),
    ] {
        let (mut ctl, mut board) = running_controller(source, kind);
        c.bench_function(
            &format!("step/multi4_sine/{name}/mean_over_pwm_period"),
            |b| {
                b.iter(|| {
                    advance(&mut board);
                    black_box(ctl.step(&mut board))
                })
            },
        );
        // Only the recruitment periods (the first of every 50): time it, run 49 untimed.
        let (mut ctl, mut board) = running_controller(source, kind);
        c.bench_function(
            &format!("step/multi4_sine/{name}/recruitment_period"),
            |b| {
                b.iter_custom(|iters| {
                    let mut total = std::time::Duration::ZERO;
                    for _ in 0..iters {
                        advance(&mut board);
                        let t0 = std::time::Instant::now();
                        black_box(ctl.step(&mut board));
                        total += t0.elapsed();
                        for _ in 0..49 {
                            advance(&mut board);
                            black_box(ctl.step(&mut board));
                        }
                    }
                    total
                })
            },
        );
        black_box(board.last_valves);
    }
}

criterion_group!(benches, bench_step);
criterion_main!(benches);
