//! `ankle-emulator`: the virtual MCU's command line.
//!
//! Offline commands: `simulate`, `reproduce`, `pma-curve`, `twin`,
//! `calibrate`, `paper-fit`; on a link: `serve`
//! (the virtual bench) and `plant` (the PIL bench); see `--help`.

mod model_commands;

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand};

use ankle_analysis::{RecruitmentSegment, RunMetrics, summarize_timeline};
use ankle_emulator::offline::paper_fit;
use ankle_emulator::offline::pma_curve::{contractions_mm, write_pma_curve};
use ankle_emulator::offline::records_out::RecordFiles;
use ankle_emulator::offline::reproduce::{RECRUITMENT_SUMMARY_MIN_S, render_text};
use ankle_emulator::offline::{
    PlantOverrides, ReproduceOptions, SampleCsv, SimulateRequest, plant_params, reproduce,
    simulate_with_truth,
};
use ankle_profile::{BenchProfile, GainSet, TrajectorySpec, parse_controller};
use ankle_protocol::ControllerKind;

#[derive(Debug, Parser)]
#[command(
    name = "ankle-emulator",
    version,
    about = "Virtual MCU of the ankle-hil bench"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// One closed-loop run (firmware core + plant); JSON summary on stdout.
    Simulate(SimulateArgs),
    /// The paper's cases beside the paper's published figures.
    Reproduce(ReproduceArgs),
    /// Force of one PMA against contraction (eq 13, Table 1) as CSV.
    PmaCurve(PmaCurveArgs),
    /// The virtual MCU on a pseudo-terminal, serial device or TCP (see `serve --help`).
    Serve(ankle_emulator::serve::ServeArgs),
    /// The processor-in-the-loop bench: the PIL firmware under QEMU, the plant here
    /// (see `plant --help`).
    Plant(ankle_emulator::plant_link::PlantArgs),
    /// A recorded run replayed closed loop on the model (its twin) and
    /// compared sample by sample; JSON on stdout.
    Twin(model_commands::TwinArgs),
    /// Fit plant parameters to recorded runs (open-loop replay, Nelder–Mead);
    /// `--list-params` lists the calibratable ones.
    Calibrate(model_commands::CalibrateArgs),
    /// Fit plant parameters the paper does not give to the paper's own
    /// figures (Table 3, Fig. 15, the simulation stalls); docs/model.md §4.5.
    PaperFit(model_commands::PaperFitArgs),
}

/// Plant effects not in the paper's equations, over the profile's values.
#[derive(Debug, Args)]
struct EffectArgs {
    /// Valve switching dead time, ms.
    #[arg(long)]
    valve_dead_time_ms: Option<f64>,
    /// Width of the PMA force hysteresis loop, N.
    #[arg(long)]
    pma_hysteresis_n: Option<f64>,
    /// Joint Coulomb friction, N m.
    #[arg(long)]
    friction_nm: Option<f64>,
    /// Standard deviation of the force transducer's noise, N.
    #[arg(long)]
    force_noise_std_n: Option<f64>,
}

impl EffectArgs {
    fn overrides(&self) -> PlantOverrides {
        PlantOverrides {
            valve_dead_time_ms: self.valve_dead_time_ms,
            pma_hysteresis_n: self.pma_hysteresis_n,
            friction_nm: self.friction_nm,
            force_noise_std_n: self.force_noise_std_n,
        }
    }
}

#[derive(Debug, Args)]
struct SimulateArgs {
    /// Bench profile (TOML), e.g. bench-configs/multi-pma-4.toml.
    #[arg(long)]
    profile: PathBuf,
    /// Trajectory: sine:AMPLITUDE_DEG:OMEGA_RAD_S[:OFFSET_DEG], step:FROM:TO:AT_S,
    /// ramp:FROM:TO:RATE_DEG_S, chirp:AMPLITUDE_DEG:F0_HZ:F1_HZ.
    #[arg(long)]
    trajectory: String,
    /// Run length, s.
    #[arg(long)]
    duration: f64,
    /// Load mass m2, kg (default: the profile's).
    #[arg(long)]
    load_kg: Option<f64>,
    /// Load mass the controller is told, kg (default: the run's `--load-kg`);
    /// e.g. `--load-kg 5 --told-load-kg 3` for a load the controller does not know.
    #[arg(long)]
    told_load_kg: Option<f64>,
    /// Control law: paper or model (default: the profile's `[control] controller`).
    #[arg(long, value_parser = controller_arg)]
    controller: Option<ControllerKind>,
    /// Gain set: experiment or simulation (default: the profile's).
    #[arg(long, value_parser = parse_gain_set)]
    gains: Option<GainSet>,
    /// Seed of the plant noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Write one CSV row per telemetry sample of the run here.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Write the samples as Parquet (the CSV's columns, typed) here.
    #[arg(long)]
    parquet: Option<PathBuf>,
    /// Write the run as MCAP (Foxglove, ROS 2 tools) here.
    #[arg(long)]
    mcap: Option<PathBuf>,
    #[command(flatten)]
    effects: EffectArgs,
}

#[derive(Debug, Args)]
struct ReproduceArgs {
    /// Print a JSON object instead of the table.
    #[arg(long)]
    json: bool,
    /// Directory of the bench profiles.
    #[arg(long, default_value = "bench-configs")]
    profiles_dir: PathBuf,
    /// Load mass m2, kg.
    #[arg(long, default_value_t = 3.0)]
    load_kg: f64,
    /// Seed of the plant noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Bench effects of the experiment-section cases (over the calibrated ones).
    #[command(flatten)]
    effects: EffectArgs,
    /// A calibrated plant (`paper-fit --out`, e.g.
    /// bench-configs/calibrated/paper.plant.toml): the paper's seven cases
    /// are also run on it and shown beside the uncalibrated ones.
    #[arg(long, value_name = "FILE.toml")]
    calibrated: Option<PathBuf>,
}

#[derive(Debug, Args)]
struct PmaCurveArgs {
    /// Bench profile (TOML) whose `[pma.force]` coefficients are used.
    #[arg(long)]
    profile: PathBuf,
    /// Pressures, MPa gauge, comma separated.
    #[arg(long, value_delimiter = ',', default_value = "0.1,0.2,0.3,0.4")]
    pressures: Vec<f64>,
    /// Contraction step, mm.
    #[arg(long, default_value_t = 1.0)]
    step_mm: f64,
    /// Largest contraction, mm.
    #[arg(long, default_value_t = 40.0)]
    max_mm: f64,
}

fn parse_gain_set(s: &str) -> Result<GainSet, String> {
    s.parse::<GainSet>().map_err(|e| e.to_string())
}

fn controller_arg(s: &str) -> Result<ControllerKind, String> {
    parse_controller(s).map_err(|e| e.to_string())
}

/// The JSON summary of `simulate`.
#[derive(Debug, serde::Serialize)]
struct SimulateSummary<'a> {
    profile: &'a str,
    trajectory: &'a str,
    duration_s: f64,
    #[serde(with = "ankle_profile::controller_serde")]
    controller: ControllerKind,
    load_kg: f64,
    told_load_kg: f64,
    gains: GainSet,
    seed: u64,
    effects: PlantOverrides,
    finish_reason: &'a str,
    mcu_reported_samples: u32,
    faults: &'a [String],
    /// The time line without chatter shorter than 0.15 s.
    recruitment_summary: Vec<RecruitmentSegment>,
    #[serde(flatten)]
    metrics: &'a RunMetrics,
}

fn run_simulate(args: &SimulateArgs) -> Result<()> {
    let profile = BenchProfile::load(&args.profile)?;
    let trajectory = TrajectorySpec::parse(&args.trajectory)?;
    let gains = args.gains.unwrap_or_else(|| profile.default_gain_set());
    let mut req = SimulateRequest::new(&profile, trajectory, args.duration, gains, args.seed);
    req.load_kg = args.load_kg;
    req.told_load_kg = args.told_load_kg;
    req.controller = args.controller;
    req.overrides = args.effects.overrides();
    let mut csv = match &args.csv {
        Some(path) => {
            let file =
                File::create(path).with_context(|| format!("creating {}", path.display()))?;
            Some(SampleCsv::new(
                BufWriter::new(file),
                Some(&req.run_inputs()),
            )?)
        }
        None => None,
    };
    let inputs = std::collections::BTreeMap::from([
        ("profile".to_owned(), profile.name().to_owned()),
        ("trajectory".to_owned(), args.trajectory.clone()),
        ("duration_s".to_owned(), args.duration.to_string()),
        ("seed".to_owned(), args.seed.to_string()),
    ]);
    let mut records = RecordFiles::create(args.parquet.as_deref(), args.mcap.as_deref(), &inputs)
        .context("creating the Parquet / MCAP files")?;
    let mut csv_error = None;
    let outcome = simulate_with_truth(&req, |t, truth| {
        records.push(t, truth);
        if let Some(w) = csv.as_mut()
            && csv_error.is_none()
            && let Err(e) = w.write_with_truth(t, Some(truth))
        {
            csv_error = Some(e);
        }
    })?;
    if let Some(e) = csv_error {
        return Err(e).context("writing the CSV");
    }
    if let Some(w) = csv {
        w.finish()?.flush()?;
    }
    records
        .finish(&outcome.faults, &outcome.finish_reason)
        .context("writing the Parquet / MCAP files")?;
    let summary = SimulateSummary {
        profile: profile.name(),
        trajectory: &args.trajectory,
        duration_s: args.duration,
        controller: req.controller(),
        load_kg: req.load_kg(),
        told_load_kg: req.told_load_kg(),
        gains,
        seed: args.seed,
        effects: req.overrides,
        finish_reason: &outcome.finish_reason,
        mcu_reported_samples: outcome.mcu_reported_samples,
        faults: &outcome.faults,
        recruitment_summary: summarize_timeline(
            &outcome.metrics.recruitment_timeline,
            RECRUITMENT_SUMMARY_MIN_S,
        ),
        metrics: &outcome.metrics,
    };
    let stdout = std::io::stdout();
    let mut lock = stdout.lock();
    serde_json::to_writer_pretty(&mut lock, &summary)?;
    writeln!(lock)?;
    Ok(())
}

fn run_reproduce(args: &ReproduceArgs) -> Result<()> {
    let mut options = ReproduceOptions::new(&args.profiles_dir);
    options.load_kg = args.load_kg;
    options.seed = args.seed;
    let o = args.effects.overrides();
    let e = &mut options.experiment_effects;
    e.valve_dead_time_ms = o.valve_dead_time_ms.or(e.valve_dead_time_ms);
    e.pma_hysteresis_n = o.pma_hysteresis_n.or(e.pma_hysteresis_n);
    e.friction_nm = o.friction_nm.or(e.friction_nm);
    e.force_noise_std_n = o.force_noise_std_n.or(e.force_noise_std_n);
    let report = reproduce(&options)?;
    let calibrated = match &args.calibrated {
        None => None,
        Some(path) => {
            let values = paper_fit::load_plant_values(path).map_err(anyhow::Error::msg)?;
            let mut cal = options.clone();
            cal.plant_values = values.clone();
            let uncal = paper_fit::run_paper_cases(&options)?;
            let cases = paper_fit::run_paper_cases(&cal)?;
            Some((path, values, uncal, cases))
        }
    };
    let stdout = std::io::stdout();
    let mut lock = stdout.lock();
    if args.json {
        match &calibrated {
            None => serde_json::to_writer_pretty(&mut lock, &report)?,
            Some((path, values, uncal, cases)) => serde_json::to_writer_pretty(
                &mut lock,
                &serde_json::json!({
                    "uncalibrated": report,
                    "calibrated": {
                        "file": path,
                        "values": values,
                        "cases": cases.iter().map(paper_fit::FitCase::from).collect::<Vec<_>>(),
                        "goal": paper_fit::goal_of(cases),
                        "goal_uncalibrated": paper_fit::goal_of(uncal),
                    },
                }),
            )?,
        }
        writeln!(lock)?;
    } else {
        write!(lock, "{}", render_text(&report))?;
        if let Some((path, values, uncal, cases)) = &calibrated {
            writeln!(
                lock,
                "\nuncalibrated beside calibrated ({}):",
                path.display()
            )?;
            for (k, v) in values {
                writeln!(lock, "  {k} = {v}")?;
            }
            let before: Vec<_> = uncal.iter().map(paper_fit::FitCase::from).collect();
            let after: Vec<_> = cases.iter().map(paper_fit::FitCase::from).collect();
            write!(lock, "{}", paper_fit::render_side_by_side(&before, &after))?;
            writeln!(
                lock,
                "goal (Table 3 ±15 %, N = 4 < N = 2 at 20 sin t, stalls ±0.3 s): uncalibrated {:?}, calibrated {:?}",
                paper_fit::goal_of(uncal),
                paper_fit::goal_of(cases)
            )?;
        }
    }
    Ok(())
}

fn run_pma_curve(args: &PmaCurveArgs) -> Result<()> {
    let profile = BenchProfile::load(&args.profile)?;
    if args.pressures.iter().any(|p| !p.is_finite() || *p < 0.0) {
        bail!("pressures must be finite and >= 0 MPa");
    }
    if !(args.step_mm.is_finite()
        && args.step_mm > 0.0
        && args.max_mm.is_finite()
        && args.max_mm >= 0.0)
    {
        bail!("--step-mm must be > 0 and --max-mm >= 0");
    }
    let force = plant_params(&profile).pma_force;
    let stdout = std::io::stdout();
    write_pma_curve(
        stdout.lock(),
        &force,
        &args.pressures,
        &contractions_mm(args.step_mm, args.max_mm),
    )?;
    Ok(())
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    match &cli.command {
        Command::Simulate(args) => run_simulate(args),
        Command::Reproduce(args) => run_reproduce(args),
        Command::PmaCurve(args) => run_pma_curve(args),
        Command::Serve(args) => ankle_emulator::serve::run(args),
        Command::Plant(args) => ankle_emulator::plant_link::run(args),
        Command::Twin(args) => model_commands::run_twin(args),
        Command::Calibrate(args) => model_commands::run_calibrate(args),
        Command::PaperFit(args) => model_commands::run_paper_fit(args),
    }
}
