//! The twin's records (migration 0004): each run's comparison with its
//! model (`run_twins`), and each bench's calibrations, versioned per bench
//! (`bench_calibrations`; a job row while it runs, a version once done).

use std::path::PathBuf;

use ankle_analysis::TwinComparison;
use sqlx::{Any, Row, Transaction};

use super::{Store, StoreError, now_rfc3339};
use crate::twin_record::{
    CalibrationRequest, CalibrationState, CalibrationView, TwinState, TwinView,
};

/// Deletes run `id`'s twin (retention, with the run).
pub(super) async fn delete_on(tx: &mut Transaction<'_, Any>, id: i64) -> Result<(), StoreError> {
    sqlx::query("DELETE FROM run_twins WHERE run_id = $1")
        .bind(id)
        .execute(&mut **tx)
        .await?;
    Ok(())
}

/// The calibration in force for a bench: its version and plant file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CurrentCalibration {
    /// Version (1, 2, …).
    pub version: i64,
    /// The plant file (`--emulate-plant` format).
    pub plant_toml: String,
}

const CALIBRATION_COLUMNS: &str = "id, bench_id, profile, state, version, request, progress, \
     report, plant_toml, error, created_at, finished_at";

fn calibration_of(row: &sqlx::any::AnyRow) -> Result<CalibrationView, StoreError> {
    let state: String = row.try_get(3)?;
    let request: String = row.try_get(5)?;
    let progress: Option<String> = row.try_get(6)?;
    let report: Option<String> = row.try_get(7)?;
    Ok(CalibrationView {
        id: row.try_get(0)?,
        bench_id: row.try_get(1)?,
        profile: row.try_get(2)?,
        state: CalibrationState::parse(&state)
            .ok_or_else(|| StoreError::Corrupt(format!("calibration state {state:?}")))?,
        version: row.try_get(4)?,
        request: serde_json::from_str::<CalibrationRequest>(&request)?,
        progress: progress.as_deref().map(serde_json::from_str).transpose()?,
        report: report.as_deref().map(serde_json::from_str).transpose()?,
        plant_toml: row.try_get(8)?,
        error: row.try_get(9)?,
        created_at: row.try_get(10)?,
        finished_at: row.try_get(11)?,
    })
}

impl Store {
    /// Path of the twin CSV of run `id` (bench beside twin, per sample),
    /// kept as a zstd stream like the samples (docs/records.md).
    pub fn twin_csv_path(&self, id: i64) -> PathBuf {
        self.data_dir
            .join("runs")
            .join(format!("{id}.twin.csv.zst"))
    }

    async fn put_twin(
        &self,
        id: i64,
        state: TwinState,
        params_version: i64,
        comparison: Option<&TwinComparison>,
        error: Option<&str>,
    ) -> Result<(), StoreError> {
        let comparison = comparison.map(serde_json::to_string).transpose()?;
        sqlx::query(
            "INSERT INTO run_twins (run_id, state, params_version, comparison, error, updated_at)
             VALUES ($1, $2, $3, $4, $5, $6)
             ON CONFLICT (run_id) DO UPDATE SET state = $2, params_version = $3,
             comparison = $4, error = $5, updated_at = $6",
        )
        .bind(id)
        .bind(state.as_str())
        .bind(params_version)
        .bind(comparison)
        .bind(error.map(str::to_owned))
        .bind(now_rfc3339())
        .execute(&self.pool)
        .await?;
        Ok(())
    }

    /// Run `id`'s twin is being computed with calibration `params_version`.
    pub async fn twin_pending(&self, id: i64, params_version: i64) -> Result<(), StoreError> {
        self.put_twin(id, TwinState::Pending, params_version, None, None)
            .await
    }

    /// Run `id`'s twin comparison.
    pub async fn twin_done(
        &self,
        id: i64,
        params_version: i64,
        comparison: &TwinComparison,
    ) -> Result<(), StoreError> {
        self.put_twin(id, TwinState::Done, params_version, Some(comparison), None)
            .await
    }

    /// Run `id`'s twin could not be computed.
    pub async fn twin_failed(
        &self,
        id: i64,
        params_version: i64,
        error: &str,
    ) -> Result<(), StoreError> {
        self.put_twin(id, TwinState::Failed, params_version, None, Some(error))
            .await
    }

    /// Run `id`'s twin, if one was started (without the profile's limit).
    pub async fn get_twin(&self, id: i64) -> Result<Option<TwinView>, StoreError> {
        let row = sqlx::query(
            "SELECT state, params_version, comparison, error FROM run_twins WHERE run_id = $1",
        )
        .bind(id)
        .fetch_optional(&self.pool)
        .await?;
        let Some(row) = row else { return Ok(None) };
        let state: String = row.try_get(0)?;
        let comparison: Option<String> = row.try_get(2)?;
        Ok(Some(TwinView {
            state: TwinState::parse(&state)
                .ok_or_else(|| StoreError::Corrupt(format!("twin state {state:?}")))?,
            params_version: row.try_get(1)?,
            comparison: comparison
                .as_deref()
                .map(serde_json::from_str)
                .transpose()?,
            max_angle_rmse_deg: None,
            outcome: None,
            error: row.try_get(3)?,
        }))
    }

    /// A new calibration job of `bench_id`; its id.
    pub async fn insert_calibration(
        &self,
        bench_id: &str,
        profile: &str,
        request: &CalibrationRequest,
    ) -> Result<i64, StoreError> {
        let row = sqlx::query(
            "INSERT INTO bench_calibrations (bench_id, profile, state, request, created_at)
             VALUES ($1, $2, $3, $4, $5) RETURNING id",
        )
        .bind(bench_id)
        .bind(profile)
        .bind(CalibrationState::Running.as_str())
        .bind(serde_json::to_string(request)?)
        .bind(now_rfc3339())
        .fetch_one(&self.pool)
        .await?;
        Ok(row.try_get(0)?)
    }

    /// Progress of calibration job `id` (JSON).
    pub async fn calibration_progress(
        &self,
        id: i64,
        progress: &serde_json::Value,
    ) -> Result<(), StoreError> {
        sqlx::query("UPDATE bench_calibrations SET progress = $2 WHERE id = $1 AND state = $3")
            .bind(id)
            .bind(progress.to_string())
            .bind(CalibrationState::Running.as_str())
            .execute(&self.pool)
            .await?;
        Ok(())
    }

    /// Calibration job `id` is done: the bench's next version; returns it.
    pub async fn calibration_done(
        &self,
        id: i64,
        bench_id: &str,
        report: &serde_json::Value,
        plant_toml: &str,
    ) -> Result<i64, StoreError> {
        let mut tx = self.pool.begin().await?;
        let latest: Option<i64> =
            sqlx::query("SELECT MAX(version) FROM bench_calibrations WHERE bench_id = $1")
                .bind(bench_id)
                .fetch_one(&mut *tx)
                .await?
                .try_get(0)?;
        let version = latest.unwrap_or(0) + 1;
        sqlx::query(
            "UPDATE bench_calibrations SET state = $2, version = $3, report = $4,
             plant_toml = $5, finished_at = $6 WHERE id = $1",
        )
        .bind(id)
        .bind(CalibrationState::Done.as_str())
        .bind(version)
        .bind(report.to_string())
        .bind(plant_toml)
        .bind(now_rfc3339())
        .execute(&mut *tx)
        .await?;
        tx.commit().await?;
        Ok(version)
    }

    /// Calibration job `id` failed.
    pub async fn calibration_failed(&self, id: i64, error: &str) -> Result<(), StoreError> {
        sqlx::query(
            "UPDATE bench_calibrations SET state = $2, error = $3, finished_at = $4 WHERE id = $1",
        )
        .bind(id)
        .bind(CalibrationState::Failed.as_str())
        .bind(error)
        .bind(now_rfc3339())
        .execute(&self.pool)
        .await?;
        Ok(())
    }

    /// Calibration job `id` of `bench_id`.
    pub async fn get_calibration(
        &self,
        bench_id: &str,
        id: i64,
    ) -> Result<Option<CalibrationView>, StoreError> {
        let row = sqlx::query(&format!(
            "SELECT {CALIBRATION_COLUMNS} FROM bench_calibrations WHERE id = $1 AND bench_id = $2"
        ))
        .bind(id)
        .bind(bench_id)
        .fetch_optional(&self.pool)
        .await?;
        row.as_ref().map(calibration_of).transpose()
    }

    /// The newest done calibration of `bench_id`.
    pub async fn latest_calibration(
        &self,
        bench_id: &str,
    ) -> Result<Option<CalibrationView>, StoreError> {
        let row = sqlx::query(&format!(
            "SELECT {CALIBRATION_COLUMNS} FROM bench_calibrations
             WHERE bench_id = $1 AND state = $2 ORDER BY version DESC LIMIT 1"
        ))
        .bind(bench_id)
        .bind(CalibrationState::Done.as_str())
        .fetch_optional(&self.pool)
        .await?;
        row.as_ref().map(calibration_of).transpose()
    }

    /// The calibration in force for `bench_id` (its newest), if any.
    pub async fn current_calibration(
        &self,
        bench_id: &str,
    ) -> Result<Option<CurrentCalibration>, StoreError> {
        Ok(self.latest_calibration(bench_id).await?.and_then(|c| {
            Some(CurrentCalibration {
                version: c.version?,
                plant_toml: c.plant_toml?,
            })
        }))
    }
}
