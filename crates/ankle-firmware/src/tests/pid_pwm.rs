//! Core unit tests: pid pwm.

use super::*;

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
