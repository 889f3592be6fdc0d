//! `ankle-daemon run`: submit a run to a daemon, follow it with a progress
//! bar, print its summary; the exit code says whether it passed.

use std::process::ExitCode;
use std::time::Duration;

use ankle_profile::TrajectorySpec;
use indicatif::{ProgressBar, ProgressStyle};

use crate::api_client::{ApiClient, ClientError};
use crate::cli::RunArgs;
use crate::record::{Controller, Run, RunRequest, TrajectoryRequest, Verdict};

/// The request the client sends for `args`.
pub fn request_of(args: &RunArgs) -> anyhow::Result<RunRequest> {
    let spec = TrajectorySpec::parse(&args.trajectory)?;
    let duration_s = args.duration;
    let trajectory = match spec {
        TrajectorySpec::Sine {
            amplitude_deg,
            omega_rad_s,
            offset_deg,
        } => TrajectoryRequest::Sine {
            amplitude_deg,
            omega_rad_s,
            offset_deg,
            duration_s,
        },
        TrajectorySpec::Step {
            from_deg,
            to_deg,
            at_s,
        } => TrajectoryRequest::Step {
            from_deg,
            to_deg,
            at_s,
            duration_s,
        },
        TrajectorySpec::Ramp {
            from_deg,
            to_deg,
            rate_deg_s,
        } => TrajectoryRequest::Ramp {
            from_deg,
            to_deg,
            rate_deg_s,
            duration_s,
        },
        TrajectorySpec::Chirp {
            amplitude_deg,
            f0_hz,
            f1_hz,
        } => TrajectoryRequest::Chirp {
            amplitude_deg,
            f0_hz,
            f1_hz,
            duration_s,
        },
    };
    Ok(RunRequest {
        profile: args.profile.clone(),
        trajectory,
        load_kg: args.load_kg,
        seed: args.seed,
        gains: args
            .gains
            .as_deref()
            .map(str::parse::<ankle_profile::GainSet>)
            .transpose()?,
        controller: args
            .controller
            .as_deref()
            .map(|name| ankle_profile::parse_controller(name).map(Controller::of))
            .transpose()?,
        limits: Default::default(),
        faults: Vec::new(),
        bench: None,
        submitted_by: None,
    })
}

/// Run the client; exit code 0 = submitted (or passed with `--wait`),
/// 1 = the run did not pass, 2 = the daemon refused the request.
pub async fn run(args: RunArgs) -> anyhow::Result<ExitCode> {
    let request = request_of(&args)?;
    let api = ApiClient::new(&args.url, args.token.as_deref())?;
    let run: Run = match api.post("/runs", &request).await {
        Ok(run) => run,
        Err(ClientError::Refused {
            status, message, ..
        }) => {
            eprintln!("refused ({status}): {message}");
            return Ok(ExitCode::from(2));
        }
        Err(e) => return Err(e.into()),
    };
    println!(
        "run {} queued: {}",
        run.id,
        api.url(&format!("/runs/{}", run.id))
    );
    if !args.wait {
        return Ok(ExitCode::SUCCESS);
    }
    let run = follow(&api, run.id, request.trajectory.duration_s()).await?;
    print_summary(&run);
    Ok(if run.verdict == Some(Verdict::Pass) {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

async fn follow(api: &ApiClient, id: i64, duration_s: f64) -> anyhow::Result<Run> {
    let bar = ProgressBar::new((duration_s * 1000.0).round().max(1.0) as u64);
    bar.set_style(
        ProgressStyle::with_template("{spinner} [{bar:40}] {pos}/{len} ms bench time  {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    let run = api
        .follow(
            &format!("/runs/{id}"),
            Duration::from_millis(200),
            |run: &Run| {
                if let Some(p) = run.progress {
                    bar.set_position((p.elapsed_s * 1000.0) as u64);
                    bar.set_message(format!("{} samples", p.samples));
                } else {
                    bar.set_message(run.state.as_str());
                }
            },
            |run| run.state.is_finished(),
        )
        .await?;
    bar.finish_and_clear();
    Ok(run)
}

fn fmt_opt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "-".into(), |v| format!("{v:.digits$}"))
}

/// Print the end-of-run summary.
pub fn print_summary(run: &Run) {
    let verdict = run.verdict.map_or("-", Verdict::as_str);
    println!("run {}: {} — verdict {verdict}", run.id, run.state.as_str());
    if let Some(reason) = &run.reason {
        println!("  reason: {reason}");
    }
    if let Some(m) = &run.metrics {
        let a = &m.analysis;
        println!(
            "  samples {}  rmse {}°  error [{}, {}]°  stall {:.3} s",
            a.samples,
            fmt_opt(a.rmse_deg, 4),
            fmt_opt(a.err_min_deg, 3),
            fmt_opt(a.err_max_deg, 3),
            a.stall_time_s
        );
        println!(
            "  missing samples {}  corrupted frames {}  dropped frames {}",
            a.sequence.missing_samples, m.corrupted_frames, m.dropped_frames
        );
    }
    for meas in run
        .measurements
        .iter()
        .filter(|m| m.min.is_some() || m.max.is_some())
    {
        println!(
            "  {:<18} {:>12}  [{} .. {}]  {}",
            meas.name,
            fmt_opt(meas.value, 4),
            fmt_opt(meas.min, 4),
            fmt_opt(meas.max, 4),
            meas.outcome.as_str()
        );
    }
}
