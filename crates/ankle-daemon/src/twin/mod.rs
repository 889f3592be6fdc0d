//! The twin check of every run (docs/model.md §5, ARCHITECTURE.md "The
//! twin"): when a run ends with samples, its samples file is replayed on
//! the model by the emulator binary (`ankle-emulator twin`, a child
//! process: the daemon never links the model or the firmware core), with
//! the run's inputs and the bench's current calibration, and the
//! comparison is stored with the run (`GET /runs/{id}` → `twin`,
//! `GET /runs/{id}/twin.csv`, and the twin's signals in the run's `.rrd`).
//! A bench's calibrations are jobs of the same
//! binary (`ankle-emulator calibrate`, [`calibration`]).

pub mod calibration;

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use ankle_analysis::TwinComparison;
use ankle_profile::TrajectorySpec;
use tokio::process::Command;

use crate::observer::{ObservedSample, ObserverFactory, RunEnd, RunObserver, RunStart};
use crate::record::{Measurement, Run, RunRequest, TrajectoryRequest, Verdict};
use crate::runs::plan::ProfileCatalog;
use crate::store::{Store, StoreError};
use crate::twin_record::{TwinState, TwinView};

/// Longest a twin replay may take before it is given up, s.
pub const TWIN_TIMEOUT: Duration = Duration::from_secs(120);

/// What the twin check needs: the records, the profiles, the emulator.
#[derive(Debug, Clone)]
pub struct TwinConfig {
    /// The records.
    pub store: Arc<Store>,
    /// The directory of the bench profiles (as the daemon loaded them).
    pub profiles_dir: PathBuf,
    /// The `ankle-emulator` binary (`None`: not found; twin checks fail
    /// saying so).
    pub emulator_bin: Option<PathBuf>,
}

/// The observer factory of the twin check: every run gets one.
pub fn observer_factory(config: Arc<TwinConfig>) -> ObserverFactory {
    Box::new(move |start: &RunStart| {
        vec![Box::new(TwinObserver {
            config: config.clone(),
            request: start.request.clone(),
        }) as Box<dyn RunObserver>]
    })
}

struct TwinObserver {
    config: Arc<TwinConfig>,
    request: RunRequest,
}

impl RunObserver for TwinObserver {
    fn on_run_start(&mut self, _run: &RunStart) {}
    fn on_samples(&mut self, _samples: &[ObservedSample]) {}
    fn on_event(
        &mut self,
        _bench_time_us: Option<u64>,
        _kind: crate::record::RunEventKind,
        _text: &str,
    ) {
    }
    fn on_link(&mut self, _bench_time_us: Option<u64>, _health: &crate::link::LinkHealth) {}

    fn on_run_end(&mut self, end: &RunEnd) {
        if end.samples == 0 {
            return;
        }
        let config = self.config.clone();
        let request = self.request.clone();
        let id = end.run_id;
        if tokio::runtime::Handle::try_current().is_ok() {
            tokio::spawn(async move { check(&config, id, &request).await });
        }
    }
}

/// The spec string of a parametric trajectory (`None`: a point table).
fn trajectory_spec(t: &TrajectoryRequest) -> Option<TrajectorySpec> {
    Some(match *t {
        TrajectoryRequest::Sine {
            amplitude_deg,
            omega_rad_s,
            offset_deg,
            ..
        } => TrajectorySpec::Sine {
            amplitude_deg,
            omega_rad_s,
            offset_deg,
        },
        TrajectoryRequest::Step {
            from_deg,
            to_deg,
            at_s,
            ..
        } => TrajectorySpec::Step {
            from_deg,
            to_deg,
            at_s,
        },
        TrajectoryRequest::Ramp {
            from_deg,
            to_deg,
            rate_deg_s,
            ..
        } => TrajectorySpec::Ramp {
            from_deg,
            to_deg,
            rate_deg_s,
        },
        TrajectoryRequest::Chirp {
            amplitude_deg,
            f0_hz,
            f1_hz,
            ..
        } => TrajectorySpec::Chirp {
            amplitude_deg,
            f0_hz,
            f1_hz,
        },
        TrajectoryRequest::Points { .. } => return None,
    })
}

/// Replays run `id` and stores the comparison (or why there is none).
async fn check(config: &TwinConfig, id: i64, request: &RunRequest) {
    let store = &config.store;
    let calibration = match store.current_calibration(store.bench_id()).await {
        Ok(c) => c,
        Err(e) => {
            tracing::error!(run = id, "twin: cannot read the bench's calibration: {e}");
            None
        }
    };
    let version = calibration.as_ref().map_or(0, |c| c.version);
    if let Err(e) = store.twin_pending(id, version).await {
        tracing::error!(run = id, "twin: cannot record: {e}");
        return;
    }
    let result = replay(
        config,
        id,
        request,
        calibration.as_ref().map(|c| c.plant_toml.as_str()),
    )
    .await;
    if result.is_ok() {
        // Before `done`: a client that sees the twin done finds it in the
        // recording too.
        record_twin(store, id).await;
    }
    let stored = match &result {
        Ok(c) => {
            tracing::info!(
                run = id,
                angle_rmse_deg = c.angle_rmse_deg,
                valve_agreement = c.valve_agreement,
                params_version = version,
                "twin check done"
            );
            store.twin_done(id, version, c).await
        }
        Err(e) => {
            tracing::warn!(run = id, "twin check failed: {e}");
            store.twin_failed(id, version, e).await
        }
    };
    if let Err(e) = stored {
        tracing::error!(run = id, "twin: cannot record: {e}");
    }
}

/// Writes run `id`'s twin (its twin CSV, just made) into the run's `.rrd`
/// beside the bench's signals (`ankle_rerun::twin`), if the run has a
/// recording. A failure is logged: the comparison stands without it.
async fn record_twin(store: &Store, id: i64) {
    let rrd = store.recording_path(id);
    if !rrd.exists() {
        return;
    }
    let csv = store.twin_csv_path(id);
    let written = tokio::task::spawn_blocking(move || -> Result<u64, String> {
        // Kept as a zstd stream like the samples (store/samples.rs).
        let file = ankle_analysis::samples_file::open(&csv)
            .map_err(|e| format!("{}: {e}", csv.display()))?;
        let mut reader = csv::Reader::from_reader(file);
        let mut samples = Vec::new();
        for row in reader.deserialize::<ankle_analysis::TwinRow>() {
            let row = row.map_err(|e| format!("{}: {e}", csv.display()))?;
            samples.push(ankle_rerun::twin::TwinSample {
                bench_time_us: row.bench_mcu_time_us,
                bench_angle_deg: row.bench_angle_deg,
                twin_angle_deg: row.twin_angle_deg,
                twin_pressure_a_kpa: f64::from(row.twin_pressure_a_kpa),
                twin_pressure_b_kpa: f64::from(row.twin_pressure_b_kpa),
            });
        }
        ankle_rerun::twin::add_twin(&rrd, &samples)
            .map(|s| s.rows)
            .map_err(|e| e.to_string())
    })
    .await;
    match written {
        Ok(Ok(rows)) => tracing::debug!(run = id, rows, "twin written into the recording"),
        Ok(Err(e)) => tracing::warn!(run = id, "twin: cannot write it into the recording: {e}"),
        Err(e) => tracing::warn!(run = id, "twin: recording task: {e}"),
    }
}

async fn replay(
    config: &TwinConfig,
    id: i64,
    request: &RunRequest,
    plant_toml: Option<&str>,
) -> Result<TwinComparison, String> {
    let bin = config
        .emulator_bin
        .as_ref()
        .ok_or("no ankle-emulator binary found (see --emulator-bin)")?;
    let trajectory = trajectory_spec(&request.trajectory)
        .ok_or("a point-table trajectory is not replayed by the twin")?;
    let store = &config.store;
    let mut cmd = Command::new(bin);
    cmd.arg("twin")
        .arg("--samples")
        .arg(store.samples_path(id))
        .arg("--profiles-dir")
        .arg(&config.profiles_dir)
        .arg("--profile")
        .arg(
            config
                .profiles_dir
                .join(format!("{}.toml", request.profile)),
        )
        .arg("--trajectory")
        .arg(trajectory.to_string())
        .arg("--duration")
        .arg(request.trajectory.duration_s().to_string())
        .arg("--seed")
        .arg(request.seed.unwrap_or(1).to_string())
        .arg("--csv")
        .arg(store.twin_csv_path(id));
    if let Some(load) = request.load_kg {
        cmd.arg("--load-kg").arg(load.to_string());
    }
    if let Some(gains) = &request.gains {
        cmd.arg("--gains").arg(gains.as_str());
    }
    if let Some(controller) = &request.controller {
        cmd.arg("--controller").arg(controller.as_str());
    }
    let plant_path = store
        .data_dir()
        .join("runs")
        .join(format!("{id}.twin-plant.toml"));
    if let Some(toml) = plant_toml {
        tokio::fs::write(&plant_path, toml)
            .await
            .map_err(|e| format!("cannot write {}: {e}", plant_path.display()))?;
        cmd.arg("--plant").arg(&plant_path);
    }
    cmd.kill_on_drop(true)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped());
    let output = tokio::time::timeout(TWIN_TIMEOUT, cmd.output()).await;
    if plant_toml.is_some() {
        let _ = tokio::fs::remove_file(&plant_path).await;
    }
    let output = output
        .map_err(|_| format!("the replay took longer than {} s", TWIN_TIMEOUT.as_secs()))?
        .map_err(|e| format!("cannot start {}: {e}", bin.display()))?;
    if !output.status.success() {
        let stderr = String::from_utf8_lossy(&output.stderr);
        let last = stderr.lines().last().unwrap_or("").trim();
        return Err(format!("the replay failed ({}): {last}", output.status));
    }
    serde_json::from_slice(&output.stdout).map_err(|e| format!("the replay's answer: {e}"))
}

/// Run `run`'s twin as `GET /runs/{id}` shows it: the stored comparison
/// with the profile's `[twin] max_angle_rmse_deg` judged.
pub async fn view_of(
    store: &Store,
    profiles: &ProfileCatalog,
    run: &Run,
) -> Result<Option<TwinView>, StoreError> {
    let Some(mut view) = store.get_twin(run.id).await? else {
        return Ok(None);
    };
    view.max_angle_rmse_deg = profiles
        .get(&run.request.profile)
        .and_then(|p| p.twin)
        .and_then(|t| t.max_angle_rmse_deg);
    if let (Some(limit), TwinState::Done, Some(c)) =
        (view.max_angle_rmse_deg, view.state, &view.comparison)
    {
        view.outcome = Some(if c.angle_rmse_deg <= limit {
            Verdict::Pass
        } else {
            Verdict::Fail
        });
    }
    Ok(Some(view))
}

/// The twin limit as a verdict item of `run` (`twin_angle_rmse_deg`,
/// shown with the other measurements): once the twin is done, a run over
/// the limit fails.
pub fn judge(run: &mut Run) {
    let Some(twin) = &run.twin else { return };
    let (Some(limit), Some(outcome), Some(c)) =
        (twin.max_angle_rmse_deg, twin.outcome, &twin.comparison)
    else {
        return;
    };
    run.measurements.push(Measurement {
        name: "twin_angle_rmse_deg".to_owned(),
        value: Some(c.angle_rmse_deg),
        min: None,
        max: Some(limit),
        outcome,
    });
    if outcome == Verdict::Fail && run.verdict == Some(Verdict::Pass) {
        run.verdict = Some(Verdict::Fail);
        run.reason = Some(format!(
            "out of limits: twin_angle_rmse_deg {} > {limit}",
            c.angle_rmse_deg
        ));
    }
}
