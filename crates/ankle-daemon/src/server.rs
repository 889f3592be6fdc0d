//! Putting the daemon together: records, profiles, the bench link (serial,
//! TCP or an emulator child), the run manager and the HTTP server.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, bail};
use tokio::sync::{broadcast, mpsc, watch};

use crate::api::{self, AppState, Token};
use crate::cli::ServeArgs;
use crate::emulate::{EmulatorMode, EmulatorSpec, locate_emulator, supervise_emulator};
use crate::link::{LinkTarget, spawn_link};
use crate::observer::ObserverFactory;
use crate::runs::manager::spawn_manager;
use crate::runs::plan::{PlanOptions, ProfileCatalog};
use crate::store::Store;

/// Capacity of the link → run manager channel (messages); when full the
/// link stops reading and acknowledging (backpressure).
const LINK_EVENT_CAPACITY: usize = 8192;

/// The profiles directory: `--profiles`, else `./bench-configs`, else the
/// source tree's.
pub fn profiles_dir(explicit: Option<&Path>) -> PathBuf {
    if let Some(p) = explicit {
        return p.to_owned();
    }
    let cwd = PathBuf::from("bench-configs");
    if cwd.is_dir() {
        return cwd;
    }
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../bench-configs")
}

/// Run the daemon until Ctrl-C / SIGTERM. `observers` build the per-run
/// observers (e.g. the rerun recorder).
pub async fn serve(args: ServeArgs, observers: Vec<ObserverFactory>) -> anyhow::Result<()> {
    let token = args.token.clone().filter(|t| !t.is_empty());
    if !args.listen.ip().is_loopback() && token.is_none() {
        bail!(
            "listening on {} (beyond loopback) needs a bearer token: --token or ANKLE_DAEMON_TOKEN",
            args.listen
        );
    }
    let store = Arc::new(
        Store::open(&args.data_dir)
            .with_context(|| format!("cannot open the records in {}", args.data_dir.display()))?,
    );
    let dir = profiles_dir(args.profiles.as_deref());
    let profiles = ProfileCatalog::load_dir(&dir)
        .with_context(|| format!("cannot load the bench profiles in {}", dir.display()))?;
    tracing::info!(profiles = ?profiles.names(), dir = %dir.display(), "profiles loaded");

    let (stop_tx, stop_rx) = watch::channel(false);
    let (closing_tx, closing_rx) = watch::channel(false);
    let (target, emulator) = bench_target(&args, stop_rx).await?;
    let (link_tx, link_rx) = mpsc::channel(LINK_EVENT_CAPACITY);
    let link = spawn_link(target, link_tx);
    let (bus, _) = broadcast::channel(4096);
    let manager = spawn_manager(store.clone(), link.clone(), link_rx, bus.clone(), observers);
    let state = AppState {
        store,
        manager,
        link,
        profiles: Arc::new(profiles),
        plan_options: Arc::new(PlanOptions {
            heartbeat_timeout_ms: (args.heartbeat_timeout_ms > 0)
                .then_some(args.heartbeat_timeout_ms),
        }),
        bus,
        closing: closing_rx,
    };
    let app = api::router(state, Token(token.map(Into::into)));
    let listener = tokio::net::TcpListener::bind(args.listen)
        .await
        .with_context(|| format!("cannot listen on {}", args.listen))?;
    tracing::info!("HTTP API on http://{}/api/v1", listener.local_addr()?);
    let shutdown = async move {
        shutdown_signal().await;
        // Ends the event streams, which would otherwise hold the shutdown.
        let _ = closing_tx.send(true);
    };
    axum::serve(listener, app)
        .with_graceful_shutdown(shutdown)
        .await?;
    let _ = stop_tx.send(true);
    if let Some(task) = emulator {
        let _ = task.await;
    }
    Ok(())
}

async fn bench_target(
    args: &ServeArgs,
    stop: watch::Receiver<bool>,
) -> anyhow::Result<(LinkTarget, Option<tokio::task::JoinHandle<()>>)> {
    if args.emulate || args.emulate_pil {
        let spec = EmulatorSpec {
            mode: EmulatorMode::from_args(args),
            bin: locate_emulator(args.emulator_bin.as_deref())?,
            link_path: args.data_dir.join("emulator.pty"),
            speed: args.emulate_speed,
            extra_args: args.emulator_args.clone(),
        };
        tracing::info!(bin = %spec.bin.display(), speed = spec.speed.as_arg(), "starting the emulated bench");
        let task = supervise_emulator(spec.clone(), stop).await?;
        let target = LinkTarget::Serial {
            path: spec.link_path.display().to_string(),
            baud: args.baud,
        };
        return Ok((target, Some(task)));
    }
    match (&args.serial, &args.tcp) {
        (Some(path), _) => Ok((
            LinkTarget::Serial {
                path: path.clone(),
                baud: args.baud,
            },
            None,
        )),
        (None, Some(addr)) => Ok((LinkTarget::Tcp(addr.clone()), None)),
        (None, None) => {
            bail!("no bench: give --serial PATH, --tcp ADDR, --emulate or --emulate-pil")
        }
    }
}

async fn shutdown_signal() {
    let ctrl_c = tokio::signal::ctrl_c();
    #[cfg(unix)]
    {
        let mut term =
            match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
                Ok(s) => s,
                Err(_) => {
                    let _ = ctrl_c.await;
                    return;
                }
            };
        tokio::select! {
            _ = ctrl_c => {}
            _ = term.recv() => {}
        }
    }
    #[cfg(not(unix))]
    {
        let _ = ctrl_c.await;
    }
}
