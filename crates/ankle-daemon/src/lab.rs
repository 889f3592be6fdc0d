//! The daemon's part in a lab of benches: its bench's row, renewed every
//! [`HEARTBEAT_PERIOD`] with an expiry ([`HEARTBEAT_EXPIRY`]); the reaper
//! that interrupts the runs of benches whose row expired (every daemon runs
//! it, so the lab notices a dead daemon within `HEARTBEAT_EXPIRY +
//! REAP_PERIOD` = 7 s while any daemon lives); and with PostgreSQL the
//! listener that turns the queue's `NOTIFY` into the run manager's wake-up
//! (`LISTEN`/`NOTIFY` is the queue's signal; the manager's
//! [`crate::runs::manager::QUEUE_RECHECK`] is only a safety net).
//!
//! With SQLite the same runs with one bench: its row is what
//! `GET /api/v1/benches` lists, and leases work the same.

use std::sync::Arc;
use std::time::Duration;

use tokio::sync::{Notify, watch};

use crate::link::LinkHandle;
use crate::runs::manager::ManagerHandle;
pub use crate::store::lab::HEARTBEAT_EXPIRY;
use crate::store::lab::Heartbeat;
use crate::store::{QUEUE_CHANNEL, Store};

/// Time between two renewals of the bench's row.
pub const HEARTBEAT_PERIOD: Duration = Duration::from_secs(1);
/// Time between two looks for runs of expired benches.
pub const REAP_PERIOD: Duration = Duration::from_secs(2);

/// What the bench's row says of it beside the manager's and the link's state.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BenchIdentity {
    /// This daemon's API, as others reach it.
    pub api_url: String,
    /// The profiles it serves.
    pub serves: Vec<String>,
}

/// The default `--bench-id`: `<hostname>:<where the bench is>`.
pub fn default_bench_id(args: &crate::cli::ServeArgs) -> String {
    let host = nix::unistd::gethostname()
        .ok()
        .and_then(|h| h.into_string().ok())
        .unwrap_or_else(|| "localhost".into());
    let place = if args.emulate_pil {
        "pil".to_owned()
    } else if args.emulate {
        "emulated".to_owned()
    } else if let Some(serial) = &args.serial {
        serial.clone()
    } else if let Some(tcp) = &args.tcp {
        tcp.clone()
    } else {
        "bench".to_owned()
    };
    format!("{host}:{place}")
}

fn heartbeat_of(id: &BenchIdentity, manager: &ManagerHandle, link: &LinkHandle) -> Heartbeat {
    let view = manager.view();
    let health = link.health();
    let link_state = serde_json::to_value(health.state)
        .ok()
        .and_then(|v| v.as_str().map(str::to_owned))
        .unwrap_or_else(|| "unknown".into());
    Heartbeat {
        profile: id.serves.join(","),
        firmware: health
            .firmware
            .as_ref()
            .map(|f| format!("{} {}", f.name, f.version)),
        state: view.mcu_state.unwrap_or_else(|| "unknown".into()),
        link: link_state,
        api_url: id.api_url.clone(),
        current_run: view.current_run,
    }
}

/// Renew the bench's row until `stop`, then mark it stopped (expired now).
pub async fn heartbeat(
    store: Arc<Store>,
    id: BenchIdentity,
    manager: ManagerHandle,
    link: LinkHandle,
    mut stop: watch::Receiver<bool>,
) {
    let mut tick = tokio::time::interval(HEARTBEAT_PERIOD);
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    let mut failing = false;
    loop {
        tokio::select! {
            _ = tick.tick() => {}
            _ = stop.changed() => break,
        }
        if *stop.borrow() {
            break;
        }
        match store.beat(&heartbeat_of(&id, &manager, &link)).await {
            Ok(()) if failing => {
                failing = false;
                tracing::info!("bench heartbeat recorded again");
            }
            Ok(()) => {}
            Err(e) if !failing => {
                failing = true;
                tracing::warn!("cannot record the bench heartbeat: {e}");
            }
            Err(_) => {}
        }
    }
    if let Err(e) = store.bench_stopped().await {
        tracing::warn!("cannot mark the bench stopped: {e}");
    }
}

/// Interrupt the runs of benches whose heartbeat expired, forever.
pub async fn reaper(store: Arc<Store>) {
    let mut tick = tokio::time::interval(REAP_PERIOD);
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    loop {
        tick.tick().await;
        match store.reap_expired().await {
            Ok(reaped) if !reaped.is_empty() => {
                tracing::warn!(
                    ?reaped,
                    "interrupted the runs of benches that stopped answering"
                );
            }
            Ok(_) => {}
            Err(e) => tracing::warn!("reaper: {e}"),
        }
    }
}

/// PostgreSQL: wake the run manager on every notification of the queue's
/// channel, forever (reconnecting when the connection drops; a wake-up is
/// rung after a reconnect, for what was missed meanwhile).
pub async fn listen(store: Arc<Store>, wake: Arc<Notify>) {
    loop {
        let mut listener = match sqlx::postgres::PgListener::connect(store.url()).await {
            Ok(l) => l,
            Err(e) => {
                tracing::warn!("queue listener: cannot connect: {e}");
                tokio::time::sleep(Duration::from_secs(1)).await;
                continue;
            }
        };
        if let Err(e) = listener.listen(QUEUE_CHANNEL).await {
            tracing::warn!("queue listener: LISTEN failed: {e}");
            tokio::time::sleep(Duration::from_secs(1)).await;
            continue;
        }
        wake.notify_one();
        loop {
            match listener.recv().await {
                Ok(_) => wake.notify_one(),
                Err(e) => {
                    tracing::warn!("queue listener: {e}");
                    tokio::time::sleep(Duration::from_secs(1)).await;
                    wake.notify_one();
                    break;
                }
            }
        }
    }
}
