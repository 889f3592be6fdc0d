//! `ankle-daemon suite FILE`: submit a suite file to a daemon of the lab
//! (`POST /api/v1/suites`), with `--wait` follow it (`GET
//! /api/v1/suites/{id}`) and print its table of results.
//!
//! Exit codes: 0 the suite was submitted (without `--wait`) or passed, 1 it
//! failed, 2 a usage, file or I/O error, or the daemon refused the suite.

use std::process::ExitCode;
use std::time::{Duration, Instant};

use anyhow::Context;

use crate::api::suites::{SuiteCreated, SuiteVerdict, SuiteView};
use crate::api_client::ApiClient;
use crate::cli::SuiteArgs;
use crate::record::{RunState, Verdict};
use crate::suite_file;

/// Run the client (see the module docs for the exit codes).
pub async fn run(args: SuiteArgs) -> ExitCode {
    match submit_and_follow(&args).await {
        Ok(code) => code,
        Err(e) => {
            eprintln!("ankle-daemon suite: {e:#}");
            ExitCode::from(2)
        }
    }
}

async fn submit_and_follow(args: &SuiteArgs) -> anyhow::Result<ExitCode> {
    let suite = suite_file::load(&args.file)?;
    let api = ApiClient::new(&args.url, args.token.as_deref())?;
    let started = Instant::now();
    let created: SuiteCreated = api
        .post("/suites", &suite)
        .await
        .context("the daemon did not take the suite")?;
    println!(
        "suite {} {:?} submitted: {} runs ({})",
        created.id,
        created.name,
        created.runs.len(),
        api.url(&format!("/suites/{}", created.id))
    );
    if !args.wait {
        return Ok(ExitCode::SUCCESS);
    }
    let status = follow(&api, created.id).await?;
    print!("{}", render_table(&status, started.elapsed()));
    Ok(if status.verdict == SuiteVerdict::Passed {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

async fn follow(api: &ApiClient, id: i64) -> anyhow::Result<SuiteView> {
    let bar = indicatif::ProgressBar::new(0);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{spinner} [{bar:40}] {pos}/{len} runs  {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    let status = api
        .follow(
            &format!("/suites/{id}"),
            Duration::from_millis(300),
            |status: &SuiteView| {
                let c = &status.counts;
                bar.set_length(c.total);
                bar.set_position(c.passed + c.failed + c.aborted);
                bar.set_message(format!(
                    "{} running, {} queued, {} failed, {} requeued",
                    c.running, c.queued, c.failed, c.requeued
                ));
            },
            SuiteView::is_finished,
        )
        .await?;
    bar.finish_and_clear();
    Ok(status)
}

/// The results table of a finished (or running) suite.
pub fn render_table(status: &SuiteView, wall: Duration) -> String {
    let header = [
        "RUN", "ID", "BENCH", "ATTEMPT", "STATE", "VERDICT", "RMSE_DEG", "REASON",
    ];
    let rows: Vec<[String; 8]> = status
        .runs
        .iter()
        .map(|r| {
            [
                r.name.clone(),
                r.run_id.to_string(),
                r.bench_id.clone().unwrap_or_else(|| "-".into()),
                r.attempt.to_string(),
                r.state.map_or("deleted", RunState::as_str).to_owned(),
                r.verdict.map_or("-", Verdict::as_str).to_owned(),
                r.rmse_deg.map_or_else(|| "-".into(), |v| format!("{v:.4}")),
                r.reason.clone().unwrap_or_else(|| "-".into()),
            ]
        })
        .collect();
    let mut width = header.map(str::len);
    for row in &rows {
        for (w, cell) in width.iter_mut().zip(row) {
            *w = (*w).max(cell.chars().count());
        }
    }
    let line = |cells: &[String]| {
        let mut s = String::new();
        for (i, (cell, w)) in cells.iter().zip(width).enumerate() {
            if i + 1 == cells.len() {
                s.push_str(cell);
            } else {
                s.push_str(&format!("{cell:<w$}  "));
            }
        }
        s.trim_end().to_owned() + "\n"
    };
    let mut out = line(&header.map(str::to_owned));
    for row in &rows {
        out.push_str(&line(row));
    }
    let c = &status.counts;
    out.push_str(&format!(
        "suite {} {:?}: {} — {} runs: {} passed, {} failed, {} aborted, {} interrupted \
         ({} requeued), {} queued, {} running; {:.1} s\n",
        status.id,
        status.name,
        status.verdict.as_str(),
        c.total,
        c.passed,
        c.failed,
        c.aborted,
        c.interrupted,
        c.requeued,
        c.queued,
        c.running,
        wall.as_secs_f64()
    ));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_has_a_row_per_run_and_a_verdict_line() {
        let status: SuiteView = serde_json::from_value(serde_json::json!({
            "id": 7, "name": "paper", "on_interrupt": "requeue", "state": "finished",
            "verdict": "failed",
            "counts": {"total": 2, "queued": 0, "running": 0, "passed": 1, "failed": 1,
                       "aborted": 0, "interrupted": 1, "requeued": 1},
            "runs": [
                {"name": "case-1", "run_id": 12, "bench_id": "rig-1", "state": "completed",
                 "verdict": "pass", "reason": null, "rmse_deg": 1.23456, "attempt": 1},
                {"name": "case-2-long-name", "run_id": 15, "bench_id": null, "state": "failed",
                 "verdict": "fail", "reason": "limit: rmse_deg 3.1 > 2.6", "rmse_deg": null,
                 "attempt": 2}
            ]
        }))
        .expect("status");
        let table = render_table(&status, Duration::from_millis(12_340));
        let lines: Vec<&str> = table.lines().collect();
        assert_eq!(lines.len(), 4, "{table}");
        assert!(lines[0].starts_with("RUN"), "{table}");
        assert!(lines[1].starts_with("case-1 "), "{table}");
        assert!(
            lines[1].contains("rig-1") && lines[1].contains("1.2346"),
            "{table}"
        );
        assert!(lines[2].contains("limit: rmse_deg 3.1 > 2.6"), "{table}");
        // Columns line up: BENCH starts at the same offset in every row.
        let col = lines[0].find("BENCH").expect("BENCH");
        assert_eq!(&lines[1][col..col + 5], "rig-1");
        assert_eq!(&lines[2][col..col + 1], "-");
        assert!(
            lines[3].contains("failed — 2 runs: 1 passed, 1 failed"),
            "{table}"
        );
        assert!(lines[3].ends_with("12.3 s"), "{table}");
    }
}
