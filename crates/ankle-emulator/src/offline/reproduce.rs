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
//!   law of `ankle_firmware::model_law` (`model`), beside the paper's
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
//! 0.423° at N = 2 and N = 4 alike (it recruits at most 2 + 1 on this load),
//! against the paper's law's 2.04° / 2.23° (N = 2) and 1.84° / 2.03°
//! (N = 4), with 4.61 g / 5.08 g of supply air against 5.21 g / 5.35 g
//! (N = 2) and 9.90 g / 9.95 g (N = 4). Its largest errors are the first
//! 0.2 s from rest. It stays ahead in every robustness case (worst: 5 kg
//! untold at 20 sin 2t, 0.54° against 2.38°). The tests in
//! `tests/model_controller.rs` hold these margins.

use std::path::PathBuf;

use ankle_analysis::{RecruitmentSegment, StallCriteria, summarize_timeline};
use ankle_profile::{BenchProfile, Controller, GainSet, TrajectorySpec};
use serde::Serialize;

use crate::offline::simulate::{PlantOverrides, SimulateError, SimulateRequest, simulate};

/// Amplitude of every case's θd, degrees.
pub const AMPLITUDE_DEG: f64 = 20.0;
/// Run length of the simulation-section cases, s: one period of 20 sin t
/// (the paper describes the stalls of the first period, up to 5.4 s).
pub const SIMULATION_DURATION_S: f64 = 6.3;
/// Run length of the experiment-section cases, s.
pub const EXPERIMENT_DURATION_S: f64 = 12.0;
/// Stall intervals match the paper when both ends lie within this, s
/// (the paper's times are read off its figures; docs/model.md §4.4).
pub const STALL_TOLERANCE_S: f64 = 0.3;
/// Table 3's N = 2, 20 sin t RMSE must be matched within this fraction.
pub const RMSE_TOLERANCE: f64 = 0.30;
/// Recruitment segments shorter than this are read as chatter, s.
pub const RECRUITMENT_SUMMARY_MIN_S: f64 = 0.15;
/// Profile of the robustness cases (the paper's prototype).
pub const ROBUSTNESS_PROFILE: &str = "multi-pma-4";
/// Plant loads of the robustness cases, kg (the controllers are told the nominal load).
pub const ROBUSTNESS_LOADS_KG: [f64; 3] = [1.0, 3.0, 5.0];
/// Valve dead time of the robustness case, ms.
pub const ROBUSTNESS_DEAD_TIME_MS: f64 = 10.0;
/// Force-transducer noise of the robustness case (standard deviation), N:
/// ≈ 5 % of the agonist's largest force at 20° with 3 kg.
pub const ROBUSTNESS_FORCE_NOISE_STD_N: f64 = 5.0;
/// The model-based law's targets (docs/model.md §4.3), Multi-PMA N = 4: RMSE at
/// 20 sin t and 20 sin 2t, degrees (half the paper's Table 3).
pub const MODEL_TARGET_RMSE_DEG: [(f64, f64); 2] = [(1.0, 0.6), (2.0, 1.0)];

/// The paper's section a case belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Section {
    /// Section 3 (Simulink simulation).
    Simulation,
    /// Section 4 (the prototype).
    Experiment,
    /// Beyond the paper: the experiment setting with a load the controller
    /// is not told, valve dead time, force-sensor noise (docs/model.md §4.3).
    Robustness,
}

/// What the paper publishes for a case (only what it gives).
#[derive(Debug, Clone, Default, Serialize)]
pub struct PaperFigures {
    /// Table 3 RMSE, degrees.
    pub rmse_deg: Option<f64>,
    /// Fig. 15 error range, lower end, degrees.
    pub err_min_deg: Option<f64>,
    /// Fig. 15 error range, upper end, degrees.
    pub err_max_deg: Option<f64>,
    /// Stall intervals of Fig. 8–9 (text of section 3.3), s; `Some(empty)`
    /// means "no stall".
    pub stall_intervals_s: Option<Vec<[f64; 2]>>,
    /// Fig. 10: interval in which the agonist recruits 2 PMAs, s.
    pub agonist_two_pmas_s: Option<[f64; 2]>,
    /// Fig. 10(b): most PMAs the antagonist recruits during that half period.
    pub antagonist_max_pmas: Option<u8>,
}

/// One of the paper's cases.
#[derive(Debug, Clone)]
pub struct PaperCase {
    /// Section.
    pub section: Section,
    /// Profile file stem in the profiles directory.
    pub profile: &'static str,
    /// ω of θd = 20 sin(ω t), rad/s.
    pub omega_rad_s: f64,
    /// Gain set.
    pub gains: GainSet,
    /// Run length, s.
    pub duration_s: f64,
    /// The paper's figures.
    pub paper: PaperFigures,
}

/// The paper's seven cases (docs/model.md §4.1–4.2).
pub fn paper_cases() -> Vec<PaperCase> {
    let sim = |profile, paper| PaperCase {
        section: Section::Simulation,
        profile,
        omega_rad_s: 1.0,
        gains: GainSet::Simulation,
        duration_s: SIMULATION_DURATION_S,
        paper,
    };
    let exp = |profile, omega_rad_s, rmse, lo, hi| PaperCase {
        section: Section::Experiment,
        profile,
        omega_rad_s,
        gains: GainSet::Experiment,
        duration_s: EXPERIMENT_DURATION_S,
        paper: PaperFigures {
            rmse_deg: Some(rmse),
            err_min_deg: Some(lo),
            err_max_deg: Some(hi),
            ..PaperFigures::default()
        },
    };
    vec![
        sim(
            "s-pma",
            PaperFigures {
                stall_intervals_s: Some(vec![[1.1, 2.2], [4.2, 5.4]]),
                ..PaperFigures::default()
            },
        ),
        sim(
            "d-pma",
            PaperFigures {
                stall_intervals_s: Some(vec![[1.2, 2.0], [4.3, 5.2]]),
                ..PaperFigures::default()
            },
        ),
        sim(
            "multi-pma-4",
            PaperFigures {
                stall_intervals_s: Some(vec![]),
                agonist_two_pmas_s: Some([1.0, 2.4]),
                antagonist_max_pmas: Some(1),
                ..PaperFigures::default()
            },
        ),
        exp("multi-pma-2", 1.0, 2.0056, -3.7, 3.4),
        exp("multi-pma-2", 2.0, 2.9861, -5.0, 4.3),
        exp("multi-pma-4", 1.0, 1.2602, -3.3, 2.2),
        exp("multi-pma-4", 2.0, 2.1005, -4.3, 3.0),
    ]
}

/// Settings of a `reproduce` run.
#[derive(Debug, Clone, Serialize)]
pub struct ReproduceOptions {
    /// Directory holding the bench profiles.
    pub profiles_dir: PathBuf,
    /// Load mass, kg (the paper: 3 kg; not stated for the experiment).
    pub load_kg: f64,
    /// Seed of the plant noise.
    pub seed: u64,
    /// Bench effects (not in the paper's equations) applied to the
    /// experiment-section cases.
    pub experiment_effects: PlantOverrides,
    /// Stall thresholds.
    pub stall_criteria: StallCriteria,
}

impl ReproduceOptions {
    /// The documented settings: 3 kg, seed 1, the calibrated experiment
    /// effects of [`calibrated_experiment_effects`].
    pub fn new(profiles_dir: impl Into<PathBuf>) -> Self {
        Self {
            profiles_dir: profiles_dir.into(),
            load_kg: 3.0,
            seed: 1,
            experiment_effects: calibrated_experiment_effects(),
            stall_criteria: StallCriteria::default(),
        }
    }
}

/// The bench effects the experiment-section cases run with: none. The
/// paper names valve response and PMA hysteresis as the cause of its
/// prototype's extra error, but on this plant every one of them tried
/// (module docs, "Calibration notes") moved the emulator away from Table 3.
pub fn calibrated_experiment_effects() -> PlantOverrides {
    PlantOverrides::default()
}

/// What a case changes from its section's nominal setting.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Variant {
    /// Short description (`nominal`, `load 5 kg (told 3 kg)`, …).
    pub name: String,
    /// Load the plant carries, kg.
    pub load_kg: f64,
    /// Plant effects over the profile.
    pub effects: PlantOverrides,
}

impl Variant {
    /// The section's own setting: the options' load and, for the experiment
    /// section, its calibrated effects.
    pub fn nominal(section: Section, options: &ReproduceOptions) -> Self {
        Self {
            name: "nominal".to_owned(),
            load_kg: options.load_kg,
            effects: match section {
                Section::Simulation => PlantOverrides::default(),
                Section::Experiment | Section::Robustness => options.experiment_effects,
            },
        }
    }
}

/// The robustness cases (module docs): per ω, every load of
/// [`ROBUSTNESS_LOADS_KG`], the dead time and the force noise, each as a
/// [`Variant`] of the experiment setting.
pub fn robustness_cases(options: &ReproduceOptions) -> Vec<(PaperCase, Variant)> {
    let base = options.experiment_effects;
    let mut out = Vec::new();
    for omega_rad_s in [1.0, 2.0] {
        let case = PaperCase {
            section: Section::Robustness,
            profile: ROBUSTNESS_PROFILE,
            omega_rad_s,
            gains: GainSet::Experiment,
            duration_s: EXPERIMENT_DURATION_S,
            paper: PaperFigures::default(),
        };
        for load_kg in ROBUSTNESS_LOADS_KG {
            out.push((
                case.clone(),
                Variant {
                    name: format!("load {load_kg} kg (told {} kg)", options.load_kg),
                    load_kg,
                    effects: base,
                },
            ));
        }
        out.push((
            case.clone(),
            Variant {
                name: format!("valve dead time {ROBUSTNESS_DEAD_TIME_MS} ms"),
                load_kg: options.load_kg,
                effects: PlantOverrides {
                    valve_dead_time_ms: Some(ROBUSTNESS_DEAD_TIME_MS),
                    ..base
                },
            },
        ));
        out.push((
            case,
            Variant {
                name: format!("force noise {ROBUSTNESS_FORCE_NOISE_STD_N} N"),
                load_kg: options.load_kg,
                effects: PlantOverrides {
                    force_noise_std_n: Some(ROBUSTNESS_FORCE_NOISE_STD_N),
                    ..base
                },
            },
        ));
    }
    out
}

/// The emulator's result for one case, beside the paper's figures.
#[derive(Debug, Clone, Serialize)]
pub struct CaseResult {
    /// `simulation`, `experiment` or `robustness`.
    pub section: Section,
    /// Control law: `paper` or `model`.
    pub controller: Controller,
    /// What the case changes from its section's setting (`nominal` if nothing).
    pub variant: String,
    /// Profile file stem.
    pub profile: String,
    /// Gain set.
    pub gains: GainSet,
    /// ω of θd = 20 sin(ω t), rad/s.
    pub omega_rad_s: f64,
    /// Run length, s.
    pub duration_s: f64,
    /// Load the plant carries, kg.
    pub load_kg: f64,
    /// Load the controller is told, kg.
    pub told_load_kg: f64,
    /// Plant effects applied over the profile.
    pub effects: PlantOverrides,
    /// Telemetry samples of the run.
    pub samples: u64,
    /// Angle RMSE, degrees.
    pub rmse_deg: f64,
    /// Smallest angle error, degrees.
    pub err_min_deg: f64,
    /// Largest angle error, degrees.
    pub err_max_deg: f64,
    /// Stall intervals, s.
    pub stall_intervals_s: Vec<[f64; 2]>,
    /// Total stall time, s.
    pub stall_time_s: f64,
    /// Largest measured angle, degrees.
    pub angle_max_deg: f64,
    /// Smallest measured angle, degrees.
    pub angle_min_deg: f64,
    /// Recruitment time line without chatter shorter than
    /// [`RECRUITMENT_SUMMARY_MIN_S`].
    pub recruitment_summary: Vec<RecruitmentSegment>,
    /// Number of recruitment changes in the raw time line.
    pub recruitment_changes: usize,
    /// Air drawn from the supply, g.
    pub air_g: Option<f64>,
    /// Valve switchings per second of run, 1/s.
    pub valve_switchings_per_s: Option<f64>,
    /// The paper's Table 3 RMSE, degrees.
    pub paper_rmse_deg: Option<f64>,
    /// The paper's error range, lower end, degrees.
    pub paper_err_min_deg: Option<f64>,
    /// The paper's error range, upper end, degrees.
    pub paper_err_max_deg: Option<f64>,
    /// The paper's stall intervals, s.
    pub paper_stall_intervals_s: Option<Vec<[f64; 2]>>,
    /// The paper's interval of two agonist PMAs (Fig. 10), s.
    pub paper_agonist_two_pmas_s: Option<[f64; 2]>,
    /// The paper's most antagonist PMAs in that half period (Fig. 10(b)).
    pub paper_antagonist_max_pmas: Option<u8>,
    /// The emulator's first interval with ≥ 2 agonist (side A) PMAs in the
    /// summarised time line, s.
    pub agonist_two_pmas_s: Option<[f64; 2]>,
    /// The emulator's most side-B PMAs while side A is the agonist in the
    /// first half period.
    pub antagonist_max_pmas: Option<u8>,
}

/// One comparison with the paper.
#[derive(Debug, Clone, Serialize)]
pub struct Check {
    /// What is compared.
    pub what: String,
    /// The paper's figure or statement.
    pub paper: String,
    /// The emulator's.
    pub emulator: String,
    /// Whether the emulator reproduces it within the stated tolerance.
    pub matches: bool,
}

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

/// Why `reproduce` could not run.
#[derive(Debug, thiserror::Error)]
pub enum ReproduceError {
    /// A profile did not load.
    #[error(transparent)]
    Profile(#[from] ankle_profile::ProfileError),
    /// A trajectory could not be built.
    #[error(transparent)]
    Trajectory(#[from] ankle_profile::TrajectoryError),
    /// A case failed to run.
    #[error("case {profile} ω = {omega_rad_s} rad/s: {source}")]
    Simulate {
        /// Profile of the case.
        profile: String,
        /// ω of the case.
        omega_rad_s: f64,
        /// Why.
        source: SimulateError,
    },
}

/// Run one case as the paper did: its controller, the nominal setting.
pub fn run_case(
    case: &PaperCase,
    options: &ReproduceOptions,
) -> Result<CaseResult, ReproduceError> {
    let variant = Variant::nominal(case.section, options);
    run_case_with(case, Controller::Paper, &variant, options)
}

/// Run one case with `controller` in `variant` of its setting (the
/// controller is told the options' load, whatever the plant carries).
pub fn run_case_with(
    case: &PaperCase,
    controller: Controller,
    variant: &Variant,
    options: &ReproduceOptions,
) -> Result<CaseResult, ReproduceError> {
    let profile = BenchProfile::load(options.profiles_dir.join(format!("{}.toml", case.profile)))?;
    let trajectory = TrajectorySpec::parse(&format!("sine:{AMPLITUDE_DEG}:{}", case.omega_rad_s))?;
    let effects = variant.effects;
    let mut req = SimulateRequest::new(
        &profile,
        trajectory,
        case.duration_s,
        case.gains,
        options.seed,
    );
    req.load_kg = Some(variant.load_kg);
    req.told_load_kg = Some(options.load_kg);
    req.controller = Some(controller);
    req.overrides = effects;
    req.stall_criteria = options.stall_criteria;
    let (mut angle_min_deg, mut angle_max_deg) = (f64::INFINITY, f64::NEG_INFINITY);
    let outcome = simulate(&req, |t| {
        angle_min_deg = angle_min_deg.min(t.angle_deg());
        angle_max_deg = angle_max_deg.max(t.angle_deg());
    })
    .map_err(|source| ReproduceError::Simulate {
        profile: case.profile.to_owned(),
        omega_rad_s: case.omega_rad_s,
        source,
    })?;
    let m = outcome.metrics;
    let summary = summarize_timeline(&m.recruitment_timeline, RECRUITMENT_SUMMARY_MIN_S);
    let first_half_s = std::f64::consts::PI / case.omega_rad_s;
    Ok(CaseResult {
        section: case.section,
        controller,
        variant: variant.name.clone(),
        profile: case.profile.to_owned(),
        gains: case.gains,
        omega_rad_s: case.omega_rad_s,
        duration_s: case.duration_s,
        load_kg: variant.load_kg,
        told_load_kg: options.load_kg,
        effects,
        samples: m.samples,
        rmse_deg: m.rmse_deg.unwrap_or(f64::NAN),
        err_min_deg: m.err_min_deg.unwrap_or(f64::NAN),
        err_max_deg: m.err_max_deg.unwrap_or(f64::NAN),
        stall_intervals_s: m.stall_intervals_s.clone(),
        stall_time_s: m.stall_time_s,
        angle_max_deg,
        angle_min_deg,
        agonist_two_pmas_s: first_interval_with_at_least(&summary, 2),
        antagonist_max_pmas: max_side_b_before(&m.recruitment_timeline, first_half_s),
        recruitment_changes: m.recruitment_timeline.len().saturating_sub(1),
        recruitment_summary: summary,
        air_g: m.air_g,
        valve_switchings_per_s: m.valve_switchings_per_s,
        paper_rmse_deg: case.paper.rmse_deg,
        paper_err_min_deg: case.paper.err_min_deg,
        paper_err_max_deg: case.paper.err_max_deg,
        paper_stall_intervals_s: case.paper.stall_intervals_s.clone(),
        paper_agonist_two_pmas_s: case.paper.agonist_two_pmas_s,
        paper_antagonist_max_pmas: case.paper.antagonist_max_pmas,
    })
}

/// First summarised segment with n_A ≥ `n`, as `[start, end]` of the run of
/// such segments.
fn first_interval_with_at_least(summary: &[RecruitmentSegment], n: u8) -> Option<[f64; 2]> {
    let start = summary.iter().position(|s| s.n_a >= n)?;
    let end = summary[start..]
        .iter()
        .take_while(|s| s.n_a >= n)
        .last()
        .map_or(summary[start].end_s, |s| s.end_s);
    Some([summary[start].start_s, end])
}

/// Most side-B PMAs in segments that begin before `until_s`.
fn max_side_b_before(timeline: &[RecruitmentSegment], until_s: f64) -> Option<u8> {
    timeline
        .iter()
        .filter(|s| s.start_s < until_s)
        .map(|s| s.n_b)
        .max()
}

/// Every run of `reproduce`: each paper case with the paper's controller,
/// each experiment case also with the model-based one, then each robustness
/// case with both.
pub fn all_runs(options: &ReproduceOptions) -> Vec<(PaperCase, Controller, Variant)> {
    let mut runs = Vec::new();
    for case in paper_cases() {
        let variant = Variant::nominal(case.section, options);
        if case.section == Section::Experiment {
            runs.push((case.clone(), Controller::Paper, variant.clone()));
            runs.push((case, Controller::ModelBased, variant));
        } else {
            runs.push((case, Controller::Paper, variant));
        }
    }
    for (case, variant) in robustness_cases(options) {
        runs.push((case.clone(), Controller::Paper, variant.clone()));
        runs.push((case, Controller::ModelBased, variant));
    }
    runs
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

fn find<'a>(
    cases: &'a [CaseResult],
    section: Section,
    profile: &str,
    omega: f64,
) -> Option<&'a CaseResult> {
    find_run(cases, section, profile, omega, Controller::Paper, "nominal")
}

/// The run of `controller` in `variant` of a case.
pub fn find_run<'a>(
    cases: &'a [CaseResult],
    section: Section,
    profile: &str,
    omega: f64,
    controller: Controller,
    variant: &str,
) -> Option<&'a CaseResult> {
    cases.iter().find(|c| {
        c.section == section
            && c.profile == profile
            && c.omega_rad_s == omega
            && c.controller == controller
            && c.variant == variant
    })
}

fn fmt_intervals(intervals: &[[f64; 2]]) -> String {
    if intervals.is_empty() {
        return "none".to_owned();
    }
    intervals
        .iter()
        .map(|[a, b]| format!("{a:.2}–{b:.2} s"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Both ends of each paper interval within `tol` of the emulator's, same count.
fn intervals_match(paper: &[[f64; 2]], emulator: &[[f64; 2]], tol: f64) -> bool {
    paper.len() == emulator.len()
        && paper
            .iter()
            .zip(emulator)
            .all(|(p, e)| (p[0] - e[0]).abs() <= tol && (p[1] - e[1]).abs() <= tol)
}

/// The comparisons of docs/model.md §4, with the tolerances of §4.4.
pub fn compare_with_paper(cases: &[CaseResult]) -> Vec<Check> {
    let mut checks = Vec::new();
    for c in cases
        .iter()
        .filter(|c| c.controller == Controller::Paper && c.section != Section::Robustness)
    {
        case_checks(c, &mut checks);
    }
    ranking_checks(cases, &mut checks);
    controller_checks(cases, &mut checks);
    checks
}

/// The paper's controller's run of the same case and variant as `model`.
fn paper_twin<'a>(cases: &'a [CaseResult], model: &CaseResult) -> Option<&'a CaseResult> {
    find_run(
        cases,
        model.section,
        &model.profile,
        model.omega_rad_s,
        Controller::Paper,
        &model.variant,
    )
}

fn case_label(c: &CaseResult) -> String {
    let mut label = format!(
        "{} {} ω={}",
        section_name(c.section),
        c.profile,
        c.omega_rad_s
    );
    if c.variant != "nominal" {
        label.push_str(&format!(" [{}]", c.variant));
    }
    label
}

/// The model-based law's claim (docs/model.md §4.3): it beats the paper's on RMSE with no more
/// air in every experiment and robustness case, and meets its targets.
fn controller_checks(cases: &[CaseResult], checks: &mut Vec<Check>) {
    for model in cases
        .iter()
        .filter(|c| c.controller == Controller::ModelBased)
    {
        let Some(paper) = paper_twin(cases, model) else {
            continue;
        };
        let label = case_label(model);
        checks.push(Check {
            what: format!("{label}: model RMSE below paper controller's"),
            paper: format!("{:.4}°", paper.rmse_deg),
            emulator: format!("{:.4}°", model.rmse_deg),
            matches: model.rmse_deg < paper.rmse_deg,
        });
        let air = |c: &CaseResult| c.air_g.unwrap_or(f64::NAN);
        checks.push(Check {
            what: format!("{label}: model air no more than paper controller's"),
            paper: format!("{:.3} g", air(paper)),
            emulator: format!("{:.3} g", air(model)),
            matches: air(model) <= air(paper),
        });
        let target = MODEL_TARGET_RMSE_DEG
            .iter()
            .find(|(omega, _)| *omega == model.omega_rad_s)
            .map(|(_, t)| *t);
        if let Some(target) = target
            .filter(|_| model.section == Section::Experiment && model.profile == ROBUSTNESS_PROFILE)
        {
            checks.push(Check {
                what: format!("{label}: model RMSE ≤ target (half the paper's)"),
                paper: format!("≤ {target}°"),
                emulator: format!("{:.4}°", model.rmse_deg),
                matches: model.rmse_deg <= target,
            });
        }
    }
}

fn case_checks(c: &CaseResult, checks: &mut Vec<Check>) {
    let label = case_label(c);
    if let Some(paper) = &c.paper_stall_intervals_s {
        checks.push(Check {
            what: format!("{label}: stall intervals (±{STALL_TOLERANCE_S} s)"),
            paper: fmt_intervals(paper),
            emulator: fmt_intervals(&c.stall_intervals_s),
            matches: intervals_match(paper, &c.stall_intervals_s, STALL_TOLERANCE_S),
        });
    }
    if let Some(paper) = c.paper_agonist_two_pmas_s {
        let emulator = c.agonist_two_pmas_s;
        checks.push(Check {
            what: format!("{label}: agonist recruits 2 PMAs (±{STALL_TOLERANCE_S} s)"),
            paper: fmt_intervals(&[paper]),
            emulator: emulator.map_or("never".to_owned(), |e| fmt_intervals(&[e])),
            matches: emulator.is_some_and(|e| intervals_match(&[paper], &[e], STALL_TOLERANCE_S)),
        });
    }
    if let Some(paper) = c.paper_antagonist_max_pmas {
        checks.push(Check {
            what: format!("{label}: most antagonist PMAs in the first half period"),
            paper: paper.to_string(),
            emulator: c
                .antagonist_max_pmas
                .map_or("–".to_owned(), |n| n.to_string()),
            matches: c.antagonist_max_pmas == Some(paper),
        });
    }
    if let Some(paper) = c.paper_rmse_deg {
        let rel = (c.rmse_deg - paper) / paper;
        checks.push(Check {
            what: format!("{label}: RMSE (±{:.0} %)", RMSE_TOLERANCE * 100.0),
            paper: format!("{paper:.4}°"),
            emulator: format!("{:.4}° ({:+.0} %)", c.rmse_deg, rel * 100.0),
            matches: rel.abs() <= RMSE_TOLERANCE,
        });
    }
    if let (Some(lo), Some(hi)) = (c.paper_err_min_deg, c.paper_err_max_deg) {
        checks.push(Check {
            what: format!("{label}: error range (each end ±30 %)"),
            paper: format!("[{lo:.1}, {hi:.1}]°"),
            emulator: format!("[{:.2}, {:.2}]°", c.err_min_deg, c.err_max_deg),
            matches: ((c.err_min_deg - lo) / lo).abs() <= RMSE_TOLERANCE
                && ((c.err_max_deg - hi) / hi).abs() <= RMSE_TOLERANCE,
        });
    }
}

fn ranking_checks(cases: &[CaseResult], checks: &mut Vec<Check>) {
    let sim = |p| find(cases, Section::Simulation, p, 1.0);
    if let (Some(s), Some(d), Some(m)) = (sim("s-pma"), sim("d-pma"), sim("multi-pma-4")) {
        checks.push(Check {
            what: "simulation: angle RMSE ranking S-PMA > D-PMA > Multi-PMA".to_owned(),
            paper: "S > D > Multi (Fig. 7(b))".to_owned(),
            emulator: format!(
                "{:.3}° > {:.3}° > {:.3}°",
                s.rmse_deg, d.rmse_deg, m.rmse_deg
            ),
            matches: s.rmse_deg > d.rmse_deg && d.rmse_deg > m.rmse_deg,
        });
        checks.push(Check {
            what: "simulation: D-PMA stalls for less time than S-PMA".to_owned(),
            paper: "1.9 s < 2.3 s".to_owned(),
            emulator: format!("{:.2} s < {:.2} s", d.stall_time_s, s.stall_time_s),
            matches: d.stall_time_s < s.stall_time_s,
        });
    }
    let exp = |p, w| find(cases, Section::Experiment, p, w);
    for profile in ["multi-pma-2", "multi-pma-4"] {
        if let (Some(slow), Some(fast)) = (exp(profile, 1.0), exp(profile, 2.0)) {
            checks.push(Check {
                what: format!("experiment {profile}: 20 sin 2t worse than 20 sin t"),
                paper: format!(
                    "{:.4}° > {:.4}°",
                    fast.paper_rmse_deg.unwrap_or(f64::NAN),
                    slow.paper_rmse_deg.unwrap_or(f64::NAN)
                ),
                emulator: format!("{:.4}° > {:.4}°", fast.rmse_deg, slow.rmse_deg),
                matches: fast.rmse_deg > slow.rmse_deg,
            });
        }
    }
    for omega in [1.0, 2.0] {
        if let (Some(two), Some(four)) = (exp("multi-pma-2", omega), exp("multi-pma-4", omega)) {
            checks.push(Check {
                what: format!("experiment ω={omega}: N = 4 beats N = 2 (target)"),
                paper: format!(
                    "{:.4}° < {:.4}°",
                    four.paper_rmse_deg.unwrap_or(f64::NAN),
                    two.paper_rmse_deg.unwrap_or(f64::NAN)
                ),
                emulator: format!("{:.4}° < {:.4}°", four.rmse_deg, two.rmse_deg),
                matches: four.rmse_deg < two.rmse_deg,
            });
        }
    }
}

fn section_name(s: Section) -> &'static str {
    match s {
        Section::Simulation => "simulation",
        Section::Experiment => "experiment",
        Section::Robustness => "robustness",
    }
}

/// The report as text: the paper's cases with the paper's controller, the
/// two controllers side by side, the recruitment time lines, the checks.
pub fn render_text(report: &ReproduceReport) -> String {
    let mut s = render_paper_cases(report);
    s.push_str(&render_controller_comparison(report));
    s.push_str(&render_recruitment_and_checks(report));
    s
}

fn render_paper_cases(report: &ReproduceReport) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<11} {:<12} {:>3} {:>8} {:>9} {:>17} {:>17} {:>15}  stalls (emulator | paper)",
        "section", "profile", "ω", "RMSE°", "paper", "error range°", "paper range°", "angle range°"
    );
    for c in report
        .cases
        .iter()
        .filter(|c| c.controller == Controller::Paper && c.section != Section::Robustness)
    {
        let paper_range = match (c.paper_err_min_deg, c.paper_err_max_deg) {
            (Some(lo), Some(hi)) => format!("[{lo:.1}, {hi:.1}]"),
            _ => "–".to_owned(),
        };
        let _ = writeln!(
            s,
            "{:<11} {:<12} {:>3} {:>8.4} {:>9} {:>17} {:>17} {:>15}  {} | {}",
            section_name(c.section),
            c.profile,
            c.omega_rad_s,
            c.rmse_deg,
            c.paper_rmse_deg
                .map_or("–".to_owned(), |v| format!("{v:.4}")),
            format!("[{:.2}, {:.2}]", c.err_min_deg, c.err_max_deg),
            paper_range,
            format!("[{:.1}, {:.1}]", c.angle_min_deg, c.angle_max_deg),
            fmt_intervals(&c.stall_intervals_s),
            c.paper_stall_intervals_s
                .as_deref()
                .map_or("–".to_owned(), fmt_intervals),
        );
    }
    s
}

fn fmt_run(c: &CaseResult) -> String {
    format!(
        "{:>7.4} {:>15} {:>7.3} {:>6.1}",
        c.rmse_deg,
        format!("[{:.2}, {:.2}]", c.err_min_deg, c.err_max_deg),
        c.air_g.unwrap_or(f64::NAN),
        c.valve_switchings_per_s.unwrap_or(f64::NAN)
    )
}

/// Experiment and robustness cases: the paper's controller and the
/// model-based one on the same line, with Table 3 / Fig. 15 beside.
fn render_controller_comparison(report: &ReproduceReport) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "\ncontrollers side by side (RMSE °, error range °, supply air g, valve switchings /s):"
    );
    let _ = writeln!(
        s,
        "{:<11} {:<12} {:>3} {:<27} | {:>7} {:>15} {:>7} {:>6} | {:>7} {:>15} {:>7} {:>6} | paper (Table 3, Fig. 15)",
        "section",
        "profile",
        "ω",
        "variant",
        "paper",
        "range",
        "air g",
        "sw/s",
        "model",
        "range",
        "air g",
        "sw/s"
    );
    for model in report
        .cases
        .iter()
        .filter(|c| c.controller == Controller::ModelBased)
    {
        let Some(paper) = paper_twin(&report.cases, model) else {
            continue;
        };
        let published = match (
            paper.paper_rmse_deg,
            paper.paper_err_min_deg,
            paper.paper_err_max_deg,
        ) {
            (Some(r), Some(lo), Some(hi)) => format!("{r:.4} [{lo:.1}, {hi:.1}]"),
            _ => "–".to_owned(),
        };
        let _ = writeln!(
            s,
            "{:<11} {:<12} {:>3} {:<27} | {} | {} | {}",
            section_name(model.section),
            model.profile,
            model.omega_rad_s,
            model.variant,
            fmt_run(paper),
            fmt_run(model),
            published
        );
    }
    s
}

fn render_recruitment_and_checks(report: &ReproduceReport) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "\nrecruitment (n_A/n_B, segments ≥ {RECRUITMENT_SUMMARY_MIN_S} s):"
    );
    for c in report
        .cases
        .iter()
        .filter(|c| c.section != Section::Robustness)
    {
        let line: Vec<String> = c
            .recruitment_summary
            .iter()
            .map(|r| format!("{:.2}–{:.2} s {}/{}", r.start_s, r.end_s, r.n_a, r.n_b))
            .collect();
        let _ = writeln!(
            s,
            "  {} {} ω={} {} ({} changes): {}",
            section_name(c.section),
            c.profile,
            c.omega_rad_s,
            c.controller,
            c.recruitment_changes,
            line.join(", ")
        );
    }
    let _ = writeln!(s, "\nchecks against the paper:");
    for k in &report.checks {
        let _ = writeln!(
            s,
            "  [{}] {}: paper {} | emulator {}",
            if k.matches { "match" } else { "MISS " },
            k.what,
            k.paper,
            k.emulator
        );
    }
    s
}
