//! The report as text (the `--json` form is the report's `Serialize`).

use ankle_profile::controller_name;
use ankle_protocol::ControllerKind;

use super::ReproduceReport;
use super::cases::{Section, section_name};
use super::checks::{fmt_intervals, paper_twin};
use super::run::{CaseResult, RECRUITMENT_SUMMARY_MIN_S};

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
        .filter(|c| c.controller == ControllerKind::Paper && c.section != Section::Robustness)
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
        .filter(|c| c.controller == ControllerKind::ModelBased)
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
            controller_name(c.controller),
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
