//! Unit tests of the core's logic against a scripted test board (the closed
//! loop against the real plant is tested in `ankle-emulator`).

extern crate std;

use std::vec::Vec;

use crate::board::{Board, Side, first_n_mask};
use crate::config::{ConfigError, ControlConfig, LoadForceSource, Mode, PidGains};
use crate::controller::{Controller, StateFlags, StepOutput};
use crate::pid::{Pid, RateEstimator};
use crate::pwm::{PwmGenerator, duty_permille_from_pct};
use crate::recruitment::{
    ForceMatch, PeriodMeans, Recruiter, Recruitment, antagonist_count, decide, force_matched_count,
    next_agonist_count,
};
use crate::safety::{
    BenchState, Command, CommandError, INTERNAL_CLOCK_BACKWARDS, INTERNAL_TABLE_UNDERRUN, Reason,
    SENSOR_ENCODER_JUMP, SENSOR_FORCE_INVALID, SENSOR_PRESSURE_A_INVALID,
    SENSOR_PRESSURE_B_INVALID,
};
use crate::trajectory::{Progress, Reference, TablePoint, Trajectory, TrajectoryError};

// ----------------------------------------------------------------- test board

/// A scripted board: the test sets the readings, the board records the valves.
struct TestBoard {
    now_us: u64,
    counts: i32,
    force_n: f32,
    pressure_a_mpa: f32,
    pressure_b_mpa: f32,
    valves: Vec<(u8, u8)>,
}

impl TestBoard {
    fn new() -> Self {
        Self {
            now_us: 0,
            counts: 0,
            force_n: 0.0,
            pressure_a_mpa: 0.0,
            pressure_b_mpa: 0.0,
            valves: Vec::new(),
        }
    }

    fn set_angle_deg(&mut self, angle_deg: f32) {
        self.counts = libm::roundf(angle_deg / crate::board::DEG_PER_COUNT) as i32;
    }

    fn last_valves(&self) -> (u8, u8) {
        *self.valves.last().expect("step called")
    }

    /// Advance the clock one control period and step the controller.
    fn tick(&mut self, ctl: &mut Controller) -> StepOutput {
        self.now_us += 1_000;
        ctl.step(self)
    }
}

impl Board for TestBoard {
    fn set_valves(&mut self, mask_a: u8, mask_b: u8) {
        self.valves.push((mask_a, mask_b));
    }
    fn encoder_counts(&mut self) -> i32 {
        self.counts
    }
    fn force_n(&mut self) -> f32 {
        self.force_n
    }
    fn pressure_mpa(&mut self, side: Side) -> f32 {
        match side {
            Side::A => self.pressure_a_mpa,
            Side::B => self.pressure_b_mpa,
        }
    }
    fn now_us(&self) -> u64 {
        self.now_us
    }
}

fn sine(amplitude_deg: f32, duration_s: f32) -> Trajectory {
    Trajectory::Sine {
        amplitude_deg,
        omega_rad_s: 1.0,
        offset_deg: 0.0,
        duration_s,
    }
}

fn hold(angle_deg: f32, duration_s: f32) -> Trajectory {
    Trajectory::Step {
        from_deg: angle_deg,
        to_deg: angle_deg,
        at_s: 0.0,
        duration_s,
    }
}

fn config(mode: Mode, n: u8) -> ControlConfig {
    ControlConfig::paper(mode, n)
}

/// Configured, trajectory loaded, armed, started; heartbeat at t = 0.
fn running(cfg: ControlConfig, trajectory: Trajectory) -> (Controller, TestBoard) {
    let mut ctl = Controller::with_config(cfg).expect("valid config");
    ctl.set_trajectory(trajectory).expect("valid trajectory");
    ctl.arm().expect("arm");
    ctl.start().expect("start");
    (ctl, TestBoard::new())
}

fn assert_safe(out: &StepOutput, board: &TestBoard, reason: Reason) {
    let change = out.state_change.expect("a state change");
    assert_eq!(change.state, BenchState::SafeState);
    assert_eq!(change.reason, reason);
    assert_eq!(out.fault.map(|f| f.reason), Some(reason));
    assert_eq!(board.last_valves(), (0, 0), "all valves closed");
    assert_eq!(out.sample.valve_mask(), 0);
    assert_ne!(out.sample.flags & StateFlags::SAFE_STATE, 0);
    assert_ne!(out.sample.flags & StateFlags::FAULT, 0);
}

// ------------------------------------------------------------------ config

#[test]
fn paper_configs_validate_and_bad_ones_are_named() {
    for (mode, n) in [
        (Mode::SPma, 1),
        (Mode::DPma, 2),
        (Mode::MultiPma, 2),
        (Mode::MultiPma, 4),
    ] {
        assert_eq!(config(mode, n).validate(), Ok(()));
    }
    assert!(matches!(
        config(Mode::MultiPma, 5).validate(),
        Err(ConfigError::PmaCount {
            pmas_per_side: 5,
            ..
        })
    ));
    assert!(matches!(
        config(Mode::DPma, 1).validate(),
        Err(ConfigError::PmaCount { .. })
    ));
    let mut c = config(Mode::SPma, 1);
    c.pwm_period_us = 50_500;
    assert!(matches!(c.validate(), Err(ConfigError::Periods { .. })));
    let mut c = config(Mode::SPma, 1);
    c.gains.kp_pct_per_deg = f32::NAN;
    assert_eq!(
        c.validate(),
        Err(ConfigError::NotFinite {
            field: "gains.kp_pct_per_deg"
        })
    );
    let mut c = config(Mode::SPma, 1);
    c.limits.angle_min_deg = 10.0;
    c.limits.angle_max_deg = -10.0;
    assert!(matches!(c.validate(), Err(ConfigError::AngleLimits { .. })));
    let mut c = config(Mode::SPma, 1);
    c.telemetry_divider = 0;
    assert_eq!(c.validate(), Err(ConfigError::TelemetryDivider));
    let mut c = config(Mode::SPma, 1);
    c.actuator.pulley_radius_m = 0.0;
    assert!(matches!(c.validate(), Err(ConfigError::OutOfRange { .. })));
}

#[test]
fn experiment_gains_are_the_papers_per_radian_values_in_degrees() {
    // Kp = 1000 %/rad = 1000 · π/180 %/° = 17.453 %/°; Kd = 50 %/(rad/s) = 0.87266 %/(°/s).
    assert!((PidGains::EXPERIMENT.kp_pct_per_deg - 17.4533).abs() < 1e-3);
    assert!((PidGains::EXPERIMENT.kd_pct_s_per_deg - 0.872_66).abs() < 1e-4);
}

// -------------------------------------------------------------- PMA model

#[test]
fn eq13_matches_bench_model_sanity_values() {
    // BENCH-MODEL.md §2: F(0, 0.4) = 133.088 N, F(10, 0.4) = 88.605 N,
    // F(20, 0.4) = 54.552 N, F(30, 0.4) = 23.369 N.
    let act = crate::config::ActuatorModel::PAPER;
    for (eps, f) in [
        (0.0, 133.088),
        (10.0, 88.605),
        (20.0, 54.552),
        (30.0, 23.369),
    ] {
        assert!((act.force_n(eps, 0.4) - f).abs() < 0.01, "F({eps}, 0.4)");
    }
    // Clamped at 0 beyond ≈ 37 mm; vented and stretched it still pulls: b(−10) > 0.
    assert_eq!(act.force_n(45.0, 0.4), 0.0);
    assert!(act.force_n(-10.0, 0.0) > 30.0);
    // eq 17: at θ = 10°, r θ = 45 mm · 0.17453 = 7.854 mm.
    assert!((act.contraction_mm(Side::A, 10.0) - 9.854).abs() < 1e-3);
    assert!((act.contraction_mm(Side::B, 10.0) + 5.854).abs() < 1e-3);
}

// ------------------------------------------------------------------- PID

#[test]
fn pid_sign_follows_error_and_rate() {
    let gains = PidGains {
        kp_pct_per_deg: 10.0,
        ki_pct_per_deg_s: 0.0,
        kd_pct_s_per_deg: 1.0,
    };
    let mut pid = Pid::new();
    assert!((pid.update(&gains, 2.0, 0.0, 1e-3).command_pct - 20.0).abs() < 1e-5);
    assert!((pid.update(&gains, -2.0, 0.0, 1e-3).command_pct + 20.0).abs() < 1e-5);
    // Moving faster than θd (rate error −5 °/s) brakes: 10·1 + 1·(−5) = 5.
    assert!((pid.update(&gains, 1.0, -5.0, 1e-3).command_pct - 5.0).abs() < 1e-5);
    // Clipped to ±100 and flagged.
    let out = pid.update(&gains, 50.0, 0.0, 1e-3);
    assert_eq!(out.command_pct, 100.0);
    assert!(out.saturated);
}

#[test]
fn pid_integrator_does_not_wind_up_while_saturated() {
    let gains = PidGains {
        kp_pct_per_deg: 20.0,
        ki_pct_per_deg_s: 50.0,
        kd_pct_s_per_deg: 0.0,
    };
    let mut pid = Pid::new();
    // 1 s of a 10° error: P alone saturates (200 %), the integral must not grow.
    for _ in 0..1000 {
        pid.update(&gains, 10.0, 0.0, 1e-3);
    }
    assert_eq!(pid.integral_pct(), 0.0);
    // The error reverses: the command reverses at once (no wound-up integral to unwind).
    let out = pid.update(&gains, -1.0, 0.0, 1e-3);
    assert!(out.command_pct < -19.0, "u = {}", out.command_pct);
    // Unsaturated, the integral does integrate: 1 s of 1° at 50 %/(°·s) = 50 %.
    let mut pid = Pid::new();
    for _ in 0..1000 {
        pid.update(&gains, 1.0, 0.0, 1e-3);
    }
    assert!(
        (pid.integral_pct() - 50.0).abs() < 0.1,
        "{}",
        pid.integral_pct()
    );
}

#[test]
fn rate_estimator_reads_a_constant_speed() {
    let mut est = RateEstimator::new();
    let mut last = 0.0;
    // 10 counts per ms = 0.36 °/ms = 360 °/s.
    for k in 0..40 {
        last = est.push(10 * k, 1e-3);
    }
    assert!((last - 360.0).abs() < 1e-3, "{last}");
}

// ------------------------------------------------------------------- PWM

#[test]
fn pwm_open_time_over_a_period_equals_duty() {
    // Open periods = duty · 50 rounded (a half rounds down): within ±0.5 ms.
    let open_periods = |duty: u16| {
        let mut pwm = PwmGenerator::new(50_000, 1_000);
        (0..50)
            .filter(|_| {
                let on = pwm.is_on(duty);
                pwm.advance();
                on
            })
            .count()
    };
    for duty in 0..=1000u16 {
        let exact_ms = f32::from(duty) * 0.05;
        assert!(
            (open_periods(duty) as f32 - exact_ms).abs() <= 0.5,
            "duty {duty}‰"
        );
    }
    for (duty, open_ms) in [
        (0, 0),
        (1, 0),
        (11, 1),
        (250, 12),
        (500, 25),
        (740, 37),
        (990, 49),
        (1000, 50),
    ] {
        let mut pwm = PwmGenerator::new(50_000, 1_000);
        let mut open = 0;
        let mut starts = 0;
        for _ in 0..50 {
            if pwm.is_period_start() {
                starts += 1;
            }
            if pwm.is_on(duty) {
                open += 1;
            }
            pwm.advance();
        }
        assert_eq!(open, open_ms, "duty {duty}‰");
        assert_eq!(starts, 1);
        assert!(pwm.is_period_start(), "wraps after 50 ms");
    }
    assert_eq!(duty_permille_from_pct(-37.26), 373);
    assert_eq!(duty_permille_from_pct(250.0), 1000);
}

#[test]
fn controller_pwm_opens_the_recruited_valves_of_the_commanded_side() {
    // D-PMA, θd = 1°, θ = 0: u = 17.45 %·1 → side A at 175 ‰ → 9 of 50 ms open.
    let (mut ctl, mut board) = running(config(Mode::DPma, 2), hold(1.0, 10.0));
    ctl.heartbeat(0);
    let mut open_a = 0;
    for _ in 0..50 {
        let out = board.tick(&mut ctl);
        assert_eq!(out.sample.duty_a_permille, 175);
        assert_eq!(out.sample.duty_b_permille, 0);
        let (a, b) = board.last_valves();
        assert!(
            a == 0 || a == 0b11,
            "both recruited A valves share the signal"
        );
        assert_eq!(b, 0, "side B vents");
        open_a += usize::from(a != 0);
    }
    assert_eq!(open_a, 9);
    // θ above θd (and rising): u < 0 → side B.
    board.set_angle_deg(1.5);
    let out = board.tick(&mut ctl);
    assert_eq!(out.sample.state, BenchState::Running);
    assert_eq!(out.sample.duty_a_permille, 0);
    assert!(out.sample.duty_b_permille > 0);
    assert_eq!(board.last_valves(), (0, 0b11));
}

// ------------------------------------------------------------ recruitment

fn fm(net_load_n: f32, antagonist_force_n: f32, single_force_n: f32) -> ForceMatch {
    ForceMatch {
        net_load_n,
        antagonist_force_n,
        single_force_n,
        agonist_error_deg: 0.0,
    }
}

fn with_error(f: ForceMatch, agonist_error_deg: f32) -> ForceMatch {
    ForceMatch {
        agonist_error_deg,
        ..f
    }
}

#[test]
fn recruitment_raises_until_output_covers_load_with_margin() {
    // 1.2 · 90 N = 108 N: 2 · 50 = 100 < 108 ≤ 3 · 50.
    assert_eq!(force_matched_count(&fm(90.0, 0.0, 50.0), 4, 0.2), 3);
    // 1.2 · 80 = 96 ≤ 100: two suffice.
    assert_eq!(force_matched_count(&fm(80.0, 0.0, 50.0), 4, 0.2), 2);
    // Light load: one.
    assert_eq!(force_matched_count(&fm(10.0, 0.0, 50.0), 4, 0.2), 1);
    // Beyond what N can give, or a PMA past its stroke: N.
    assert_eq!(force_matched_count(&fm(500.0, 0.0, 50.0), 4, 0.2), 4);
    assert_eq!(force_matched_count(&fm(5.0, 0.0, 0.0), 2, 0.2), 2);
}

#[test]
fn recruitment_counts_the_antagonists_it_will_face() {
    // Net 100 N, 40 N per antagonist, 60 N per agonist PMA, margin 0.2.
    // n = 3 would face ⌈3/2⌉ = 2 antagonists: 1.2 · (100 + 80) = 216 > 180,
    // so 4 (216 ≤ 240). Counting one antagonist only would have stopped at 3.
    let f = fm(100.0, 40.0, 60.0);
    assert_eq!(f.load_force_n(3), 180.0);
    assert_eq!(f.load_force_n(2), 140.0);
    assert_eq!(force_matched_count(&f, 4, 0.2), 4);
    // The same load with one antagonist's resistance folded in as if constant: 3.
    assert_eq!(force_matched_count(&fm(140.0, 0.0, 60.0), 4, 0.2), 3);
}

#[test]
fn recruitment_error_band_moves_the_persistent_count_and_clamps() {
    let light = fm(10.0, 0.0, 50.0); // force-matched count 1
    // From 2: lagging by more than δ → 3; overshooting → 1; within ±δ → kept.
    assert_eq!(
        next_agonist_count(2, &with_error(light, 1.5), 4, 0.2, 1.0),
        3
    );
    assert_eq!(
        next_agonist_count(2, &with_error(light, -1.5), 4, 0.2, 1.0),
        1
    );
    assert_eq!(
        next_agonist_count(2, &with_error(light, 0.9), 4, 0.2, 1.0),
        2
    );
    assert_eq!(
        next_agonist_count(3, &with_error(light, -0.9), 4, 0.2, 1.0),
        3
    );
    // A decrease never undercuts the force match: at 80 N two are needed.
    let heavy = fm(80.0, 0.0, 50.0);
    assert_eq!(
        next_agonist_count(2, &with_error(heavy, -1.5), 4, 0.2, 1.0),
        2
    );
    // The force match raises from below whatever the band says.
    assert_eq!(
        next_agonist_count(1, &with_error(heavy, 0.0), 4, 0.2, 1.0),
        2
    );
    // Clamp: never above N, never below 1.
    assert_eq!(
        next_agonist_count(4, &with_error(light, 5.0), 4, 0.2, 1.0),
        4
    );
    assert_eq!(
        next_agonist_count(2, &with_error(light, 5.0), 2, 0.2, 1.0),
        2
    );
    assert_eq!(
        next_agonist_count(1, &with_error(light, -5.0), 4, 0.2, 1.0),
        1
    );
}

#[test]
fn antagonist_recruits_half_rounded_up_at_least_one() {
    assert_eq!(
        [1, 2, 3, 4].map(antagonist_count),
        [1, 1, 2, 2],
        "2 → 1 and 4 → 2 as in the paper"
    );
}

fn means(angle_deg: f32, error_deg: f32, force_n: f32) -> PeriodMeans {
    PeriodMeans {
        angle_deg,
        error_deg,
        force_n,
        pressure_a_mpa: 0.0,
        pressure_b_mpa: 0.0,
    }
}

#[test]
fn s_pma_and_d_pma_recruit_all_or_nothing() {
    let heavy = means(18.0, 5.0, 200.0);
    let prev = Recruitment::initial(Mode::DPma);
    for (mode, n, count) in [(Mode::SPma, 1, 1), (Mode::DPma, 2, 2)] {
        let cfg = config(mode, n);
        for m in [heavy, means(0.0, 0.0, 0.0), means(-18.0, -5.0, -200.0)] {
            let r = decide(&cfg, &Reference::default(), &m, &prev);
            assert_eq!((r.count(Side::A), r.count(Side::B)), (count, count));
        }
    }
}

#[test]
fn multi_pma_agonist_follows_the_load_and_the_band_is_signed_by_it() {
    let cfg = config(Mode::MultiPma, 4);
    let prev = Recruitment::initial(Mode::MultiPma);
    let r0 = Reference::default();
    // Side B bears the load (net force < 0). It lags in its own direction:
    // θ above θd, e = θd − θ = −1.5° → e_ag = +1.5° > δ → one more PMA on B.
    let light_b = means(-2.0, 0.0, -10.0);
    let base = decide(&cfg, &r0, &light_b, &prev);
    assert_eq!(base.agonist, Side::B);
    let lagging = decide(&cfg, &r0, &means(-2.0, -1.5, -10.0), &prev);
    assert_eq!(lagging.agonist_count, base.agonist_count + 1);
    // The same −1.5° error with A as agonist is an overshoot: no increase.
    let a_overshoot = decide(&cfg, &r0, &means(2.0, -1.5, 10.0), &prev);
    assert_eq!(a_overshoot.agonist, Side::A);
    assert_eq!(a_overshoot.agonist_count, 1);
}

#[test]
fn multi_pma_counts_the_antagonists_resistance_in_the_load() {
    let cfg = config(Mode::MultiPma, 4);
    let act = cfg.actuator;
    let prev = Recruitment::initial(Mode::MultiPma);
    // θ = 20°: one A PMA gives F(17.71 mm, 0.4) ≈ 62 N; the vented B PMA is
    // stretched to ε = −13.7 mm and resists with b(ε) ≈ 56 N.
    let single = act.max_force_n(Side::A, 20.0);
    let resist = act.force_n(act.contraction_mm(Side::B, 20.0), 0.0);
    assert!(single > 55.0 && single < 70.0, "{single}");
    assert!(resist > 45.0, "{resist}");
    // A net transducer force of 10 N alone would need one PMA; with the
    // antagonist's resistance F_l = 10 + resist → (1.2 F_l) > F → two.
    let r = decide(&cfg, &Reference::default(), &means(20.0, 0.0, 10.0), &prev);
    assert_eq!(
        (r.agonist, r.agonist_count, r.antagonist_count),
        (Side::A, 2, 1)
    );
}

#[test]
fn model_source_uses_gravity_and_dynamics() {
    let mut cfg = config(Mode::MultiPma, 4);
    cfg.load_force_source = LoadForceSource::Model;
    let prev = Recruitment::initial(Mode::MultiPma);
    // θ = −18°: gravity pulls towards 0 from below → B bears it, whatever the
    // transducer says (here 0).
    let r = decide(&cfg, &Reference::default(), &means(-18.0, 0.0, 0.0), &prev);
    assert_eq!(r.agonist, Side::B);
    assert_eq!(r.agonist_count, 2);
    // At 5° the load is light: one.
    let r = decide(&cfg, &Reference::default(), &means(5.0, 0.0, 0.0), &prev);
    assert_eq!((r.agonist, r.agonist_count), (Side::A, 1));
    // Zero load mass and no dynamics at θ = 0 → the tie keeps the previous agonist.
    cfg.load_model.load_mass_kg = 0.0;
    let prev_b = Recruitment {
        agonist: Side::B,
        ..prev
    };
    let r = decide(&cfg, &Reference::default(), &means(0.0, 0.0, 0.0), &prev_b);
    assert_eq!(r.agonist, Side::B);
}

#[test]
fn recruiter_decides_only_at_pwm_period_starts_from_the_period_means() {
    let cfg = config(Mode::MultiPma, 4);
    let mut rec = Recruiter::new(cfg.mode);
    let r0 = Reference::default();
    // Period 1: heavy load on A in every sample but the decision is made at
    // its start (from the first sample only, which is light).
    let light = means(0.0, 0.0, 5.0);
    let heavy = means(20.0, 0.0, 100.0);
    assert_eq!(rec.step(&cfg, &r0, &light, true).agonist_count, 1);
    for _ in 0..49 {
        assert_eq!(rec.step(&cfg, &r0, &heavy, false).agonist_count, 1);
    }
    // Period 2 starts: means of period 1 (49 heavy + 1 light) → recruit more.
    let n = rec.step(&cfg, &r0, &light, true).agonist_count;
    assert!(n >= 2, "{n}");
    let run_period = |rec: &mut Recruiter, m: &PeriodMeans| {
        for _ in 0..49 {
            rec.step(&cfg, &r0, m, false);
        }
        rec.step(&cfg, &r0, m, true)
    };
    // The count persists while the error stays within ±δ, even at a light load…
    let kept = run_period(&mut rec, &light);
    assert_eq!(kept.agonist_count, n, "persistent within the band");
    // …and falls by one per period while the agonist overshoots (e_ag < −δ).
    let overshoot = means(0.0, -1.5, 5.0);
    assert_eq!(run_period(&mut rec, &overshoot).agonist_count, n - 1);
    // Roles swap when the load does: B starts from the count it had as antagonist.
    let before = rec.current();
    let swapped = run_period(&mut rec, &means(-2.0, 0.0, -5.0));
    assert_eq!(swapped.agonist, Side::B);
    assert_eq!(swapped.agonist_count, before.count(Side::B));
    assert_eq!(
        swapped.count(Side::A),
        antagonist_count(swapped.agonist_count)
    );
}

// --------------------------------------------------------------- safety

#[test]
fn estop_latches_closes_valves_and_only_estop_reset_clears_it() {
    let (mut ctl, mut board) = running(config(Mode::SPma, 1), hold(5.0, 10.0));
    ctl.heartbeat(0);
    board.tick(&mut ctl);
    assert_ne!(board.last_valves().0, 0, "side A open before the e-stop");
    let change = ctl.estop();
    assert_eq!(
        (change.state, change.reason),
        (BenchState::EStopLatched, Reason::EStop)
    );
    for _ in 0..100 {
        ctl.heartbeat(board.now_us);
        let out = board.tick(&mut ctl);
        assert_eq!(board.last_valves(), (0, 0));
        assert_ne!(out.sample.flags & StateFlags::ESTOP_LATCHED, 0);
    }
    // Everything but estop_reset (and heartbeat / estop) is refused.
    assert_eq!(
        ctl.arm(),
        Err(CommandError::EStopLatched {
            command: Command::Arm
        })
    );
    assert!(matches!(ctl.stop(), Err(CommandError::EStopLatched { .. })));
    assert!(matches!(
        ctl.configure(config(Mode::SPma, 1)),
        Err(CommandError::EStopLatched { .. })
    ));
    assert_eq!(ctl.state(), BenchState::EStopLatched);
    let change = ctl.estop_reset().expect("reset");
    assert_eq!(
        (change.state, change.reason),
        (BenchState::Disarmed, Reason::EStopReset)
    );
    // The run's trajectory is gone: a new one is needed to arm.
    assert_eq!(ctl.arm(), Err(CommandError::NoTrajectory));
}

#[test]
fn lost_heartbeat_enters_the_safe_state_in_mcu_time() {
    let (mut ctl, mut board) = running(config(Mode::SPma, 1), hold(5.0, 10.0));
    // Timeout 500 ms. Heartbeats every 100 ms for 1 s keep it running.
    for k in 0..1000 {
        if k % 100 == 0 {
            ctl.heartbeat(board.now_us);
        }
        let out = board.tick(&mut ctl);
        assert_eq!(out.sample.state, BenchState::Running, "step {k}");
    }
    assert!(
        board.valves.iter().any(|v| *v != (0, 0)),
        "side A was driven"
    );
    // Then silence: the last heartbeat was at 900 ms; the fault comes after 1400 ms.
    let mut fault_at = None;
    for _ in 0..1000 {
        let out = board.tick(&mut ctl);
        if out.state_change.is_some() {
            assert_safe(&out, &board, Reason::HeartbeatLost);
            assert!(out.fault.expect("fault").detail > 500);
            fault_at = Some(board.now_us);
            break;
        }
    }
    assert_eq!(fault_at, Some(1_401_000));
    // Disabled watchdog (0 ms) never trips.
    let mut cfg = config(Mode::SPma, 1);
    cfg.heartbeat_timeout_ms = 0;
    let (mut ctl, mut board) = running(cfg, hold(5.0, 10.0));
    for _ in 0..5000 {
        assert_eq!(board.tick(&mut ctl).sample.state, BenchState::Running);
    }
}

#[test]
fn each_limit_enters_the_safe_state_with_its_reason_and_detail() {
    type Poke = fn(&mut TestBoard);
    let cases: [(Poke, Reason, i32); 5] = [
        (|b| b.set_angle_deg(41.0), Reason::AngleLimit, 41_004),
        (|b| b.set_angle_deg(-41.0), Reason::AngleLimit, -41_004),
        (|b| b.pressure_a_mpa = 0.55, Reason::PressureLimit, 550),
        (|b| b.pressure_b_mpa = 0.6, Reason::PressureLimit, 600),
        (|b| b.force_n = -1200.0, Reason::ForceLimit, -120_000),
    ];
    for (poke, reason, detail) in cases {
        let (mut ctl, mut board) = running(config(Mode::MultiPma, 4), hold(5.0, 10.0));
        ctl.heartbeat(0);
        // The angle is walked there at a plausible speed (no encoder-jump fault).
        board.tick(&mut ctl);
        assert_ne!(
            board.last_valves(),
            (0, 0),
            "{reason:?}: valves open before"
        );
        let mut probe = TestBoard::new();
        poke(&mut probe);
        while board.counts != probe.counts {
            board.counts += (probe.counts - board.counts).clamp(-50, 50);
            if board.counts == probe.counts {
                break;
            }
            ctl.heartbeat(board.now_us);
            assert_eq!(board.tick(&mut ctl).sample.state, BenchState::Running);
        }
        poke(&mut board);
        ctl.heartbeat(board.now_us);
        let out = board.tick(&mut ctl);
        assert_safe(&out, &board, reason);
        let fault = out.fault.expect("fault");
        assert!(
            (fault.detail - detail).abs() <= 20,
            "{reason:?}: {}",
            fault.detail
        );
        // Stays safe; `stop` acknowledges → Disarmed.
        for _ in 0..10 {
            board.tick(&mut ctl);
            assert_eq!(board.last_valves(), (0, 0));
        }
        assert_eq!(ctl.stop().map(|c| c.state), Ok(BenchState::Disarmed));
    }
}

#[test]
fn invalid_sensors_and_clock_are_faults() {
    type Poke = fn(&mut TestBoard);
    let cases: [(Poke, Reason, i32); 6] = [
        (
            |b| b.force_n = f32::NAN,
            Reason::SensorFault,
            SENSOR_FORCE_INVALID,
        ),
        (
            |b| b.pressure_a_mpa = f32::INFINITY,
            Reason::SensorFault,
            SENSOR_PRESSURE_A_INVALID,
        ),
        (
            |b| b.pressure_b_mpa = -0.5,
            Reason::SensorFault,
            SENSOR_PRESSURE_B_INVALID,
        ),
        (
            |b| b.counts += 500,
            Reason::SensorFault,
            SENSOR_ENCODER_JUMP,
        ),
        (
            |b| b.now_us -= 5_000,
            Reason::InternalFault,
            INTERNAL_CLOCK_BACKWARDS,
        ),
        (
            |b| b.pressure_a_mpa = f32::NAN,
            Reason::SensorFault,
            SENSOR_PRESSURE_A_INVALID,
        ),
    ];
    for (poke, reason, detail) in cases {
        let (mut ctl, mut board) = running(config(Mode::SPma, 1), hold(5.0, 10.0));
        ctl.heartbeat(0);
        for _ in 0..10 {
            board.tick(&mut ctl);
        }
        assert_ne!(board.last_valves(), (0, 0));
        poke(&mut board);
        let out = board.tick(&mut ctl);
        assert_safe(&out, &board, reason);
        assert_eq!(out.fault.expect("fault").detail, detail);
    }
}

#[test]
fn sensor_fault_flag_is_reported_even_when_disarmed() {
    let mut ctl = Controller::with_config(config(Mode::SPma, 1)).expect("config");
    let mut board = TestBoard::new();
    board.force_n = f32::NAN;
    let out = board.tick(&mut ctl);
    assert_ne!(out.sample.flags & StateFlags::SENSOR_FAULT, 0);
    assert_eq!(out.sample.state, BenchState::Disarmed);
    assert!(out.state_change.is_none());
    assert_eq!(board.last_valves(), (0, 0));
}

#[test]
fn armed_watches_limits_with_valves_closed() {
    let mut ctl = Controller::with_config(config(Mode::SPma, 1)).expect("config");
    ctl.set_trajectory(hold(0.0, 1.0)).expect("trajectory");
    ctl.arm().expect("arm");
    let mut board = TestBoard::new();
    ctl.heartbeat(0);
    board.tick(&mut ctl);
    assert_eq!(board.last_valves(), (0, 0));
    board.force_n = 5_000.0;
    let out = board.tick(&mut ctl);
    assert_safe(&out, &board, Reason::ForceLimit);
}

#[test]
fn abort_is_a_safe_state_but_not_a_fault() {
    let (mut ctl, mut board) = running(config(Mode::SPma, 1), hold(5.0, 10.0));
    ctl.heartbeat(0);
    board.tick(&mut ctl);
    assert_ne!(board.last_valves(), (0, 0));
    let change = ctl.abort().expect("abort");
    assert_eq!(
        (change.state, change.reason),
        (BenchState::SafeState, Reason::HostAbort)
    );
    let out = board.tick(&mut ctl);
    assert_eq!(board.last_valves(), (0, 0));
    assert_ne!(out.sample.flags & StateFlags::SAFE_STATE, 0);
    assert_eq!(out.sample.flags & StateFlags::FAULT, 0);
}

// ------------------------------------------------------ illegal commands

#[test]
fn commands_out_of_state_are_refused_with_typed_errors() {
    let mut ctl = Controller::new();
    let bad = |command, state| CommandError::BadState { command, state };
    assert_eq!(ctl.arm(), Err(CommandError::NotConfigured));
    assert_eq!(
        ctl.set_trajectory(hold(0.0, 1.0)),
        Err(CommandError::NotConfigured)
    );
    assert_eq!(ctl.start(), Err(bad(Command::Start, BenchState::Disarmed)));
    assert_eq!(ctl.stop(), Err(bad(Command::Stop, BenchState::Disarmed)));
    assert_eq!(ctl.abort(), Err(bad(Command::Abort, BenchState::Disarmed)));
    assert_eq!(
        ctl.estop_reset(),
        Err(bad(Command::EStopReset, BenchState::Disarmed))
    );
    assert!(matches!(
        ctl.configure(config(Mode::MultiPma, 7)),
        Err(CommandError::BadConfig(ConfigError::PmaCount { .. }))
    ));
    ctl.configure(config(Mode::SPma, 1)).expect("config");
    assert_eq!(ctl.arm(), Err(CommandError::NoTrajectory));
    assert!(matches!(
        ctl.set_trajectory(sine(60.0, 1.0)),
        Err(CommandError::BadTrajectory(
            TrajectoryError::OutsideAngleLimits { .. }
        ))
    ));
    assert!(matches!(
        ctl.push_points(0, &[]),
        Err(CommandError::NoTrajectory)
    ));
    ctl.set_trajectory(sine(20.0, 1.0)).expect("trajectory");
    ctl.arm().expect("arm");
    assert_eq!(ctl.arm(), Err(bad(Command::Arm, BenchState::Armed)));
    assert_eq!(
        ctl.configure(config(Mode::SPma, 1)),
        Err(bad(Command::Configure, BenchState::Armed))
    );
    ctl.start().expect("start");
    assert_eq!(ctl.start(), Err(bad(Command::Start, BenchState::Running)));
    assert_eq!(
        ctl.set_trajectory(sine(10.0, 1.0)),
        Err(bad(Command::SetTrajectory, BenchState::Running))
    );
    assert_eq!(
        ctl.begin_points(4, 1.0),
        Err(bad(Command::BeginPoints, BenchState::Running))
    );
}

// ------------------------------------------------------------- run flow

#[test]
fn trajectory_done_returns_to_armed_and_stop_disarms() {
    let (mut ctl, mut board) = running(config(Mode::SPma, 1), sine(10.0, 0.1));
    let mut done_at = None;
    for _ in 0..200 {
        ctl.heartbeat(board.now_us);
        let out = board.tick(&mut ctl);
        if out.trajectory_done {
            let change = out.state_change.expect("change");
            assert_eq!(
                (change.state, change.reason),
                (BenchState::Armed, Reason::TrajectoryDone)
            );
            assert_eq!(board.last_valves(), (0, 0));
            assert_ne!(out.sample.flags & StateFlags::TRAJECTORY_DONE, 0);
            done_at = Some(out.sample.mcu_time_us);
            break;
        }
    }
    // Started at the first step (1 ms), 0.1 s long → done at 101 ms.
    assert_eq!(done_at, Some(101_000));
    assert_eq!(ctl.start(), Err(CommandError::NoTrajectory));
    assert_eq!(ctl.stop().map(|c| c.state), Ok(BenchState::Disarmed));
}

#[test]
fn controlled_stop_ramps_the_reference_to_zero_then_arms() {
    let (mut ctl, mut board) = running(config(Mode::MultiPma, 2), hold(10.0, 100.0));
    for _ in 0..5 {
        ctl.heartbeat(board.now_us);
        board.tick(&mut ctl);
    }
    assert_eq!(ctl.stop().map(|c| c.state), Ok(BenchState::Stopping));
    let mut desired = Vec::new();
    loop {
        ctl.heartbeat(board.now_us);
        let out = board.tick(&mut ctl);
        if let Some(change) = out.state_change {
            assert_eq!(
                (change.state, change.reason),
                (BenchState::Armed, Reason::HostStop)
            );
            break;
        }
        desired.push(out.sample.desired_angle_deg);
        assert!(desired.len() < 1000, "stop ramp must end");
    }
    // 10° at 20 °/s: 0.5 s, monotonically down.
    assert!((desired.len() as i32 - 500).abs() <= 2, "{}", desired.len());
    assert!(desired.windows(2).all(|w| w[1] <= w[0]));
    assert!((desired[0] - 10.0).abs() < 0.1);
}

#[test]
fn telemetry_divider_marks_every_nth_sample_with_a_gapless_sequence() {
    let mut cfg = config(Mode::SPma, 1);
    cfg.telemetry_divider = 10;
    let mut ctl = Controller::with_config(cfg).expect("config");
    let mut board = TestBoard::new();
    let due: Vec<u32> = (0..100)
        .map(|_| board.tick(&mut ctl).sample)
        .filter(|s| s.telemetry_due)
        .map(|s| s.sample_seq)
        .collect();
    assert_eq!(due, (0..10).collect::<Vec<_>>());
}

#[test]
fn multi_pma_run_reports_recruitment_and_masks_match_it() {
    // Hold 20° against a heavy measured load on A: recruits beyond 1 on A.
    let (mut ctl, mut board) = running(config(Mode::MultiPma, 4), hold(25.0, 10.0));
    board.set_angle_deg(20.0);
    board.force_n = 90.0;
    board.pressure_a_mpa = 0.4;
    let mut last = None;
    for _ in 0..120 {
        ctl.heartbeat(board.now_us);
        let out = board.tick(&mut ctl);
        let (a, b) = board.last_valves();
        assert_eq!(a & !first_n_mask(out.sample.recruited_a), 0);
        assert_eq!(b & !first_n_mask(out.sample.recruited_b), 0);
        last = Some(out.sample);
    }
    let s = last.expect("samples");
    assert_eq!(
        s.recruited_a, 4,
        "90 N + antagonist resistance, lagging 5° > δ"
    );
    assert_eq!(s.recruited_b, 2);
}

// ------------------------------------------------------------ trajectory

#[test]
fn parametric_references_and_their_derivatives() {
    let s = sine(20.0, 10.0).reference(1.0);
    assert!((s.angle_deg - 20.0 * libm::sinf(1.0)).abs() < 1e-4);
    assert!((s.velocity_deg_s - 20.0 * libm::cosf(1.0)).abs() < 1e-4);
    assert!((s.accel_deg_s2 + 20.0 * libm::sinf(1.0)).abs() < 1e-4);
    let ramp = Trajectory::Ramp {
        from_deg: 5.0,
        to_deg: -5.0,
        rate_deg_s: 4.0,
        duration_s: 5.0,
    };
    assert_eq!(ramp.reference(1.0).angle_deg, 1.0);
    assert_eq!(ramp.reference(1.0).velocity_deg_s, -4.0);
    assert_eq!(ramp.reference(3.0), Reference::hold(-5.0));
    let step = Trajectory::Step {
        from_deg: 0.0,
        to_deg: 10.0,
        at_s: 0.5,
        duration_s: 1.0,
    };
    assert_eq!(step.reference(0.49).angle_deg, 0.0);
    assert_eq!(step.reference(0.5).angle_deg, 10.0);
    // Chirp derivatives against central differences.
    let chirp = Trajectory::Chirp {
        amplitude_deg: 15.0,
        f0_hz: 0.2,
        f1_hz: 1.0,
        duration_s: 10.0,
    };
    let h = 1e-3;
    for t in [0.5_f32, 3.0, 7.5] {
        let (a, b, c) = (
            chirp.reference(t - h),
            chirp.reference(t),
            chirp.reference(t + h),
        );
        let v = (c.angle_deg - a.angle_deg) / (2.0 * h);
        let acc = (c.velocity_deg_s - a.velocity_deg_s) / (2.0 * h);
        assert!((v - b.velocity_deg_s).abs() < 0.05 * b.velocity_deg_s.abs().max(1.0));
        assert!((acc - b.accel_deg_s2).abs() < 0.05 * b.accel_deg_s2.abs().max(1.0));
    }
    assert_eq!(sine(1.0, 2.0).progress(1.999), Progress::Running);
    assert_eq!(sine(1.0, 2.0).progress(2.0), Progress::Done);
}

fn pts(list: &[(u32, i32)]) -> Vec<TablePoint> {
    list.iter()
        .map(|&(t_ms, angle_mdeg)| TablePoint { t_ms, angle_mdeg })
        .collect()
}

#[test]
fn point_table_interpolates_streams_and_underruns() {
    let limits = config(Mode::SPma, 1).limits;
    let mut table = crate::trajectory::PointTable::new(4, 2.0).expect("table");
    assert_eq!(
        table.push_chunk(0, &pts(&[(0, 0), (500, 10_000)]), &limits),
        Ok(2)
    );
    // Out of order, not increasing, out of limits: refused, nothing appended.
    assert_eq!(
        table.push_chunk(1, &pts(&[(600, 0)]), &limits),
        Err(TrajectoryError::ChunkOutOfOrder {
            expected: 2,
            got: 1
        })
    );
    assert_eq!(
        table.push_chunk(2, &pts(&[(400, 0)]), &limits),
        Err(TrajectoryError::TableNotIncreasing { index: 2 })
    );
    assert!(matches!(
        table.push_chunk(2, &pts(&[(600, 50_000)]), &limits),
        Err(TrajectoryError::OutsideAngleLimits { .. })
    ));
    let mut traj = Trajectory::Table(table);
    let r = traj.reference(0.25);
    assert!((r.angle_deg - 5.0).abs() < 1e-4);
    assert!((r.velocity_deg_s - 20.0).abs() < 1e-3);
    assert_eq!(traj.progress(0.4), Progress::Running);
    assert_eq!(
        traj.progress(0.6),
        Progress::Underrun,
        "2 of 4 points, past the last"
    );
    traj.consume(0.6);
    let Trajectory::Table(table) = &mut traj else {
        unreachable!()
    };
    assert_eq!(table.buffered(), 1, "the past segment was released");
    assert_eq!(
        table.push_chunk(
            2,
            &pts(&[(1000, -10_000), (1500, -10_000), (1600, 0)]),
            &limits
        ),
        Err(TrajectoryError::TooManyPoints { total_points: 4 })
    );
    assert_eq!(
        table.push_chunk(2, &pts(&[(1000, -10_000), (1500, -10_000)]), &limits),
        Ok(4)
    );
    assert!(table.is_complete());
    assert!((traj.reference(0.75).angle_deg - 0.0).abs() < 1e-3);
    // Complete: holds the last vertex until the run length.
    assert_eq!(traj.progress(1.9), Progress::Running);
    assert_eq!(traj.reference(1.9), Reference::hold(-10.0));
    assert_eq!(traj.progress(2.0), Progress::Done);
}

#[test]
fn point_table_window_is_enforced() {
    let limits = config(Mode::SPma, 1).limits;
    let cap = crate::trajectory::TABLE_CAPACITY as u32;
    let mut table = crate::trajectory::PointTable::new(cap + 10, 100.0).expect("table");
    let full: Vec<TablePoint> = (0..cap)
        .map(|i| TablePoint {
            t_ms: i * 10,
            angle_mdeg: 0,
        })
        .collect();
    assert_eq!(table.push_chunk(0, &full, &limits), Ok(cap));
    assert_eq!(table.window(), 0);
    assert_eq!(
        table.push_chunk(cap, &pts(&[(cap * 10, 0)]), &limits),
        Err(TrajectoryError::TableFull { window: 0 })
    );
}

#[test]
fn streamed_table_run_underruns_into_the_safe_state() {
    let mut ctl = Controller::with_config(config(Mode::SPma, 1)).expect("config");
    let status = ctl.begin_points(3, 1.0).expect("begin");
    assert_eq!(status.next_offset, 0);
    ctl.push_points(0, &pts(&[(0, 0), (20, 1000)]))
        .expect("chunk");
    ctl.arm().expect("arm");
    ctl.start().expect("start");
    let mut board = TestBoard::new();
    ctl.heartbeat(0);
    let mut out = board.tick(&mut ctl);
    while out.state_change.is_none() {
        out = board.tick(&mut ctl);
        assert!(board.now_us < 100_000);
    }
    assert_safe(&out, &board, Reason::InternalFault);
    assert_eq!(out.fault.expect("fault").detail, INTERNAL_TABLE_UNDERRUN);
}

// ------------------------------------------------------------ resources

#[test]
fn controller_fits_the_mcu_ram_budget() {
    // STM32F103C8: 20 KiB RAM for stack, buffers and the core. The point
    // table is 2 KiB of it; the rest of the core must stay small.
    let bytes = core::mem::size_of::<Controller>();
    std::println!("size_of::<Controller>() = {bytes} B");
    assert!(bytes <= 3 * 1024, "{bytes} B");
    assert!(core::mem::size_of::<crate::trajectory::PointTable>() >= 2048);
}
