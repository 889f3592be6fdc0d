//! A bench's calibration job: `ankle-emulator calibrate` over the samples
//! files of the runs asked for, as a child process; its progress lines and
//! its report go to the store, and a done job is the bench's next
//! calibration version, applied to the twin checks of later runs.

use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::sync::Arc;
use std::time::{Duration, Instant};

use serde::Deserialize;
use tokio::io::{AsyncBufReadExt, BufReader};
use tokio::process::Command;

use super::TwinConfig;
use crate::twin_record::CalibrationRequest;

/// Longest a calibration may take before it is given up.
pub const CALIBRATION_TIMEOUT: Duration = Duration::from_secs(1800);
/// Most runs one calibration fits.
pub const MAX_RUNS: usize = 16;
/// How often progress is written to the store at most.
const PROGRESS_EVERY: Duration = Duration::from_millis(500);

/// One calibratable parameter as `calibrate --list-params --json` lists it.
#[derive(Debug, Clone, Deserialize)]
pub struct ParamInfo {
    /// Profile key.
    pub key: String,
    /// Lowest physical value.
    pub min: f64,
    /// Highest physical value.
    pub max: f64,
}

/// The calibratable parameters, from the emulator binary.
pub async fn list_params(config: &TwinConfig, profile: &Path) -> Result<Vec<ParamInfo>, String> {
    let bin = config
        .emulator_bin
        .as_ref()
        .ok_or("no ankle-emulator binary found (see --emulator-bin)")?;
    let output = Command::new(bin)
        .args(["calibrate", "--list-params", "--json", "--profile"])
        .arg(profile)
        .stdin(Stdio::null())
        .kill_on_drop(true)
        .output()
        .await
        .map_err(|e| format!("cannot start {}: {e}", bin.display()))?;
    if !output.status.success() {
        return Err(format!(
            "calibrate --list-params failed: {}",
            String::from_utf8_lossy(&output.stderr).trim()
        ));
    }
    serde_json::from_slice(&output.stdout).map_err(|e| format!("calibrate --list-params: {e}"))
}

/// Checks `spec` (`KEY` or `KEY=MIN:MAX`) against the list; the error names it.
pub fn check_param(spec: &str, known: &[ParamInfo]) -> Result<(), String> {
    let (key, bounds) = match spec.split_once('=') {
        Some((k, b)) => (k.trim(), Some(b)),
        None => (spec.trim(), None),
    };
    let Some(p) = known.iter().find(|p| p.key == key) else {
        let names: Vec<&str> = known.iter().map(|p| p.key.as_str()).collect();
        return Err(format!(
            "unknown parameter `{key}` (calibratable: {})",
            names.join(", ")
        ));
    };
    if let Some(b) = bounds {
        let parsed = b.split_once(':').and_then(|(lo, hi)| {
            Some((
                lo.trim().parse::<f64>().ok()?,
                hi.trim().parse::<f64>().ok()?,
            ))
        });
        let ok = parsed.is_some_and(|(lo, hi)| {
            lo.is_finite() && hi.is_finite() && lo < hi && lo >= p.min && hi <= p.max
        });
        if !ok {
            return Err(format!(
                "bounds of `{key}` `{b}` must be MIN:MAX within its physical range [{}, {}]",
                p.min, p.max
            ));
        }
    }
    Ok(())
}

/// The job: everything checked, its row inserted as `id`.
#[derive(Debug, Clone)]
pub struct Job {
    /// Job id.
    pub id: i64,
    /// The bench.
    pub bench_id: String,
    /// The profile file of its runs.
    pub profile_path: PathBuf,
    /// The samples files to fit.
    pub samples: Vec<PathBuf>,
    /// A held-out samples file.
    pub held_out: Option<PathBuf>,
    /// What was asked.
    pub request: CalibrationRequest,
}

/// Runs `job` to its end and records it.
pub async fn run(config: Arc<TwinConfig>, job: Job) {
    let store = &config.store;
    match fit(&config, &job).await {
        Ok((report, toml)) => match store
            .calibration_done(job.id, &job.bench_id, &report, &toml)
            .await
        {
            Ok(version) => {
                tracing::info!(job = job.id, bench = %job.bench_id, version, "calibration done")
            }
            Err(e) => tracing::error!(job = job.id, "calibration: cannot record: {e}"),
        },
        Err(e) => {
            tracing::warn!(job = job.id, "calibration failed: {e}");
            if let Err(e) = store.calibration_failed(job.id, &e).await {
                tracing::error!(job = job.id, "calibration: cannot record: {e}");
            }
        }
    }
}

async fn fit(config: &TwinConfig, job: &Job) -> Result<(serde_json::Value, String), String> {
    let bin = config
        .emulator_bin
        .as_ref()
        .ok_or("no ankle-emulator binary found (see --emulator-bin)")?;
    let out = config
        .store
        .data_dir()
        .join(format!("calibration-{}.toml", job.id));
    let mut cmd = Command::new(bin);
    cmd.arg("calibrate")
        .arg("--profile")
        .arg(&job.profile_path)
        .arg("--params")
        .arg(job.request.params.join(","))
        .arg("--out")
        .arg(&out)
        .args(["--json", "--progress-json"]);
    for s in &job.samples {
        cmd.arg("--samples").arg(s);
    }
    if let Some(h) = &job.held_out {
        cmd.arg("--held-out").arg(h);
    }
    cmd.stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .kill_on_drop(true);
    let mut child = cmd
        .spawn()
        .map_err(|e| format!("cannot start {}: {e}", bin.display()))?;
    let stderr = child.stderr.take();
    let store = config.store.clone();
    let id = job.id;
    let progress = tokio::spawn(async move {
        let mut last_line = String::new();
        let Some(stderr) = stderr else {
            return last_line;
        };
        let mut lines = BufReader::new(stderr).lines();
        let mut written: Option<Instant> = None;
        while let Ok(Some(line)) = lines.next_line().await {
            match serde_json::from_str::<serde_json::Value>(&line) {
                Ok(v) if v.get("evaluations").is_some() => {
                    if written.is_none_or(|t| t.elapsed() >= PROGRESS_EVERY) {
                        written = Some(Instant::now());
                        let _ = store.calibration_progress(id, &v).await;
                    }
                }
                _ => last_line = line,
            }
        }
        last_line
    });
    let output = tokio::time::timeout(CALIBRATION_TIMEOUT, child.wait_with_output())
        .await
        .map_err(|_| format!("took longer than {} s", CALIBRATION_TIMEOUT.as_secs()))?
        .map_err(|e| format!("calibrate: {e}"))?;
    let last_line = progress.await.unwrap_or_default();
    if !output.status.success() {
        let _ = tokio::fs::remove_file(&out).await;
        return Err(format!("calibrate failed ({}): {last_line}", output.status));
    }
    let report: serde_json::Value =
        serde_json::from_slice(&output.stdout).map_err(|e| format!("calibrate's report: {e}"))?;
    let toml = tokio::fs::read_to_string(&out)
        .await
        .map_err(|e| format!("reading {}: {e}", out.display()))?;
    let _ = tokio::fs::remove_file(&out).await;
    Ok((report, toml))
}
