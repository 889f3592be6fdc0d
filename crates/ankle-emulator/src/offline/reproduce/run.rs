//! One case through the closed loop (`simulate`), summarised beside the
//! paper's figures.

use ankle_analysis::{RecruitmentSegment, summarize_timeline};
use ankle_profile::{BenchProfile, GainSet, TrajectorySpec};
use ankle_protocol::ControllerKind;
use serde::Serialize;

use super::cases::{AMPLITUDE_DEG, PaperCase, ReproduceOptions, Section, Variant};
use crate::offline::plant_params;
use crate::offline::simulate::{PlantOverrides, SimulateError, SimulateRequest, simulate};
use ankle_model::calibratable;

/// Recruitment segments shorter than this are read as chatter, s.
pub const RECRUITMENT_SUMMARY_MIN_S: f64 = 0.15;

/// The emulator's result for one case, beside the paper's figures.
#[derive(Debug, Clone, Serialize)]
pub struct CaseResult {
    /// `simulation`, `experiment` or `robustness`.
    pub section: Section,
    /// Control law: `paper` or `model`.
    #[serde(with = "ankle_profile::controller_serde")]
    pub controller: ControllerKind,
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
    /// A calibrated plant names a key that is not calibratable.
    #[error("calibrated plant: `{0}` is not a calibratable key (see `calibrate --list-params`)")]
    UnknownPlantKey(String),
}

/// Run one case as the paper did: its controller, the nominal setting.
pub fn run_case(
    case: &PaperCase,
    options: &ReproduceOptions,
) -> Result<CaseResult, ReproduceError> {
    let variant = Variant::nominal(case.section, options);
    run_case_with(case, ControllerKind::Paper, &variant, options)
}

/// Run one case with `controller` in `variant` of its setting (the
/// controller is told the options' load, whatever the plant carries).
pub fn run_case_with(
    case: &PaperCase,
    controller: ControllerKind,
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
    if !options.plant_values.is_empty() {
        let mut plant = plant_params(&profile);
        for (key, value) in &options.plant_values {
            let param = calibratable(key)
                .ok_or_else(|| ReproduceError::UnknownPlantKey((*key).to_owned()))?;
            param.set(&mut plant, *value);
        }
        req.plant = Some(plant);
        // The prototype's load (the paper does not state it): the
        // experiment section's plant carries it; the simulation section
        // keeps the load its text states.
        if case.section == Section::Experiment
            && variant.name == "nominal"
            && let Some((_, kg)) = options
                .plant_values
                .iter()
                .find(|(k, _)| *k == "ankle.load_mass_kg")
        {
            req.load_kg = Some(*kg);
        }
    }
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
