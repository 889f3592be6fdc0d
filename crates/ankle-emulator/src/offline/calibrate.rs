//! `calibrate`: fit named plant parameters to recorded runs (docs/model.md
//! §5.2).
//!
//! Each run is replayed open loop ([`replay_open_loop`]); the residuals are
//! the model's angle and side pressures against the recorded ones, every
//! `stride`-th sample, scaled by the sensors' resolution (angle 0.1°,
//! pressure 2 kPa) so both count alike. The optimiser is `argmin`'s
//! Nelder–Mead on the parameters mapped to [0, 1] within their bounds
//! (bounded by clamping, with a quadratic penalty outside), restarted once
//! from its best point with a small simplex as the local refinement: the
//! cost is a sum over a simulation with discrete valve events, so it has no
//! analytic gradient, and a few parameters make a simplex cheap. The
//! uncertainty comes from the residual Jacobian at the optimum (central
//! differences): covariance s² (JᵀJ)⁺ with s² the residual variance; a
//! parameter correlated above 0.9 with another, or without influence on
//! the residuals, is reported as not identifiable from these runs.

use std::cell::Cell;

use argmin::core::{CostFunction, Executor, State};
use argmin::solver::neldermead::NelderMead;
use nalgebra::DMatrix;
use serde::Serialize;

use ankle_model::{CalibratableParam, PlantParams, calibratable};
use ankle_protocol::Telemetry;

use crate::offline::replay::replay_open_loop;

/// Angle residual scale, degrees (the encoder's 0.036° count, rounded up).
pub const ANGLE_SCALE_DEG: f64 = 0.1;
/// Pressure residual scale, kPa (the wire's 1 kPa, doubled).
pub const PRESSURE_SCALE_KPA: f64 = 2.0;
/// Correlation above which two parameters are reported as not separable.
pub const CORRELATION_LIMIT: f64 = 0.9;

/// One recorded run to fit against.
#[derive(Debug, Clone)]
pub struct Recording {
    /// A name for reports (the file or run id).
    pub name: String,
    /// The run's telemetry samples, in time order.
    pub samples: Vec<Telemetry>,
    /// Control period, µs.
    pub control_period_us: u32,
}

/// One parameter to fit, with its search bounds.
#[derive(Debug, Clone, Copy)]
pub struct FitParam {
    /// The parameter.
    pub param: &'static CalibratableParam,
    /// Lowest value searched.
    pub min: f64,
    /// Highest value searched.
    pub max: f64,
}

/// What to fit.
#[derive(Debug, Clone)]
pub struct CalibrationRequest<'a> {
    /// The plant before calibration (the profile, with any earlier calibration).
    pub base: PlantParams,
    /// The runs to fit.
    pub runs: &'a [Recording],
    /// Runs to report the RMSE on, not fitted.
    pub held_out: &'a [Recording],
    /// The parameters to fit.
    pub params: Vec<FitParam>,
    /// Every `stride`-th sample enters the residuals (≥ 1).
    pub stride: usize,
    /// Most Nelder–Mead iterations of the first search.
    pub max_iters: u64,
}

/// Why a calibration cannot run.
#[derive(Debug, thiserror::Error)]
pub enum CalibrationError {
    /// A parameter name that is not calibratable.
    #[error("unknown parameter `{0}` (see `calibrate --list-params`)")]
    UnknownParam(String),
    /// The same parameter twice.
    #[error("parameter `{0}` named twice")]
    DuplicateParam(String),
    /// Search bounds outside the physical range, or empty.
    #[error(
        "bounds of `{key}` [{min}, {max}] are outside its physical range [{lo}, {hi}] or empty"
    )]
    Bounds {
        /// The parameter.
        key: String,
        /// Requested lower bound.
        min: f64,
        /// Requested upper bound.
        max: f64,
        /// Physical lower bound.
        lo: f64,
        /// Physical upper bound.
        hi: f64,
    },
    /// No parameter to fit.
    #[error("no parameter to fit")]
    NoParams,
    /// No run, or a run without samples.
    #[error("run `{0}` has no samples")]
    NoSamples(String),
    /// No run at all.
    #[error("no run to fit")]
    NoRuns,
    /// The plant parameters are out of range.
    #[error(transparent)]
    Params(#[from] ankle_model::ParamsError),
    /// The optimiser failed.
    #[error("optimiser: {0}")]
    Optimiser(String),
}

/// `key` → a parameter with its physical bounds, or `key=min:max` with
/// narrower ones.
pub fn parse_fit_param(spec: &str) -> Result<FitParam, CalibrationError> {
    let (key, bounds) = match spec.split_once('=') {
        Some((k, b)) => (k.trim(), Some(b)),
        None => (spec.trim(), None),
    };
    let param = calibratable(key).ok_or_else(|| CalibrationError::UnknownParam(key.to_owned()))?;
    let (min, max) = match bounds {
        None => (param.min, param.max),
        Some(b) => {
            let bad = || CalibrationError::Bounds {
                key: key.to_owned(),
                min: f64::NAN,
                max: f64::NAN,
                lo: param.min,
                hi: param.max,
            };
            let (lo, hi) = b.split_once(':').ok_or_else(bad)?;
            (
                lo.trim().parse().map_err(|_| bad())?,
                hi.trim().parse().map_err(|_| bad())?,
            )
        }
    };
    fit_param(key, min, max)
}

/// A parameter with bounds `[min, max]`, checked against its physical range.
pub fn fit_param(key: &str, min: f64, max: f64) -> Result<FitParam, CalibrationError> {
    let param = calibratable(key).ok_or_else(|| CalibrationError::UnknownParam(key.to_owned()))?;
    if !(param.in_bounds(min) && param.in_bounds(max) && min < max) {
        return Err(CalibrationError::Bounds {
            key: key.to_owned(),
            min,
            max,
            lo: param.min,
            hi: param.max,
        });
    }
    Ok(FitParam { param, min, max })
}

/// The residuals of a parameter set, unscaled.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct ResidualFigures {
    /// Angle RMSE, model − recording, degrees.
    pub angle_rmse_deg: f64,
    /// Side pressure RMSE (both sides pooled), kPa.
    pub pressure_rmse_kpa: f64,
    /// The optimiser's cost: the sum of squared scaled residuals.
    pub cost: f64,
    /// Residuals counted (each of angle, pressure A, pressure B).
    pub samples: u64,
}

/// One fitted parameter.
#[derive(Debug, Clone, Serialize)]
pub struct FittedParam {
    /// Profile key.
    pub key: &'static str,
    /// Unit.
    pub unit: &'static str,
    /// Value before calibration.
    pub initial: f64,
    /// Fitted value.
    pub value: f64,
    /// One standard deviation from the residual Jacobian (absent when the
    /// runs carry no information on it).
    pub std_error: Option<f64>,
    /// Search bounds.
    pub bounds: [f64; 2],
    /// False when the runs cannot tell this parameter's value (correlated
    /// above 0.9 with another, or without influence on the residuals).
    pub identifiable: bool,
}

/// A pair of parameters whose estimates are correlated above 0.9.
#[derive(Debug, Clone, Serialize)]
pub struct Correlation {
    /// First parameter.
    pub a: &'static str,
    /// Second parameter.
    pub b: &'static str,
    /// Correlation coefficient of their estimates.
    pub r: f64,
}

/// The outcome of a calibration.
#[derive(Debug, Clone, Serialize)]
pub struct CalibrationReport {
    /// Fitted parameters, in the order asked.
    pub params: Vec<FittedParam>,
    /// Parameter pairs correlated above 0.9.
    pub correlations: Vec<Correlation>,
    /// Keys of the parameters the runs cannot identify.
    pub not_identifiable: Vec<&'static str>,
    /// Residuals on the fitted runs before calibration.
    pub before: ResidualFigures,
    /// Residuals on the fitted runs after.
    pub after: ResidualFigures,
    /// Residuals on the held-out runs before (absent without any).
    pub held_out_before: Option<ResidualFigures>,
    /// Residuals on the held-out runs after.
    pub held_out_after: Option<ResidualFigures>,
    /// Open-loop replays run (one per run per cost evaluation).
    pub replays: u64,
    /// Nelder–Mead iterations (both searches).
    pub iterations: u64,
}

impl CalibrationReport {
    /// The fitted values as (key, value) pairs, for a plant file.
    pub fn values(&self) -> Vec<(&'static str, f64)> {
        self.params.iter().map(|p| (p.key, p.value)).collect()
    }
}

/// Progress of a running calibration.
#[derive(Debug, Clone, Copy)]
pub struct Progress {
    /// Cost evaluations so far.
    pub evaluations: u64,
    /// Evaluations the search may take at most (a bound for a progress bar).
    pub budget: u64,
    /// Best cost so far.
    pub best_cost: f64,
}

struct Problem<'a, 'p> {
    req: &'a CalibrationRequest<'a>,
    replays: Cell<u64>,
    evaluations: Cell<u64>,
    best: Cell<f64>,
    budget: u64,
    progress: &'p dyn Fn(Progress),
}

impl Problem<'_, '_> {
    fn params_at(&self, unit: &[f64]) -> PlantParams {
        let mut p = self.req.base;
        for (fit, u) in self.req.params.iter().zip(unit) {
            fit.param
                .set(&mut p, fit.min + u.clamp(0.0, 1.0) * (fit.max - fit.min));
        }
        p
    }

    fn residuals(&self, params: &PlantParams, runs: &[Recording]) -> Vec<f64> {
        let mut out = Vec::new();
        for run in runs {
            self.replays.set(self.replays.get() + 1);
            residuals_of(params, run, self.req.stride, &mut out);
        }
        out
    }
}

/// Appends the scaled residuals of one run: angle, pressure A, pressure B
/// per counted sample (a replay the parameters make impossible gives
/// large residuals instead of an error).
fn residuals_of(params: &PlantParams, run: &Recording, stride: usize, out: &mut Vec<f64>) {
    let stride = stride.max(1);
    match replay_open_loop(params, &run.samples, run.control_period_us) {
        Ok(trace) => {
            for (k, s) in run.samples.iter().enumerate().step_by(stride) {
                out.push((trace.angle_deg[k] - s.angle_deg()) / ANGLE_SCALE_DEG);
                out.push(
                    (trace.pressure_a_kpa[k] - f64::from(s.pressure_a_kpa)) / PRESSURE_SCALE_KPA,
                );
                out.push(
                    (trace.pressure_b_kpa[k] - f64::from(s.pressure_b_kpa)) / PRESSURE_SCALE_KPA,
                );
            }
        }
        Err(_) => out.extend(std::iter::repeat_n(
            1.0e3,
            3 * run.samples.len().div_ceil(stride),
        )),
    }
}

fn figures(residuals: &[f64]) -> ResidualFigures {
    let n = (residuals.len() / 3) as u64;
    let (mut a, mut p, mut cost) = (0.0, 0.0, 0.0);
    for chunk in residuals.chunks_exact(3) {
        a += (chunk[0] * ANGLE_SCALE_DEG).powi(2);
        p += (chunk[1] * PRESSURE_SCALE_KPA).powi(2) + (chunk[2] * PRESSURE_SCALE_KPA).powi(2);
    }
    for r in residuals {
        cost += r * r;
    }
    let nf = n.max(1) as f64;
    ResidualFigures {
        angle_rmse_deg: (a / nf).sqrt(),
        pressure_rmse_kpa: (p / (2.0 * nf)).sqrt(),
        cost,
        samples: n,
    }
}

impl CostFunction for Problem<'_, '_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, unit: &Self::Param) -> Result<f64, argmin::core::Error> {
        let params = self.params_at(unit);
        let cost: f64 = self
            .residuals(&params, self.req.runs)
            .iter()
            .map(|r| r * r)
            .sum();
        // Outside [0, 1]: the cost at the nearest bound plus a penalty that
        // grows with the distance, so the simplex comes back.
        let outside: f64 = unit.iter().map(|u| (u - u.clamp(0.0, 1.0)).powi(2)).sum();
        let total = cost * (1.0 + 100.0 * outside) + 1.0e3 * outside;
        let n = self.evaluations.get() + 1;
        self.evaluations.set(n);
        if total < self.best.get() {
            self.best.set(total);
        }
        (self.progress)(Progress {
            evaluations: n,
            budget: self.budget,
            best_cost: self.best.get(),
        });
        Ok(total)
    }
}

fn simplex(center: &[f64], size: f64) -> Vec<Vec<f64>> {
    let mut out = vec![center.to_vec()];
    for i in 0..center.len() {
        let mut v = center.to_vec();
        // Step inwards from a bound.
        v[i] = if center[i] + size <= 1.0 {
            center[i] + size
        } else {
            center[i] - size
        };
        out.push(v);
    }
    out
}

fn nelder_mead<'a, 'p>(
    problem: Problem<'a, 'p>,
    start: Vec<Vec<f64>>,
    max_iters: u64,
) -> Result<(Vec<f64>, u64, Problem<'a, 'p>), CalibrationError> {
    let solver = NelderMead::new(start)
        .with_sd_tolerance(1.0e-7)
        .map_err(|e| CalibrationError::Optimiser(e.to_string()))?;
    let result = Executor::new(problem, solver)
        .configure(|state| state.max_iters(max_iters))
        .run()
        .map_err(|e| CalibrationError::Optimiser(e.to_string()))?;
    let iterations = result.state().get_iter();
    let best = result
        .state()
        .get_best_param()
        .cloned()
        .ok_or_else(|| CalibrationError::Optimiser("no best point".to_owned()))?;
    let problem = result
        .problem
        .problem
        .ok_or_else(|| CalibrationError::Optimiser("the problem was not returned".to_owned()))?;
    Ok((best, iterations, problem))
}

/// Fits `req.params` to `req.runs`; `progress` is called after every cost
/// evaluation.
pub fn calibrate(
    req: &CalibrationRequest<'_>,
    progress: &dyn Fn(Progress),
) -> Result<CalibrationReport, CalibrationError> {
    if req.params.is_empty() {
        return Err(CalibrationError::NoParams);
    }
    for (i, p) in req.params.iter().enumerate() {
        if req.params[..i].iter().any(|q| q.param.key == p.param.key) {
            return Err(CalibrationError::DuplicateParam(p.param.key.to_owned()));
        }
    }
    if req.runs.is_empty() {
        return Err(CalibrationError::NoRuns);
    }
    for run in req.runs.iter().chain(req.held_out) {
        if run.samples.is_empty() {
            return Err(CalibrationError::NoSamples(run.name.clone()));
        }
    }
    req.base.validate()?;
    let n = req.params.len();
    let start: Vec<f64> = req
        .params
        .iter()
        .map(|f| ((f.param.get(&req.base) - f.min) / (f.max - f.min)).clamp(0.0, 1.0))
        .collect();
    let budget = (req.max_iters + 40 * n as u64) * (n as u64 + 2);
    let problem = Problem {
        req,
        replays: Cell::new(0),
        evaluations: Cell::new(0),
        best: Cell::new(f64::INFINITY),
        budget,
        progress,
    };
    let before_residuals = problem.residuals(&req.base, req.runs);
    let (first, iters_1, problem) = nelder_mead(problem, simplex(&start, 0.15), req.max_iters)?;
    let (best, iters_2, problem) = nelder_mead(problem, simplex(&first, 0.02), 40 * n as u64)?;
    let best: Vec<f64> = best.iter().map(|u| u.clamp(0.0, 1.0)).collect();
    let fitted = problem.params_at(&best);
    let after_residuals = problem.residuals(&fitted, req.runs);

    // Residual Jacobian at the optimum, in physical units (central differences).
    let m = after_residuals.len();
    let mut jacobian = DMatrix::<f64>::zeros(m, n);
    for (col, fit) in req.params.iter().enumerate() {
        let value = fit.param.get(&fitted);
        let h = 1.0e-3 * (fit.max - fit.min);
        let (lo, hi) = ((value - h).max(fit.min), (value + h).min(fit.max));
        let mut p_lo = fitted;
        fit.param.set(&mut p_lo, lo);
        let mut p_hi = fitted;
        fit.param.set(&mut p_hi, hi);
        let r_lo = problem.residuals(&p_lo, req.runs);
        let r_hi = problem.residuals(&p_hi, req.runs);
        for row in 0..m {
            jacobian[(row, col)] = (r_hi[row] - r_lo[row]) / (hi - lo);
        }
    }
    let dof = (m.saturating_sub(n)).max(1) as f64;
    let s2 = after_residuals.iter().map(|r| r * r).sum::<f64>() / dof;
    let jtj = jacobian.transpose() * &jacobian;
    let scale = jtj.diagonal().max().max(f64::MIN_POSITIVE);
    let covariance = jtj
        .clone()
        .pseudo_inverse(1.0e-10 * scale)
        .map_err(|e| CalibrationError::Optimiser(e.to_string()))?
        * s2;
    let mut identifiable = vec![true; n];
    let mut correlations = Vec::new();
    for i in 0..n {
        if jtj[(i, i)] <= 1.0e-12 * scale {
            identifiable[i] = false;
        }
        for j in 0..i {
            let denom = (covariance[(i, i)] * covariance[(j, j)]).sqrt();
            // Collinear columns (the pseudo-inverse's null space) count as fully correlated.
            let r = if denom > 0.0 {
                covariance[(i, j)] / denom
            } else {
                1.0
            };
            if r.abs() > CORRELATION_LIMIT {
                identifiable[i] = false;
                identifiable[j] = false;
                correlations.push(Correlation {
                    a: req.params[j].param.key,
                    b: req.params[i].param.key,
                    r,
                });
            }
        }
    }
    let params: Vec<FittedParam> = req
        .params
        .iter()
        .enumerate()
        .map(|(i, fit)| FittedParam {
            key: fit.param.key,
            unit: fit.param.unit,
            initial: fit.param.get(&req.base),
            value: fit.param.get(&fitted),
            std_error: (jtj[(i, i)] > 1.0e-12 * scale).then(|| covariance[(i, i)].max(0.0).sqrt()),
            bounds: [fit.min, fit.max],
            identifiable: identifiable[i],
        })
        .collect();
    let (held_out_before, held_out_after) = if req.held_out.is_empty() {
        (None, None)
    } else {
        (
            Some(figures(&problem.residuals(&req.base, req.held_out))),
            Some(figures(&problem.residuals(&fitted, req.held_out))),
        )
    };
    Ok(CalibrationReport {
        not_identifiable: params
            .iter()
            .filter(|p| !p.identifiable)
            .map(|p| p.key)
            .collect(),
        params,
        correlations,
        before: figures(&before_residuals),
        after: figures(&after_residuals),
        held_out_before,
        held_out_after,
        replays: problem.replays.get(),
        iterations: iters_1 + iters_2,
    })
}
