//! The comparisons with the paper (docs/model.md §4) and the tolerances
//! they are judged with (§4.4).

use ankle_protocol::ControllerKind;
use serde::Serialize;

use super::cases::{ROBUSTNESS_PROFILE, Section, section_name};
use super::run::CaseResult;

/// Stall intervals match the paper when both ends lie within this, s
/// (the paper's times are read off its figures; docs/model.md §4.4).
pub const STALL_TOLERANCE_S: f64 = 0.3;
/// Table 3's N = 2, 20 sin t RMSE must be matched within this fraction.
pub const RMSE_TOLERANCE: f64 = 0.30;
/// The model-based law's targets (docs/model.md §4.3), Multi-PMA N = 4: RMSE at
/// 20 sin t and 20 sin 2t, degrees (half the paper's Table 3).
pub const MODEL_TARGET_RMSE_DEG: [(f64, f64); 2] = [(1.0, 0.6), (2.0, 1.0)];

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

fn find<'a>(
    cases: &'a [CaseResult],
    section: Section,
    profile: &str,
    omega: f64,
) -> Option<&'a CaseResult> {
    find_run(
        cases,
        section,
        profile,
        omega,
        ControllerKind::Paper,
        "nominal",
    )
}

/// The run of `controller` in `variant` of a case.
pub fn find_run<'a>(
    cases: &'a [CaseResult],
    section: Section,
    profile: &str,
    omega: f64,
    controller: ControllerKind,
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

pub(super) fn fmt_intervals(intervals: &[[f64; 2]]) -> String {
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
        .filter(|c| c.controller == ControllerKind::Paper && c.section != Section::Robustness)
    {
        case_checks(c, &mut checks);
    }
    ranking_checks(cases, &mut checks);
    controller_checks(cases, &mut checks);
    checks
}

/// The paper's controller's run of the same case and variant as `model`.
pub(super) fn paper_twin<'a>(
    cases: &'a [CaseResult],
    model: &CaseResult,
) -> Option<&'a CaseResult> {
    find_run(
        cases,
        model.section,
        &model.profile,
        model.omega_rad_s,
        ControllerKind::Paper,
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
        .filter(|c| c.controller == ControllerKind::ModelBased)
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
