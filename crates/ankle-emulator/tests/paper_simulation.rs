//! The paper's simulation-section behaviours (section 3.3, Fig. 7–10;
//! docs/model.md §4.1) on the closed loop firmware core + plant:
//! Kp = 50 %/°, Kd = 5 %/(°/s), δ = 2°, θd = 20 sin t, 3 kg.

mod common;

use std::f64::consts::{FRAC_PI_2, PI};
use std::sync::OnceLock;

use ankle_analysis::summarize_timeline;
use ankle_emulator::offline::SimulationOutcome;
use ankle_profile::GainSet;

/// One period of 20 sin t (the paper's stalls end by 5.4 s).
const DURATION_S: f64 = 6.3;
/// The paper's times are read off its figures: ±0.3 s (docs/model.md §4.4).
const TOLERANCE_S: f64 = 0.3;

fn case(name: &'static str) -> &'static SimulationOutcome {
    static S: OnceLock<SimulationOutcome> = OnceLock::new();
    static D: OnceLock<SimulationOutcome> = OnceLock::new();
    static M: OnceLock<SimulationOutcome> = OnceLock::new();
    let cell = match name {
        "s-pma" => &S,
        "d-pma" => &D,
        _ => &M,
    };
    cell.get_or_init(|| common::run_sine(name, GainSet::Simulation, 1.0, DURATION_S))
}

fn assert_near(what: &str, got: f64, paper: f64) {
    assert!(
        (got - paper).abs() <= TOLERANCE_S,
        "{what}: emulator {got:.3} s, paper {paper} s (±{TOLERANCE_S} s)"
    );
}

#[test]
fn s_pma_stalls_near_both_peaks_as_in_fig_8() {
    let stalls = &case("s-pma").metrics.stall_intervals_s;
    assert_eq!(stalls.len(), 2, "S-PMA stalls {stalls:?}");
    for ([start, end], peak_s) in stalls.iter().zip([FRAC_PI_2, 3.0 * FRAC_PI_2]) {
        assert!(
            *start < peak_s && peak_s < *end,
            "stall {start}–{end} s misses the peak at {peak_s} s"
        );
    }
    assert_near("first stall start", stalls[0][0], 1.1);
    assert_near("first stall end", stalls[0][1], 2.2);
    assert_near("second stall start", stalls[1][0], 4.2);
    assert_near("second stall end", stalls[1][1], 5.4);
}

#[test]
fn d_pma_stalls_for_less_time_as_in_fig_9() {
    let s = &case("s-pma").metrics;
    let d = &case("d-pma").metrics;
    assert_eq!(
        d.stall_intervals_s.len(),
        2,
        "D-PMA stalls {:?}",
        d.stall_intervals_s
    );
    assert!(
        d.stall_time_s < s.stall_time_s,
        "D-PMA stalls {} s, S-PMA {} s",
        d.stall_time_s,
        s.stall_time_s
    );
    for ([start, end], peak_s) in d.stall_intervals_s.iter().zip([FRAC_PI_2, 3.0 * FRAC_PI_2]) {
        assert!(
            *start < peak_s && peak_s < *end,
            "stall {start}–{end} s misses the peak at {peak_s} s"
        );
    }
}

#[test]
fn multi_pma_4_does_not_stall_and_recruits_two_near_the_peak_as_in_fig_10() {
    let m = &case("multi-pma-4").metrics;
    assert!(
        m.stall_intervals_s.is_empty(),
        "Multi-PMA stalls {:?}",
        m.stall_intervals_s
    );
    let summary = summarize_timeline(&m.recruitment_timeline, 0.15);
    // 0 → ~1.0 s: one PMA on the agonist (side A).
    assert_eq!(summary[0].n_a, 1, "{summary:?}");
    // The first stretch with n_A ≥ 2 covers the peak and starts near 1.0 s,
    // ends near 2.4 s; the antagonist (side B) stays at 1 meanwhile.
    let two = summary
        .iter()
        .position(|s| s.n_a >= 2)
        .expect("the agonist recruits a second PMA");
    let stretch: Vec<_> = summary[two..].iter().take_while(|s| s.n_a >= 2).collect();
    let (start, end) = (stretch[0].start_s, stretch[stretch.len() - 1].end_s);
    assert!(
        start < FRAC_PI_2 && FRAC_PI_2 < end,
        "2 PMAs {start}–{end} s miss the peak"
    );
    assert_near("two PMAs from", start, 1.0);
    assert_near("two PMAs until", end, 2.4);
    assert!(
        stretch.iter().all(|s| s.n_a == 2 && s.n_b == 1),
        "{stretch:?}"
    );
    // θ > 0 for the first half period: side A is the agonist throughout.
    assert!(
        summary.iter().filter(|s| s.end_s < PI).all(|s| s.n_b == 1),
        "{summary:?}"
    );
}

#[test]
fn angle_error_ranks_s_pma_over_d_pma_over_multi_pma_as_in_fig_7b() {
    let rmse = |name| case(name).metrics.rmse_deg.expect("samples");
    let (s, d, m) = (rmse("s-pma"), rmse("d-pma"), rmse("multi-pma-4"));
    assert!(
        s > d && d > m,
        "RMSE S-PMA {s:.3}°, D-PMA {d:.3}°, Multi-PMA {m:.3}°"
    );
}

#[test]
fn during_the_s_pma_stall_the_agonist_gives_its_maximum_force_as_in_fig_8a() {
    use ankle_emulator::offline::{SimulateRequest, simulate_with_truth};
    use ankle_profile::TrajectorySpec;
    let p = common::profile("s-pma");
    let trajectory = TrajectorySpec::parse("sine:20:1").expect("spec");
    let req = SimulateRequest::new(&p, trajectory, DURATION_S, GainSet::Simulation, 1);
    let mut first_time_us = None;
    let mut ratios = Vec::new();
    let stalls = simulate_with_truth(&req, |t, truth| {
        let t0 = *first_time_us.get_or_insert(t.mcu_time_us);
        let t_s = (t.mcu_time_us - t0) as f64 * 1e-6;
        ratios.push((
            t_s,
            truth.tendon_force_n[0] / truth.max_force_n[0].max(1e-9),
        ));
    })
    .expect("runs")
    .metrics
    .stall_intervals_s;
    let [start, end] = stalls[0];
    let inside: Vec<f64> = ratios
        .iter()
        .filter(|(t, _)| (start + 0.1..end - 0.2).contains(t))
        .map(|(_, r)| *r)
        .collect();
    let mean = inside.iter().sum::<f64>() / inside.len() as f64;
    assert!(
        mean > 0.97,
        "S-PMA-A gives {:.0} % of its maximum force in the stall",
        mean * 100.0
    );
}
