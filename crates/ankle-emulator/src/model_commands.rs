//! The binary's model commands: `twin` (a recorded run held against its
//! model) and `calibrate` (plant parameters fitted to recorded runs).

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use serde::Deserialize;

use ankle_emulator::PlantFile;
use ankle_emulator::offline::calibrate::{
    CalibrationReport, CalibrationRequest, FitParam, Recording, calibrate, parse_fit_param,
};
use ankle_emulator::offline::run_file::RunFile;
use ankle_emulator::offline::twin::twin;
use ankle_emulator::offline::{SimulateRequest, plant_params};
use ankle_model::{CALIBRATABLE, PlantParams};
use ankle_profile::{BenchProfile, GainSet, TrajectorySpec, parse_controller};
use ankle_protocol::ControllerKind;

/// A run's replay inputs: the `# run:` line of its samples file, each field
/// overridable on the command line.
#[derive(Debug, Default, Deserialize)]
#[serde(default)]
struct RunInputs {
    profile: Option<String>,
    /// A spec string, or the run request's object (`{"kind": "sine", …}`).
    trajectory: Option<serde_json::Value>,
    duration_s: Option<f64>,
    seed: Option<u64>,
    controller: Option<String>,
    gains: Option<String>,
    load_kg: Option<f64>,
    told_load_kg: Option<f64>,
}

/// The spec string of a `# run:` line's trajectory: a spec string as it is,
/// or the run request's object (`{"kind": "sine", "amplitude_deg": …}`).
fn trajectory_of(v: &serde_json::Value) -> Option<String> {
    if let Some(s) = v.as_str() {
        return Some(s.to_owned());
    }
    let f = |k: &str| v.get(k).and_then(serde_json::Value::as_f64);
    let spec = match v.get("kind")?.as_str()? {
        "sine" => TrajectorySpec::Sine {
            amplitude_deg: f("amplitude_deg")?,
            omega_rad_s: f("omega_rad_s")?,
            offset_deg: f("offset_deg").unwrap_or(0.0),
        },
        "step" => TrajectorySpec::Step {
            from_deg: f("from_deg")?,
            to_deg: f("to_deg")?,
            at_s: f("at_s")?,
        },
        "ramp" => TrajectorySpec::Ramp {
            from_deg: f("from_deg")?,
            to_deg: f("to_deg")?,
            rate_deg_s: f("rate_deg_s")?,
        },
        "chirp" => TrajectorySpec::Chirp {
            amplitude_deg: f("amplitude_deg")?,
            f0_hz: f("f0_hz")?,
            f1_hz: f("f1_hz")?,
        },
        _ => return None,
    };
    Some(spec.to_string())
}

/// Options of `twin`.
#[derive(Debug, Args)]
pub struct TwinArgs {
    /// The run's samples CSV (`GET /runs/{id}/samples`).
    #[arg(long)]
    samples: PathBuf,
    /// The model's plant over the profile (a calibration, `calibrate --out`).
    #[arg(long, value_name = "FILE.toml")]
    plant: Option<PathBuf>,
    /// Bench profile (default: the run's, from --profiles-dir).
    #[arg(long)]
    profile: Option<PathBuf>,
    /// Where the run's profile is found by name.
    #[arg(long, default_value = "bench-configs")]
    profiles_dir: PathBuf,
    /// Trajectory (default: the run's).
    #[arg(long)]
    trajectory: Option<String>,
    /// Run length, s (default: the run's).
    #[arg(long)]
    duration: Option<f64>,
    /// Seed (default: the run's, else 1).
    #[arg(long)]
    seed: Option<u64>,
    /// Control law (default: the run's, else the profile's).
    #[arg(long)]
    controller: Option<String>,
    /// Gain set (default: the run's, else the profile's).
    #[arg(long)]
    gains: Option<String>,
    /// Load mass of the run, kg (default: the run's, else the profile's).
    #[arg(long)]
    load_kg: Option<f64>,
    /// Load the controller was told, kg (default: the run's, else the load).
    #[arg(long)]
    told_load_kg: Option<f64>,
    /// Write the matched samples (bench beside twin) here as CSV.
    #[arg(long)]
    csv: Option<PathBuf>,
}

fn load_profile(explicit: Option<&Path>, dir: &Path, name: Option<&str>) -> Result<BenchProfile> {
    let path = match (explicit, name) {
        (Some(p), _) => p.to_owned(),
        (None, Some(name)) => {
            if name.is_empty() || name.contains(['/', '\\']) || name.starts_with('.') {
                bail!("the run's profile name `{name}` is not a profile name");
            }
            dir.join(format!("{name}.toml"))
        }
        (None, None) => {
            bail!("the samples file names no profile (no `# run:` line): give --profile")
        }
    };
    BenchProfile::load(&path).with_context(|| format!("loading {}", path.display()))
}

/// The model's plant: the profile's, with the plant file over it.
fn model_plant(profile: &BenchProfile, plant: Option<&Path>) -> Result<(PlantParams, Option<f64>)> {
    match plant {
        None => Ok((plant_params(profile), None)),
        Some(path) => {
            let file = PlantFile::load(path)?;
            let merged = file.apply(profile)?;
            let load = file
                .sets("ankle.load_mass_kg")
                .then_some(merged.ankle.load_mass_kg);
            Ok((plant_params(&merged), load))
        }
    }
}

pub fn run_twin(args: &TwinArgs) -> Result<()> {
    let run = RunFile::load(&args.samples)?;
    if run.samples.is_empty() {
        bail!("{}: the run has no samples", args.samples.display());
    }
    let inputs: RunInputs = match &run.run {
        Some(v) => serde_json::from_value(v.clone()).context("the `# run:` line")?,
        None => RunInputs::default(),
    };
    let profile = load_profile(
        args.profile.as_deref(),
        &args.profiles_dir,
        inputs.profile.as_deref(),
    )?;
    let trajectory = args
        .trajectory
        .clone()
        .or(inputs.trajectory.as_ref().and_then(trajectory_of))
        .context("no trajectory: the samples file has none, give --trajectory")?;
    let duration_s = args
        .duration
        .or(inputs.duration_s)
        .context("no duration: the samples file has none, give --duration")?;
    let gains = match args.gains.clone().or(inputs.gains) {
        Some(g) => g
            .parse::<GainSet>()
            .map_err(|e| anyhow::anyhow!("gains: {e}"))?,
        None => profile.default_gain_set(),
    };
    let controller: Option<ControllerKind> = match args.controller.clone().or(inputs.controller) {
        Some(c) => Some(parse_controller(&c).map_err(|e| anyhow::anyhow!("controller: {e}"))?),
        None => None,
    };
    let (plant, calibrated_load) = model_plant(&profile, args.plant.as_deref())?;
    let run_load = args.load_kg.or(inputs.load_kg);
    let told = args.told_load_kg.or(inputs.told_load_kg).or(run_load);
    let trajectory = TrajectorySpec::parse(&trajectory)?;
    let mut req = SimulateRequest::new(
        &profile,
        trajectory,
        duration_s,
        gains,
        args.seed.or(inputs.seed).unwrap_or(1),
    );
    req.controller = controller;
    // A calibrated load is the model's plant; the controller is told what
    // the run told it.
    req.load_kg = calibrated_load.or(run_load);
    req.told_load_kg = told.or(Some(profile.ankle.load_mass_kg));
    req.plant = Some(plant);
    let outcome = twin(&req, &run.samples)?;
    if let Some(path) = &args.csv {
        // A `.zst` name: a zstd stream (the daemon keeps the twin so).
        let file = ankle_analysis::samples_file::FileWriter::create(path)
            .with_context(|| format!("creating {}", path.display()))?;
        let mut w = csv::Writer::from_writer(file);
        for row in &outcome.rows {
            w.serialize(row)?;
        }
        w.into_inner()
            .map_err(|e| anyhow::anyhow!("writing {}: {}", path.display(), e.error()))?
            .finish()
            .with_context(|| format!("writing {}", path.display()))?;
    }
    let stdout = std::io::stdout();
    let mut lock = stdout.lock();
    serde_json::to_writer_pretty(&mut lock, &outcome.comparison)?;
    writeln!(lock)?;
    Ok(())
}

/// Options of `calibrate`.
#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// Print every calibratable parameter (key, unit, default, bounds) and exit.
    #[arg(long)]
    list_params: bool,
    /// Bench profile of the runs (the defaults of --list-params).
    #[arg(long)]
    profile: Option<PathBuf>,
    /// A recorded run's samples CSV (repeatable; all of the profile).
    #[arg(long = "samples", value_name = "RUN.csv")]
    samples: Vec<PathBuf>,
    /// A run to report the RMSE on, not fitted (repeatable).
    #[arg(long = "held-out", value_name = "RUN.csv")]
    held_out: Vec<PathBuf>,
    /// Parameters to fit, comma separated: KEY or KEY=MIN:MAX.
    #[arg(long, value_delimiter = ',')]
    params: Vec<String>,
    /// The plant before calibration over the profile (an earlier calibration).
    #[arg(long, value_name = "FILE.toml")]
    plant: Option<PathBuf>,
    /// Write the fitted values here as a plant file (`--emulate-plant` format).
    #[arg(long, value_name = "FILE.toml")]
    out: Option<PathBuf>,
    /// Every N-th sample enters the residuals.
    #[arg(long, default_value_t = 5)]
    stride: usize,
    /// Most Nelder–Mead iterations of the first search.
    #[arg(long, default_value_t = 300)]
    max_iters: u64,
    /// Print the report as JSON (default: a table).
    #[arg(long)]
    json: bool,
    /// No progress bar.
    #[arg(long)]
    no_progress: bool,
    /// Progress as JSON lines on stderr instead of the bar (for a caller
    /// that is a program, e.g. the daemon's calibration job).
    #[arg(long)]
    progress_json: bool,
}

fn default_profile_path() -> PathBuf {
    let local = Path::new("bench-configs/multi-pma-4.toml");
    if local.is_file() {
        return local.to_owned();
    }
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../bench-configs/multi-pma-4.toml")
}

fn list_params(profile: &BenchProfile) -> String {
    let params = plant_params(profile);
    let mut out = format!(
        "{:<30} {:<10} {:>10} {:>10} {:>10}  meaning (defaults of profile {})\n",
        "key",
        "unit",
        "default",
        "min",
        "max",
        profile.name()
    );
    for p in &CALIBRATABLE {
        out.push_str(&format!(
            "{:<30} {:<10} {:>10} {:>10} {:>10}  {}\n",
            p.key,
            p.unit,
            p.get(&params),
            p.min,
            p.max,
            p.meaning
        ));
    }
    out
}

fn recording(path: &Path, profile: &BenchProfile) -> Result<Recording> {
    let run = RunFile::load(path)?;
    if run.samples.is_empty() {
        bail!("{}: the run has no samples", path.display());
    }
    if let Some(name) = run
        .run
        .as_ref()
        .and_then(|v| v.get("profile"))
        .and_then(|v| v.as_str())
        && name != profile.name()
    {
        bail!(
            "{}: a run of profile `{name}`, not `{}`",
            path.display(),
            profile.name()
        );
    }
    Ok(Recording {
        name: path.display().to_string(),
        samples: run.samples,
        control_period_us: profile.control.control_period_us,
    })
}

fn render_report(report: &CalibrationReport) -> String {
    let mut out = format!(
        "{:<30} {:>12} {:>12} {:>12}  {}\n",
        "parameter", "initial", "fitted", "± 1σ", "identifiable"
    );
    for p in &report.params {
        out.push_str(&format!(
            "{:<30} {:>12.6} {:>12.6} {:>12}  {}\n",
            p.key,
            p.initial,
            p.value,
            p.std_error
                .map_or_else(|| "—".to_owned(), |s| format!("{s:.3e}")),
            if p.identifiable { "yes" } else { "NO" }
        ));
    }
    for c in &report.correlations {
        out.push_str(&format!(
            "correlated: {} ~ {} (r = {:+.3}): not separable from these runs\n",
            c.a, c.b, c.r
        ));
    }
    let fig = |name: &str, f: &ankle_emulator::offline::calibrate::ResidualFigures| {
        format!(
            "{name:<18} angle RMSE {:.4}°, pressure RMSE {:.3} kPa, cost {:.4e}\n",
            f.angle_rmse_deg, f.pressure_rmse_kpa, f.cost
        )
    };
    out.push_str(&fig("before:", &report.before));
    out.push_str(&fig("after:", &report.after));
    if let (Some(b), Some(a)) = (&report.held_out_before, &report.held_out_after) {
        out.push_str(&fig("held out, before:", b));
        out.push_str(&fig("held out, after:", a));
    }
    out.push_str(&format!(
        "{} replays, {} Nelder–Mead iterations\n",
        report.replays, report.iterations
    ));
    out
}

pub fn run_calibrate(args: &CalibrateArgs) -> Result<()> {
    let profile_path = args.profile.clone().unwrap_or_else(default_profile_path);
    let profile = BenchProfile::load(&profile_path)
        .with_context(|| format!("loading {}", profile_path.display()))?;
    if args.list_params {
        if args.json {
            let params = plant_params(&profile);
            let list: Vec<_> = CALIBRATABLE
                .iter()
                .map(|p| {
                    serde_json::json!({
                        "key": p.key, "unit": p.unit, "default": p.get(&params),
                        "min": p.min, "max": p.max, "meaning": p.meaning,
                    })
                })
                .collect();
            println!("{}", serde_json::to_string_pretty(&list)?);
        } else {
            print!("{}", list_params(&profile));
        }
        return Ok(());
    }
    if args.profile.is_none() {
        bail!("--profile is required (the profile of the recorded runs)");
    }
    let params: Vec<FitParam> = args
        .params
        .iter()
        .map(|s| parse_fit_param(s))
        .collect::<Result<_, _>>()?;
    if args.samples.is_empty() {
        bail!("no run: give --samples RUN.csv (repeatable)");
    }
    let runs: Vec<Recording> = args
        .samples
        .iter()
        .map(|p| recording(p, &profile))
        .collect::<Result<_>>()?;
    let held_out: Vec<Recording> = args
        .held_out
        .iter()
        .map(|p| recording(p, &profile))
        .collect::<Result<_>>()?;
    let (base, _) = model_plant(&profile, args.plant.as_deref())?;
    let req = CalibrationRequest {
        base,
        runs: &runs,
        held_out: &held_out,
        params,
        stride: args.stride.max(1),
        max_iters: args.max_iters,
    };
    let bar = if args.no_progress || args.progress_json {
        indicatif::ProgressBar::hidden()
    } else {
        let bar = indicatif::ProgressBar::new(0);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} calibrating [{bar:40}] {pos}/{len} cost evaluations ({msg})",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar
    };
    let progress_json = args.progress_json;
    let report = calibrate(&req, &|p| {
        if progress_json && p.evaluations % 10 == 1 {
            eprintln!(
                "{}",
                serde_json::json!({
                    "evaluations": p.evaluations, "budget": p.budget, "best_cost": p.best_cost
                })
            );
        }
        bar.set_length(p.budget);
        bar.set_position(p.evaluations);
        bar.set_message(format!("best cost {:.4e}", p.best_cost));
    })?;
    bar.finish_and_clear();
    if let Some(path) = &args.out {
        let file = PlantFile::from_values(&path.display().to_string(), report.values())?;
        let mut text = format!(
            "# Plant calibrated by `ankle-emulator calibrate` for profile {} from {} run(s):\n\
             # angle RMSE {:.4}° → {:.4}°, pressure RMSE {:.3} → {:.3} kPa (open-loop replay).\n",
            profile.name(),
            runs.len(),
            report.before.angle_rmse_deg,
            report.after.angle_rmse_deg,
            report.before.pressure_rmse_kpa,
            report.after.pressure_rmse_kpa
        );
        if !report.not_identifiable.is_empty() {
            text.push_str(&format!(
                "# NOT identifiable from these runs: {}\n",
                report.not_identifiable.join(", ")
            ));
        }
        text.push_str(&file.to_toml_string());
        std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?;
    }
    let stdout = std::io::stdout();
    let mut lock = stdout.lock();
    if args.json {
        serde_json::to_writer_pretty(&mut lock, &report)?;
        writeln!(lock)?;
    } else {
        write!(lock, "{}", render_report(&report))?;
    }
    Ok(())
}

/// Options of `paper-fit`.
#[derive(Debug, Args)]
pub struct PaperFitArgs {
    /// Directory of the bench profiles.
    #[arg(long, default_value = "bench-configs")]
    profiles_dir: PathBuf,
    /// Parameters to fit, comma separated: KEY or KEY=MIN:MAX.
    #[arg(long, value_delimiter = ',', required = true)]
    params: Vec<String>,
    /// Most Nelder–Mead iterations of the first search.
    #[arg(long, default_value_t = 60)]
    max_iters: u64,
    /// Write the fitted values here as a plant file (`--emulate-plant` format).
    #[arg(long, value_name = "FILE.toml")]
    out: Option<PathBuf>,
    /// Print the report as JSON.
    #[arg(long)]
    json: bool,
}

/// `paper-fit`: docs/model.md §4.5.
pub fn run_paper_fit(args: &PaperFitArgs) -> Result<()> {
    use ankle_emulator::offline::paper_fit::{PaperFitRequest, fit_to_paper, render_side_by_side};
    let params = args
        .params
        .iter()
        .map(|p| parse_fit_param(p))
        .collect::<Result<Vec<_>, _>>()?;
    let req = PaperFitRequest {
        options: ankle_emulator::offline::ReproduceOptions::new(&args.profiles_dir),
        params,
        max_iters: args.max_iters,
    };
    let t0 = std::time::Instant::now();
    let report = fit_to_paper(&req)?;
    let wall_s = t0.elapsed().as_secs_f64();
    if let Some(path) = &args.out {
        let file = PlantFile::from_values(
            &path.display().to_string(),
            report.values.iter().map(|v| (v.key, v.value)),
        )?;
        let mut text = format!(
            "# The paper as a data set (docs/model.md §4.5): `ankle-emulator paper-fit --params {}`\n\
             # fitted these plant parameters to Table 3, Fig. 15 and the simulation stalls\n\
             # (cost {:.4} → {:.4}, {} evaluations of the seven cases). Goal met: {}.\n\
             # Use: `ankle-emulator reproduce --calibrated {}`.\n",
            args.params.join(","),
            report.cost_before,
            report.cost_after,
            report.evaluations,
            report.goal_after.met(),
            path.display()
        );
        text.push_str(&file.to_toml_string());
        std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?;
    }
    let stdout = std::io::stdout();
    let mut lock = stdout.lock();
    if args.json {
        serde_json::to_writer_pretty(&mut lock, &report)?;
        writeln!(lock)?;
    } else {
        for v in &report.values {
            writeln!(
                lock,
                "{:<30} {:>10.4} {} (from {})",
                v.key, v.value, v.unit, v.initial
            )?;
        }
        write!(
            lock,
            "{}",
            render_side_by_side(&report.before, &report.after)
        )?;
        writeln!(
            lock,
            "cost {:.4} → {:.4}; {} evaluations in {wall_s:.1} s; goal before {:?}, after {:?}",
            report.cost_before,
            report.cost_after,
            report.evaluations,
            report.goal_before,
            report.goal_after
        )?;
    }
    Ok(())
}
