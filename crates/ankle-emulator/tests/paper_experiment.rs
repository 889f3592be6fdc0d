//! The paper's experiment section (section 4, Table 3, Fig. 12–15) on the
//! emulator: Kp = 1000 %/rad, Kd = 50 %/(rad/s), δ = 1°, 3 kg (assumed).

mod common;

use ankle_profile::GainSet;

const DURATION_S: f64 = 12.0;

fn rmse(name: &str, omega_rad_s: f64) -> f64 {
    common::run_sine(name, GainSet::Experiment, omega_rad_s, DURATION_S)
        .metrics
        .rmse_deg
        .expect("samples")
}

#[test]
fn doubling_the_frequency_worsens_tracking_for_both_pma_counts_as_in_table_3() {
    for name in ["multi-pma-2", "multi-pma-4"] {
        let (slow, fast) = (rmse(name, 1.0), rmse(name, 2.0));
        assert!(
            fast > slow,
            "{name}: RMSE 20 sin 2t {fast:.4}° vs 20 sin t {slow:.4}°"
        );
    }
}

#[test]
fn n2_at_20_sin_t_is_within_30_percent_of_table_3() {
    let got = rmse("multi-pma-2", 1.0);
    let paper = 2.0056;
    assert!(
        ((got - paper) / paper).abs() <= 0.30,
        "N = 2, 20 sin t: RMSE {got:.4}°, Table 3 {paper}°"
    );
}
