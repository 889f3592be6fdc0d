//! The cases `reproduce` runs and the settings they run with: the paper's
//! seven (docs/model.md §4.1–4.2), each experiment case with both
//! controllers, and the robustness variants (§4.3).

use std::path::PathBuf;

use ankle_analysis::StallCriteria;
use ankle_profile::GainSet;
use ankle_protocol::ControllerKind;
use serde::Serialize;

use crate::offline::simulate::PlantOverrides;

/// Amplitude of every case's θd, degrees.
pub const AMPLITUDE_DEG: f64 = 20.0;
/// Run length of the simulation-section cases, s: one period of 20 sin t
/// (the paper describes the stalls of the first period, up to 5.4 s).
pub const SIMULATION_DURATION_S: f64 = 6.3;
/// Run length of the experiment-section cases, s.
pub const EXPERIMENT_DURATION_S: f64 = 12.0;
/// Profile of the robustness cases (the paper's prototype).
pub const ROBUSTNESS_PROFILE: &str = "multi-pma-4";
/// Plant loads of the robustness cases, kg (the controllers are told the nominal load).
pub const ROBUSTNESS_LOADS_KG: [f64; 3] = [1.0, 3.0, 5.0];
/// Valve dead time of the robustness case, ms.
pub const ROBUSTNESS_DEAD_TIME_MS: f64 = 10.0;
/// Force-transducer noise of the robustness case (standard deviation), N:
/// ≈ 5 % of the agonist's largest force at 20° with 3 kg.
pub const ROBUSTNESS_FORCE_NOISE_STD_N: f64 = 5.0;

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
    /// A calibrated plant (docs/model.md §4.5): calibratable keys and values
    /// (`ankle_model::calibratable`) set over every case's profile plant,
    /// both sections (except `ankle.load_mass_kg`: the load of the
    /// experiment section's plant only, the paper states 3 kg for its
    /// simulation); the controllers are still configured from the
    /// profiles. Empty: the profiles as they are.
    pub plant_values: Vec<(&'static str, f64)>,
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
            plant_values: Vec::new(),
        }
    }
}

/// The bench effects the experiment-section cases run with: none. The
/// paper names valve response and PMA hysteresis as the cause of its
/// prototype's extra error, but on this plant every one of them tried
/// (the `reproduce` module docs, "Calibration notes") moved the emulator away from Table 3.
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

/// The robustness cases (the `reproduce` module docs): per ω, every load of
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

/// Every run of `reproduce`: each paper case with the paper's controller,
/// each experiment case also with the model-based one, then each robustness
/// case with both.
pub fn all_runs(options: &ReproduceOptions) -> Vec<(PaperCase, ControllerKind, Variant)> {
    let mut runs = Vec::new();
    for case in paper_cases() {
        let variant = Variant::nominal(case.section, options);
        if case.section == Section::Experiment {
            runs.push((case.clone(), ControllerKind::Paper, variant.clone()));
            runs.push((case, ControllerKind::ModelBased, variant));
        } else {
            runs.push((case, ControllerKind::Paper, variant));
        }
    }
    for (case, variant) in robustness_cases(options) {
        runs.push((case.clone(), ControllerKind::Paper, variant.clone()));
        runs.push((case, ControllerKind::ModelBased, variant));
    }
    runs
}

pub(super) fn section_name(s: Section) -> &'static str {
    match s {
        Section::Simulation => "simulation",
        Section::Experiment => "experiment",
        Section::Robustness => "robustness",
    }
}
