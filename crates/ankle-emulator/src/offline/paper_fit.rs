//! The paper as a data set (docs/model.md §4.5): plant parameters the paper
//! does not give, fitted to the paper's own published figures — Table 3's
//! RMSE and Fig. 15's error ranges of the four experiment cases, and the
//! stall intervals of the simulation section — by running the seven paper
//! cases closed loop (`reproduce`'s cases, the paper's controller) on a
//! plant with the candidate values.
//!
//! The fitted values apply to every case (one plant, both sections), so the
//! simulation section's stall intervals constrain them; the controllers are
//! configured from the profiles as they are (the firmware does not know the
//! bench's true plant). One exception: `ankle.load_mass_kg`, which the paper
//! does not state for its prototype, is the load of the experiment cases
//! only; the simulation cases keep the 3 kg the paper states.
//!
//! Cost (each term relative to the paper's figure, squared):
//! 10 × RMSE + 1 × each end of the error range, per experiment case;
//! 10 × the shortfall of N = 4 against 0.95 × N = 2 at 20 sin t (the paper's
//! ranking); per simulation case, 20 × the part of each stall end's distance
//! beyond 0.2 s (s²), 5 per stall interval too many or too few.
//! Searched with `argmin`'s Nelder–Mead on the parameters mapped to [0, 1]
//! (as `calibrate`), from the profiles' values, then restarted once from its
//! best point with a smaller simplex.

use std::cell::Cell;

use ankle_protocol::ControllerKind;
use argmin::core::{CostFunction, Executor, State};
use argmin::solver::neldermead::NelderMead;
use serde::Serialize;

use crate::offline::calibrate::FitParam;
use crate::offline::plant_params;
use crate::offline::reproduce::{
    CaseResult, ReproduceError, ReproduceOptions, Section, Variant, paper_cases, run_case_with,
};

/// Tolerance of the goal on Table 3's RMSE, relative.
pub const GOAL_RMSE_TOLERANCE: f64 = 0.15;
/// Tolerance of the goal on the stall ends, s.
pub const GOAL_STALL_TOLERANCE_S: f64 = 0.3;

/// What to fit.
#[derive(Debug, Clone)]
pub struct PaperFitRequest {
    /// The setting of the cases (profiles, load, seed).
    pub options: ReproduceOptions,
    /// The parameters to fit.
    pub params: Vec<FitParam>,
    /// Most Nelder–Mead iterations of the first search (the restart takes
    /// half as many).
    pub max_iters: u64,
}

/// One paper case as the fit sees it.
#[derive(Debug, Clone, Serialize)]
pub struct FitCase {
    /// `simulation` or `experiment`.
    pub section: Section,
    /// Profile stem.
    pub profile: String,
    /// ω, rad/s.
    pub omega_rad_s: f64,
    /// The emulator's RMSE, degrees.
    pub rmse_deg: f64,
    /// Table 3's, degrees.
    pub paper_rmse_deg: Option<f64>,
    /// The emulator's error range, degrees.
    pub err_range_deg: [f64; 2],
    /// Fig. 15's, degrees.
    pub paper_err_range_deg: Option<[f64; 2]>,
    /// The emulator's stall intervals, s.
    pub stall_intervals_s: Vec<[f64; 2]>,
    /// The paper's, s.
    pub paper_stall_intervals_s: Option<Vec<[f64; 2]>>,
}

impl From<&CaseResult> for FitCase {
    fn from(c: &CaseResult) -> Self {
        Self {
            section: c.section,
            profile: c.profile.clone(),
            omega_rad_s: c.omega_rad_s,
            rmse_deg: c.rmse_deg,
            paper_rmse_deg: c.paper_rmse_deg,
            err_range_deg: [c.err_min_deg, c.err_max_deg],
            paper_err_range_deg: c
                .paper_err_min_deg
                .zip(c.paper_err_max_deg)
                .map(<[f64; 2]>::from),
            stall_intervals_s: c.stall_intervals_s.clone(),
            paper_stall_intervals_s: c.paper_stall_intervals_s.clone(),
        }
    }
}

/// The goal of docs/model.md §4.5, judged on a set of cases.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Goal {
    /// Every Table 3 RMSE within ±15 %.
    pub rmse_within_15_pct: bool,
    /// N = 4 below N = 2 at 20 sin t.
    pub n4_beats_n2_at_sin_t: bool,
    /// Every stall end within 0.3 s of the paper's, same count.
    pub stalls_within_0_3_s: bool,
}

impl Goal {
    /// Whether all of it holds.
    pub fn met(&self) -> bool {
        self.rmse_within_15_pct && self.n4_beats_n2_at_sin_t && self.stalls_within_0_3_s
    }
}

/// A fitted value.
#[derive(Debug, Clone, Serialize)]
pub struct FitValue {
    /// Calibratable key.
    pub key: &'static str,
    /// Unit.
    pub unit: &'static str,
    /// The profiles' value (the start).
    pub initial: f64,
    /// The fitted value.
    pub value: f64,
}

/// The outcome of a paper fit.
#[derive(Debug, Clone, Serialize)]
pub struct PaperFitReport {
    /// Fitted values, in the order asked.
    pub values: Vec<FitValue>,
    /// The cases before (the profiles as they are).
    pub before: Vec<FitCase>,
    /// The cases with the fitted values.
    pub after: Vec<FitCase>,
    /// Cost before.
    pub cost_before: f64,
    /// Cost after.
    pub cost_after: f64,
    /// The goal before.
    pub goal_before: Goal,
    /// The goal after.
    pub goal_after: Goal,
    /// Cost evaluations (each runs the seven cases).
    pub evaluations: u64,
}

fn stall_cost(c: &CaseResult) -> f64 {
    let Some(paper) = &c.paper_stall_intervals_s else {
        return 0.0;
    };
    let mut cost = 5.0 * (paper.len().abs_diff(c.stall_intervals_s.len())) as f64;
    for (p, e) in paper.iter().zip(&c.stall_intervals_s) {
        for k in 0..2 {
            let beyond = ((p[k] - e[k]).abs() - 0.2).max(0.0);
            cost += 20.0 * beyond * beyond;
        }
    }
    cost
}

fn rel2(value: f64, paper: f64) -> f64 {
    if value.is_finite() {
        ((value - paper) / paper).powi(2)
    } else {
        1.0e3
    }
}

fn experiment<'a>(cases: &'a [CaseResult], profile: &str, omega: f64) -> Option<&'a CaseResult> {
    cases.iter().find(|c| {
        c.section == Section::Experiment && c.profile == profile && c.omega_rad_s == omega
    })
}

/// The fit's cost of a set of the seven cases (see the module's text).
pub fn cost_of(cases: &[CaseResult]) -> f64 {
    let mut cost = 0.0;
    for c in cases {
        if let Some(p) = c.paper_rmse_deg {
            cost += 10.0 * rel2(c.rmse_deg, p);
        }
        if let (Some(lo), Some(hi)) = (c.paper_err_min_deg, c.paper_err_max_deg) {
            cost += rel2(c.err_min_deg, lo) + rel2(c.err_max_deg, hi);
        }
        cost += stall_cost(c);
    }
    if let (Some(n2), Some(n4)) = (
        experiment(cases, "multi-pma-2", 1.0),
        experiment(cases, "multi-pma-4", 1.0),
    ) {
        let short = (n4.rmse_deg / (0.95 * n2.rmse_deg) - 1.0).max(0.0);
        cost += 10.0 * short * short;
    }
    cost
}

/// The goal on a set of the seven cases.
pub fn goal_of(cases: &[CaseResult]) -> Goal {
    let rmse_within_15_pct = cases.iter().all(|c| {
        c.paper_rmse_deg
            .is_none_or(|p| ((c.rmse_deg - p) / p).abs() <= GOAL_RMSE_TOLERANCE)
    });
    let n4_beats_n2_at_sin_t = match (
        experiment(cases, "multi-pma-2", 1.0),
        experiment(cases, "multi-pma-4", 1.0),
    ) {
        (Some(n2), Some(n4)) => n4.rmse_deg < n2.rmse_deg,
        _ => false,
    };
    let stalls_within_0_3_s = cases.iter().all(|c| {
        c.paper_stall_intervals_s.as_ref().is_none_or(|paper| {
            paper.len() == c.stall_intervals_s.len()
                && paper.iter().zip(&c.stall_intervals_s).all(|(p, e)| {
                    (p[0] - e[0]).abs() <= GOAL_STALL_TOLERANCE_S
                        && (p[1] - e[1]).abs() <= GOAL_STALL_TOLERANCE_S
                })
        })
    });
    Goal {
        rmse_within_15_pct,
        n4_beats_n2_at_sin_t,
        stalls_within_0_3_s,
    }
}

/// The seven paper cases (paper controller, nominal setting) on `options`.
pub fn run_paper_cases(options: &ReproduceOptions) -> Result<Vec<CaseResult>, ReproduceError> {
    paper_cases()
        .iter()
        .map(|case| {
            let variant = Variant::nominal(case.section, options);
            run_case_with(case, ControllerKind::Paper, &variant, options)
        })
        .collect()
}

struct Problem<'a> {
    req: &'a PaperFitRequest,
    evaluations: Cell<u64>,
}

impl Problem<'_> {
    fn values_at(&self, unit: &[f64]) -> Vec<(&'static str, f64)> {
        self.req
            .params
            .iter()
            .zip(unit)
            .map(|(f, u)| (f.param.key, f.min + u.clamp(0.0, 1.0) * (f.max - f.min)))
            .collect()
    }

    fn options_at(&self, unit: &[f64]) -> ReproduceOptions {
        let mut options = self.req.options.clone();
        options.plant_values = self.values_at(unit);
        options
    }
}

impl CostFunction for Problem<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, unit: &Self::Param) -> Result<f64, argmin::core::Error> {
        self.evaluations.set(self.evaluations.get() + 1);
        let outside: f64 = unit.iter().map(|u| (u - u.clamp(0.0, 1.0)).powi(2)).sum();
        let cost = match run_paper_cases(&self.options_at(unit)) {
            Ok(cases) => cost_of(&cases),
            // A plant the values make impossible.
            Err(_) => 1.0e6,
        };
        Ok(cost + 1.0e3 * outside)
    }
}

fn simplex(center: &[f64], size: f64) -> Vec<Vec<f64>> {
    let mut out = vec![center.to_vec()];
    for i in 0..center.len() {
        let mut v = center.to_vec();
        v[i] = if center[i] + size <= 1.0 {
            center[i] + size
        } else {
            center[i] - size
        };
        out.push(v);
    }
    out
}

fn search<'a>(
    problem: Problem<'a>,
    start: Vec<Vec<f64>>,
    max_iters: u64,
) -> Result<(Vec<f64>, Problem<'a>), String> {
    let solver = NelderMead::new(start)
        .with_sd_tolerance(1.0e-6)
        .map_err(|e| e.to_string())?;
    let result = Executor::new(problem, solver)
        .configure(|state| state.max_iters(max_iters))
        .run()
        .map_err(|e| e.to_string())?;
    let best = result
        .state()
        .get_best_param()
        .cloned()
        .ok_or("no best point")?;
    let problem = result
        .problem
        .problem
        .ok_or("the problem was not returned")?;
    Ok((best, problem))
}

/// Why a paper fit could not run.
#[derive(Debug, thiserror::Error)]
pub enum PaperFitError {
    /// No parameter to fit.
    #[error("no parameter to fit")]
    NoParams,
    /// A case failed.
    #[error(transparent)]
    Reproduce(#[from] ReproduceError),
    /// The optimiser failed.
    #[error("optimiser: {0}")]
    Optimiser(String),
}

/// Fits `req.params` to the paper's figures.
pub fn fit_to_paper(req: &PaperFitRequest) -> Result<PaperFitReport, PaperFitError> {
    if req.params.is_empty() {
        return Err(PaperFitError::NoParams);
    }
    // The start: the profiles' values (one plant for all: read from the
    // first case's profile; the profiles share these keys' values).
    let first = ankle_profile::BenchProfile::load(req.options.profiles_dir.join("s-pma.toml"))
        .map_err(ReproduceError::from)?;
    let base = plant_params(&first);
    let start: Vec<f64> = req
        .params
        .iter()
        .map(|f| ((f.param.get(&base) - f.min) / (f.max - f.min)).clamp(0.0, 1.0))
        .collect();
    let mut plain = req.options.clone();
    plain.plant_values.clear();
    let before = run_paper_cases(&plain)?;
    let problem = Problem {
        req,
        evaluations: Cell::new(0),
    };
    let (best, problem) =
        search(problem, simplex(&start, 0.2), req.max_iters).map_err(PaperFitError::Optimiser)?;
    let (best, problem) = search(problem, simplex(&best, 0.05), req.max_iters / 2 + 1)
        .map_err(PaperFitError::Optimiser)?;
    let options = problem.options_at(&best);
    let after = run_paper_cases(&options)?;
    let values = req
        .params
        .iter()
        .zip(&options.plant_values)
        .map(|(f, (key, value))| FitValue {
            key,
            unit: f.param.unit,
            initial: f.param.get(&base),
            value: *value,
        })
        .collect();
    Ok(PaperFitReport {
        values,
        cost_before: cost_of(&before),
        cost_after: cost_of(&after),
        goal_before: goal_of(&before),
        goal_after: goal_of(&after),
        before: before.iter().map(FitCase::from).collect(),
        after: after.iter().map(FitCase::from).collect(),
        evaluations: problem.evaluations.get(),
    })
}

/// The calibratable values of a plant file (`paper-fit --out`, the
/// `--emulate-plant` format), for `reproduce --calibrated`: every key must
/// be calibratable (`calibrate --list-params`).
pub fn load_plant_values(path: &std::path::Path) -> Result<Vec<(&'static str, f64)>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let table: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| format!("{}: not TOML: {}", path.display(), e.message()))?;
    let mut out = Vec::new();
    let mut stack: Vec<(String, &toml::Table)> = vec![(String::new(), &table)];
    while let Some((prefix, t)) = stack.pop() {
        for (k, v) in t {
            let key = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            match v {
                toml::Value::Table(sub) => stack.push((key, sub)),
                toml::Value::Float(_) | toml::Value::Integer(_) => {
                    let param = ankle_model::calibratable(&key).ok_or_else(|| {
                        format!("{}: `{key}` is not a calibratable key", path.display())
                    })?;
                    let value = v.as_float().or_else(|| v.as_integer().map(|i| i as f64));
                    let value = value.unwrap_or(f64::NAN);
                    if !param.in_bounds(value) {
                        return Err(format!(
                            "{}: `{key}` = {value} is outside [{}, {}]",
                            path.display(),
                            param.min,
                            param.max
                        ));
                    }
                    out.push((param.key, value));
                }
                _ => return Err(format!("{}: `{key}` is not a number", path.display())),
            }
        }
    }
    out.sort_by_key(|(k, _)| *k);
    Ok(out)
}

/// The seven cases side by side, uncalibrated and calibrated, as text.
pub fn render_side_by_side(before: &[FitCase], after: &[FitCase]) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<11} {:<12} {:>3}  {:>8} {:>8} {:>8}  {:>14} {:>14} {:>14}  stalls paper | uncal. | cal.",
        "section",
        "profile",
        "ω",
        "paper°",
        "uncal.°",
        "cal.°",
        "paper range°",
        "uncal. range°",
        "cal. range°"
    );
    let iv = |v: &[[f64; 2]]| {
        if v.is_empty() {
            "none".to_owned()
        } else {
            v.iter()
                .map(|i| format!("{:.2}–{:.2}", i[0], i[1]))
                .collect::<Vec<_>>()
                .join(", ")
        }
    };
    for (b, a) in before.iter().zip(after) {
        let range = |r: [f64; 2]| format!("[{:.2}, {:.2}]", r[0], r[1]);
        let _ = writeln!(
            s,
            "{:<11} {:<12} {:>3}  {:>8} {:>8.4} {:>8.4}  {:>14} {:>14} {:>14}  {} | {} | {}",
            match b.section {
                Section::Simulation => "simulation",
                Section::Experiment => "experiment",
                Section::Robustness => "robustness",
            },
            b.profile,
            b.omega_rad_s,
            b.paper_rmse_deg
                .map_or("–".to_owned(), |v| format!("{v:.4}")),
            b.rmse_deg,
            a.rmse_deg,
            b.paper_err_range_deg.map_or("–".to_owned(), range),
            range(b.err_range_deg),
            range(a.err_range_deg),
            b.paper_stall_intervals_s
                .as_deref()
                .map_or("–".to_owned(), iv),
            iv(&b.stall_intervals_s),
            iv(&a.stall_intervals_s),
        );
    }
    s
}
