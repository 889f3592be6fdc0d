//! Core unit tests: config.

use super::*;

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
    assert!(matches!(c.validate(), Err(ConfigError::AngleLimits)));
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
    // docs/model.md §2.2: F(0, 0.4) = 133.088 N, F(10, 0.4) = 88.605 N,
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
