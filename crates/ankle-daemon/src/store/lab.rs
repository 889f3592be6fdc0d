//! The lab's shared records: one row per bench with a heartbeat that
//! expires, leases, the claim of the next queued run, and the interruption
//! of runs whose bench stopped answering. The same SQL on both engines;
//! only the claim adds PostgreSQL's `FOR UPDATE SKIP LOCKED`, so daemons
//! claiming at once each get a different run without waiting on each other.

use std::time::Duration;

use serde::Serialize;
use sqlx::Row;
use utoipa::ToSchema;

use super::{Store, StoreError, now_ms, now_rfc3339, rfc3339_of_ms};
use crate::record::RunRequest;

/// A bench row not renewed for this long is expired: its bench is not
/// alive, and a run it holds is interrupted by the lab.
pub const HEARTBEAT_EXPIRY: Duration = Duration::from_secs(5);

/// A bench of the lab, as `GET /api/v1/benches` lists it.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct BenchRow {
    /// Bench id (`--bench-id`).
    pub id: String,
    /// The profiles it serves, comma-separated (`--bench-profile`).
    pub profile: String,
    /// Firmware name and version from its handshake (`null` before one).
    pub firmware: Option<String>,
    /// The MCU state it last reported (`Disarmed`, `Running`, …), or
    /// `unknown` / `stopped`.
    pub state: String,
    /// Link state: `connected`, `stale`, `connecting`, `disconnected`.
    pub link: String,
    /// Its daemon's API (`--advertise-url`).
    pub api_url: String,
    /// The run on the bench.
    pub current_run: Option<i64>,
    /// Whether its heartbeat has not expired.
    pub alive: bool,
    /// Its last heartbeat, RFC 3339.
    pub last_seen: String,
    /// Its lease, while one holds.
    pub lease: Option<Lease>,
}

impl BenchRow {
    /// The profiles it serves.
    pub fn profiles(&self) -> impl Iterator<Item = &str> {
        self.profile.split(',').filter(|p| !p.is_empty())
    }
}

/// A reservation of a bench.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, ToSchema)]
pub struct Lease {
    /// Who holds it.
    pub holder: String,
    /// Why.
    pub why: String,
    /// Until when, RFC 3339.
    pub until: String,
}

/// What a daemon reports of its bench every heartbeat.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Heartbeat {
    /// The profiles it serves, comma-separated.
    pub profile: String,
    /// Firmware name and version.
    pub firmware: Option<String>,
    /// MCU state.
    pub state: String,
    /// Link state.
    pub link: String,
    /// Its API.
    pub api_url: String,
    /// The run on the bench.
    pub current_run: Option<i64>,
}

/// The answer to a lease request.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LeaseTaken {
    /// Granted: a new lease (`renewed` false) or the holder's own renewed.
    Granted {
        /// The lease.
        lease: Lease,
        /// The holder already held it.
        renewed: bool,
    },
    /// Another holder has it.
    HeldBy(Lease),
}

/// The answer to a lease release.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LeaseReleased {
    /// Released (or there was none).
    Released,
    /// Another holder has it.
    HeldBy(Lease),
}

/// A run this daemon took from the queue.
#[derive(Debug, Clone, PartialEq)]
pub struct Claimed {
    /// Run id.
    pub id: i64,
    /// Its request (validated at submission).
    pub request: RunRequest,
    /// When it started, RFC 3339.
    pub started_at: String,
}

const BENCH_COLUMNS: &str = "b.id, b.profile, b.firmware, b.state, b.link, b.api_url, \
     b.current_run, b.expires_at_ms, b.last_seen, l.holder, l.why, l.until_at";

fn bench_row(r: &sqlx::any::AnyRow, now: i64) -> Result<BenchRow, sqlx::Error> {
    let expires: i64 = r.try_get(7)?;
    let holder: Option<String> = r.try_get(9)?;
    let lease = match holder {
        Some(holder) => Some(Lease {
            holder,
            why: r.try_get(10)?,
            until: r.try_get(11)?,
        }),
        None => None,
    };
    Ok(BenchRow {
        id: r.try_get(0)?,
        profile: r.try_get(1)?,
        firmware: r.try_get(2)?,
        state: r.try_get(3)?,
        link: r.try_get(4)?,
        api_url: r.try_get(5)?,
        current_run: r.try_get(6)?,
        alive: expires > now,
        last_seen: r.try_get(8)?,
        lease,
    })
}

impl Store {
    /// Renew this bench's row (insert it the first time), expiring
    /// [`HEARTBEAT_EXPIRY`] from now.
    pub async fn beat(&self, hb: &Heartbeat) -> Result<(), StoreError> {
        let now = now_ms();
        sqlx::query(
            "INSERT INTO benches (id, profile, firmware, state, link, api_url, current_run,
             last_seen, expires_at_ms) VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9)
             ON CONFLICT (id) DO UPDATE SET profile = excluded.profile,
             firmware = excluded.firmware, state = excluded.state, link = excluded.link,
             api_url = excluded.api_url, current_run = excluded.current_run,
             last_seen = excluded.last_seen, expires_at_ms = excluded.expires_at_ms",
        )
        .bind(&self.bench_id)
        .bind(&hb.profile)
        .bind(hb.firmware.clone())
        .bind(&hb.state)
        .bind(&hb.link)
        .bind(&hb.api_url)
        .bind(hb.current_run)
        .bind(rfc3339_of_ms(now))
        .bind(now + HEARTBEAT_EXPIRY.as_millis() as i64)
        .execute(self.pool())
        .await?;
        Ok(())
    }

    /// The daemon stops: its bench row expires now (it keeps its history).
    pub async fn bench_stopped(&self) -> Result<(), StoreError> {
        let now = now_ms();
        sqlx::query(
            "UPDATE benches SET state = 'stopped', current_run = NULL, last_seen = $2,
             expires_at_ms = $3 WHERE id = $1",
        )
        .bind(&self.bench_id)
        .bind(rfc3339_of_ms(now))
        .bind(now)
        .execute(self.pool())
        .await?;
        Ok(())
    }

    /// Every bench of the lab, by id, with its lease.
    pub async fn benches(&self) -> Result<Vec<BenchRow>, StoreError> {
        let now = now_ms();
        let rows = sqlx::query(&format!(
            "SELECT {BENCH_COLUMNS} FROM benches b LEFT JOIN leases l
             ON l.bench_id = b.id AND l.until_ms > $1 ORDER BY b.id"
        ))
        .bind(now)
        .fetch_all(self.pool())
        .await?;
        Ok(rows
            .iter()
            .map(|r| bench_row(r, now))
            .collect::<Result<_, _>>()?)
    }

    /// Bench `id`, if the lab knows it.
    pub async fn bench(&self, id: &str) -> Result<Option<BenchRow>, StoreError> {
        let now = now_ms();
        let row = sqlx::query(&format!(
            "SELECT {BENCH_COLUMNS} FROM benches b LEFT JOIN leases l
             ON l.bench_id = b.id AND l.until_ms > $1 WHERE b.id = $2"
        ))
        .bind(now)
        .bind(id)
        .fetch_optional(self.pool())
        .await?;
        Ok(row.map(|r| bench_row(&r, now)).transpose()?)
    }

    /// The lease of bench `id` that holds now.
    pub async fn lease_of(&self, id: &str) -> Result<Option<Lease>, StoreError> {
        let row = sqlx::query(
            "SELECT holder, why, until_at FROM leases WHERE bench_id = $1 AND until_ms > $2",
        )
        .bind(id)
        .bind(now_ms())
        .fetch_optional(self.pool())
        .await?;
        Ok(row
            .map(|r| -> Result<Lease, sqlx::Error> {
                Ok(Lease {
                    holder: r.try_get(0)?,
                    why: r.try_get(1)?,
                    until: r.try_get(2)?,
                })
            })
            .transpose()?)
    }

    /// Lease bench `id` to `holder` for `duration`: granted when nobody
    /// else holds it (renewed when `holder` does), else who does. One
    /// statement, so two requests at once cannot both win.
    pub async fn take_lease(
        &self,
        id: &str,
        holder: &str,
        why: &str,
        duration: Duration,
    ) -> Result<LeaseTaken, StoreError> {
        // Twice at most: a lease of another that expires between the
        // upsert and the look at it is nobody's the second time.
        let mut tries = 0;
        loop {
            tries += 1;
            let now = now_ms();
            let before = self.lease_of(id).await?;
            let until_ms =
                now.saturating_add(i64::try_from(duration.as_millis()).unwrap_or(i64::MAX));
            let until = rfc3339_of_ms(until_ms);
            let granted = sqlx::query(
                "INSERT INTO leases (bench_id, holder, why, until_ms, until_at)
                 VALUES ($1, $2, $3, $4, $5)
                 ON CONFLICT (bench_id) DO UPDATE SET holder = excluded.holder,
                 why = excluded.why, until_ms = excluded.until_ms, until_at = excluded.until_at
                 WHERE leases.holder = excluded.holder OR leases.until_ms <= $6",
            )
            .bind(id)
            .bind(holder)
            .bind(why)
            .bind(until_ms)
            .bind(&until)
            .bind(now)
            .execute(self.pool())
            .await?
            .rows_affected()
                > 0;
            if granted {
                return Ok(LeaseTaken::Granted {
                    lease: Lease {
                        holder: holder.to_owned(),
                        why: why.to_owned(),
                        until,
                    },
                    renewed: before.is_some_and(|l| l.holder == holder),
                });
            }
            match self.lease_of(id).await? {
                Some(lease) => return Ok(LeaseTaken::HeldBy(lease)),
                None if tries < 2 => continue,
                None => {
                    return Err(StoreError::Corrupt(format!(
                        "lease of {id} neither held nor free"
                    )));
                }
            }
        }
    }

    /// Release `holder`'s lease of bench `id` (an expired lease of anyone
    /// goes too).
    pub async fn release_lease(&self, id: &str, holder: &str) -> Result<LeaseReleased, StoreError> {
        let released = sqlx::query(
            "DELETE FROM leases WHERE bench_id = $1 AND (holder = $2 OR until_ms <= $3)",
        )
        .bind(id)
        .bind(holder)
        .bind(now_ms())
        .execute(self.pool())
        .await?
        .rows_affected();
        if released > 0 {
            self.notify_queue(&mut *self.pool().acquire().await?)
                .await?;
        }
        match self.lease_of(id).await? {
            Some(lease) if lease.holder != holder => Ok(LeaseReleased::HeldBy(lease)),
            _ => Ok(LeaseReleased::Released),
        }
    }

    /// Take the oldest queued run this bench may run — one asked for it,
    /// or one for any bench of a profile in `profiles` — unless a lease of
    /// this bench by someone else than its submitter forbids it. The run is
    /// `running` on this bench when this returns, atomically: no other
    /// daemon can take it.
    pub async fn claim_next(&self, profiles: &[String]) -> Result<Option<Claimed>, StoreError> {
        let started_at = now_rfc3339();
        let profile_params: Vec<String> =
            (0..profiles.len()).map(|i| format!("${}", i + 4)).collect();
        let profile_match = if profiles.is_empty() {
            "FALSE".to_owned()
        } else {
            format!("q.profile IN ({})", profile_params.join(", "))
        };
        let lock = if self.is_lab() {
            "FOR UPDATE SKIP LOCKED"
        } else {
            ""
        };
        let sql = format!(
            "UPDATE runs SET state = 'running', bench_id = $1, started_at = $2
             WHERE state = 'queued' AND id = (
               SELECT q.id FROM runs q
               WHERE q.state = 'queued'
                 AND (q.bench_id = $1 OR (q.bench_id IS NULL AND {profile_match}))
                 AND NOT EXISTS (SELECT 1 FROM leases l WHERE l.bench_id = $1
                                 AND l.until_ms > $3 AND l.holder <> q.submitted_by)
               ORDER BY q.id LIMIT 1 {lock})
             RETURNING id, request"
        );
        let mut query = sqlx::query(&sql)
            .bind(&self.bench_id)
            .bind(&started_at)
            .bind(now_ms());
        for p in profiles {
            query = query.bind(p);
        }
        let Some(row) = query.fetch_optional(self.pool()).await? else {
            return Ok(None);
        };
        let id: i64 = row.try_get(0)?;
        let request: String = row.try_get(1)?;
        sqlx::query("UPDATE runs SET samples_path = $2, recording_path = $3 WHERE id = $1")
            .bind(id)
            .bind(self.samples_path(id).display().to_string())
            .bind(self.recording_path(id).display().to_string())
            .execute(self.pool())
            .await?;
        Ok(Some(Claimed {
            id,
            request: serde_json::from_str(&request)?,
            started_at,
        }))
    }

    /// Queued runs this bench could take (oldest first, at most 1000).
    pub async fn queue_for_bench(&self, profiles: &[String]) -> Result<Vec<i64>, StoreError> {
        let profile_params: Vec<String> =
            (0..profiles.len()).map(|i| format!("${}", i + 2)).collect();
        let profile_match = if profiles.is_empty() {
            "FALSE".to_owned()
        } else {
            format!("profile IN ({})", profile_params.join(", "))
        };
        let sql = format!(
            "SELECT id FROM runs WHERE state = 'queued'
             AND (bench_id = $1 OR (bench_id IS NULL AND {profile_match})) ORDER BY id LIMIT 1000"
        );
        let mut query = sqlx::query(&sql).bind(&self.bench_id);
        for p in profiles {
            query = query.bind(p);
        }
        Ok(query
            .fetch_all(self.pool())
            .await?
            .iter()
            .map(|r| r.try_get(0))
            .collect::<Result<_, _>>()?)
    }

    /// Interrupt every `running` run of another bench whose heartbeat has
    /// expired ("bench X stopped answering: heartbeat expired at T"); the
    /// runs this call recorded (another daemon may have been first).
    pub async fn reap_expired(&self) -> Result<Vec<i64>, StoreError> {
        let rows = sqlx::query(
            "SELECT r.id, b.id, b.expires_at_ms FROM runs r JOIN benches b ON b.id = r.bench_id
             WHERE r.state = 'running' AND b.expires_at_ms < $1 AND b.id <> $2 ORDER BY r.id",
        )
        .bind(now_ms())
        .bind(&self.bench_id)
        .fetch_all(self.pool())
        .await?;
        let mut reaped = Vec::new();
        for r in rows {
            let id: i64 = r.try_get(0)?;
            let bench: String = r.try_get(1)?;
            let expired: i64 = r.try_get(2)?;
            let why = format!(
                "bench {bench} stopped answering: heartbeat expired at {}",
                rfc3339_of_ms(expired)
            );
            let event = format!("{why}; interrupted by bench {}", self.bench_id);
            let finished = self.interrupt(id, &why, &event).await?;
            if finished.recorded {
                reaped.push(id);
            }
        }
        Ok(reaped)
    }
}
