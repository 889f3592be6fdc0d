//! `reproduce`: the paper's cases run on the emulator, with the paper's
//! published figures beside the emulator's (docs/model.md §4).
//!
//! * **Simulation section** (section 3; Kp = 50 %/°, Kd = 5 %/(°/s), δ = 2°;
//!   θd = 20 sin t; 3 kg): S-PMA and D-PMA stall intervals (Fig. 8–9), the
//!   Multi-PMA N = 4 recruitment time line (Fig. 10), the ranking of the
//!   angle error (Fig. 7(b)). The plant is the paper's equations only, as
//!   its Simulink model.
//! * **Experiment section** (section 4; Kp = 1000 %/rad, Kd = 50 %/(rad/s),
//!   δ = 1°; N = 2 and 4; θd = 20 sin t and 20 sin 2t): Table 3 RMSE and the
//!   error ranges of Fig. 15. The paper blames part of its bench's error on
//!   effects its equations lack (valve response, PMA hysteresis); these
//!   cases run with [`ReproduceOptions::experiment_effects`] on top of the
//!   profile.
//!
//! * **Both controllers** (docs/model.md §3.5, §4.3): every experiment-section case runs
//!   with the paper's law (`controller` = `paper`) and with the model-based
//!   law of `ankle_firmware::law::model_based` (`model`), beside the paper's
//!   figures, with the air each used.
//! * **Robustness** (`section` = `robustness`): Multi-PMA N = 4 at 20 sin t
//!   and 20 sin 2t, each with both controllers, on a plant carrying 1, 3 or
//!   5 kg while both are told the nominal load ([`ReproduceOptions::load_kg`]),
//!   with a valve dead time of [`ROBUSTNESS_DEAD_TIME_MS`], and with
//!   force-transducer noise of [`ROBUSTNESS_FORCE_NOISE_STD_N`].
//!
//! Every comparison is listed in [`ReproduceReport::checks`] with the
//! paper's figure, the emulator's, the tolerance and whether it holds; the
//! controller comparisons say whether the model-based law has the lower RMSE
//! and uses no more air, and whether it meets its own targets (half the
//! paper's Table 3 RMSE, docs/model.md §4.3).
//!
//! # Calibration notes (measured with `ankle-emulator reproduce`, seed 1)
//! * Simulation section: every behaviour of docs/model.md §4.1 holds with the
//!   profiles as they are (S-PMA stalls 1.14–2.02 s and 4.29–5.17 s, D-PMA
//!   1.28–1.79 s and 4.47–4.91 s, Multi-PMA N = 4 recruits 2 from 1.00 to
//!   2.35 s with the antagonist at 1 and does not stall; RMSE 1.76°, 1.38°,
//!   0.93° in that order). Two firmware details decide it: the rate estimate's window
//!   (16 ms made D-PMA limit-cycle at 10 Hz, RMSE 2.10° > S-PMA's 1.79°;
//!   4–10 ms does not) and the persistent recruited count of Fig. 5 (a count
//!   rebuilt from 1 each period gave N = 4 no advantage over N = 2 in the
//!   experiment section). The stall ends come ≈ 0.2 s before the paper's:
//!   the PID lets the pressure fall as soon as |e| < 2°, before θd has come
//!   back to the stalled angle.
//! * Experiment section: N = 2 at 20 sin t is within 2 % of Table 3; 20 sin 2t
//!   is worse than 20 sin t and N = 4 beats N = 2 at both frequencies, as on
//!   the paper's bench. N = 4 at 20 sin t stays ≈ 46 % above Table 3 (1.84°
//!   vs 1.26°) and N = 2 at 20 sin 2t ≈ 25 % below (2.23° vs 2.99°): with
//!   Kp = 17.45 %/° the error is mostly a steady lag of ≈ 2° while |θd| grows
//!   (the duty the valves need to keep up), nearly the same for both N.
//! * Bench effects tried on the experiment cases (grid: valve dead time 0,
//!   5, 10, 15 ms × PMA hysteresis 0, 3, 8 N × joint friction 0, 0.2,
//!   0.5 N m; load 3–8 kg with and without 10 ms dead time): each one raises
//!   every case's RMSE and none closes the N = 4 gap (10 ms dead time makes
//!   N = 4 worse than N = 2; heavier loads do too). The best fit to Table 3
//!   is all effects off and 3 kg, so [`calibrated_experiment_effects`] is
//!   empty; the effects stay available (`--valve-dead-time-ms`,
//!   `--pma-hysteresis-n`, `--friction-nm`, and the profile keys).
//!
//! # Controller comparison (measured, seed 1)
//! The model-based law tracks 20 sin t with 0.244° RMSE and 20 sin 2t with
//! 0.424° at N = 2 and N = 4 alike (it recruits at most 2 + 1 on this load),
//! against the paper's law's 2.04° / 2.23° (N = 2) and 1.84° / 2.03°
//! (N = 4), with 4.61 g / 5.08 g of supply air against 5.21 g / 5.35 g
//! (N = 2) and 9.90 g / 9.95 g (N = 4). Its largest errors are the first
//! 0.2 s from rest. It stays ahead in every robustness case (worst: 5 kg
//! untold at 20 sin 2t, 0.54° against 2.38°). The tests in
//! `tests/model_controller.rs` hold these margins.
//!
//! # Layout
//! * `cases.rs`: the cases and their settings ([`paper_cases`],
//!   [`robustness_cases`], [`all_runs`], [`ReproduceOptions`]);
//! * `run.rs`: one case through the closed loop ([`run_case_with`]
//!   → [`CaseResult`]);
//! * `checks.rs`: the comparisons with the paper and their
//!   tolerances ([`compare_with_paper`] → [`Check`]);
//! * `render.rs`: the text report ([`render_text`]).

mod cases;
mod checks;
mod render;
mod run;

use serde::Serialize;

pub use cases::{
    AMPLITUDE_DEG, EXPERIMENT_DURATION_S, PaperCase, PaperFigures, ROBUSTNESS_DEAD_TIME_MS,
    ROBUSTNESS_FORCE_NOISE_STD_N, ROBUSTNESS_LOADS_KG, ROBUSTNESS_PROFILE, ReproduceOptions,
    SIMULATION_DURATION_S, Section, Variant, all_runs, calibrated_experiment_effects, paper_cases,
    robustness_cases,
};
pub use checks::{
    Check, MODEL_TARGET_RMSE_DEG, RMSE_TOLERANCE, STALL_TOLERANCE_S, compare_with_paper, find_run,
};
pub use render::render_text;
pub use run::{CaseResult, RECRUITMENT_SUMMARY_MIN_S, ReproduceError, run_case, run_case_with};

/// Everything `reproduce` found.
#[derive(Debug, Clone, Serialize)]
pub struct ReproduceReport {
    /// The settings.
    pub options: ReproduceOptions,
    /// Every case.
    pub cases: Vec<CaseResult>,
    /// Every comparison with the paper.
    pub checks: Vec<Check>,
}

/// Run every case and compare with the paper.
pub fn reproduce(options: &ReproduceOptions) -> Result<ReproduceReport, ReproduceError> {
    let cases = all_runs(options)
        .iter()
        .map(|(case, controller, variant)| run_case_with(case, *controller, variant, options))
        .collect::<Result<Vec<_>, _>>()?;
    let checks = compare_with_paper(&cases);
    Ok(ReproduceReport {
        options: options.clone(),
        cases,
        checks,
    })
}
