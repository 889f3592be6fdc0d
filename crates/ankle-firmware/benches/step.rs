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

use ankle_firmware::{
    Board, ControlConfig, Controller, ControllerKind, LoadForceSource, Mode, Parametric, Side,
    Trajectory,
};
use criterion::{Criterion, criterion_group, criterion_main};

struct SyntheticBoard {
    now_us: u64,
    valves: (u8, u8),
}

impl Board for SyntheticBoard {
    fn set_valves(&mut self, mask_a: u8, mask_b: u8) {
        self.valves = (mask_a, mask_b);
    }
    fn encoder_counts(&mut self) -> i32 {
        let t = self.now_us as f64 * 1e-6;
        (19.0 * (t - 0.05).sin() / 0.036) as i32
    }
    fn force_n(&mut self) -> f32 {
        let t = self.now_us as f32 * 1e-6;
        40.0 * t.sin()
    }
    fn pressure_mpa(&mut self, side: Side) -> f32 {
        let t = self.now_us as f32 * 1e-6;
        match side {
            Side::A => 0.2 + 0.1 * t.sin(),
            Side::B => 0.2 - 0.1 * t.sin(),
        }
    }
    fn now_us(&self) -> u64 {
        self.now_us
    }
}

fn running_controller(
    source: LoadForceSource,
    kind: ControllerKind,
) -> (Controller, SyntheticBoard) {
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
    let board = SyntheticBoard {
        now_us: 1_000_000,
        valves: (0, 0),
    };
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
                    board.now_us += 1_000;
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
                        board.now_us += 1_000;
                        let t0 = std::time::Instant::now();
                        black_box(ctl.step(&mut board));
                        total += t0.elapsed();
                        for _ in 0..49 {
                            board.now_us += 1_000;
                            black_box(ctl.step(&mut board));
                        }
                    }
                    total
                })
            },
        );
        black_box(board.valves);
    }
}

criterion_group!(benches, bench_step);
criterion_main!(benches);
