//! Putting the daemon together: records, profiles, the bench link (serial,
//! TCP or an emulator child), the run manager and the HTTP server.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, bail};
use tokio::sync::{broadcast, mpsc, watch};

use crate::api::{self, Access, AppState, Exposure, SiteGuard, Token};
use crate::cli::ServeArgs;
use crate::emulate::{
    EmulatorLink, EmulatorMode, EmulatorSpec, locate_emulator, supervise_emulator,
};
use crate::lab::BenchIdentity;
use crate::link::{LinkTarget, spawn_link};
use crate::observer::ObserverFactory;
use crate::runs::manager::{Planning, spawn_manager};
use crate::runs::plan::{PlanOptions, ProfileCatalog};
use crate::store::disk::DiskGuard;
use crate::store::{Store, default_db_url};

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
    serve_with_viewer(args, observers, None).await
}

/// [`serve`] with the console's live viewer reading from `proxy`
/// (the gRPC proxy the recorders stream to; `None`: no live view).
pub async fn serve_with_viewer(
    args: ServeArgs,
    observers: Vec<ObserverFactory>,
    proxy: Option<crate::viewer::LiveProxy>,
) -> anyhow::Result<()> {
    let token = checked_token(args.token.as_deref())?;
    let beyond_loopback = !args.listen.ip().is_loopback();
    if beyond_loopback && token.is_none() {
        bail!(
            "listening on {} (beyond loopback) needs a bearer token: --token or ANKLE_DAEMON_TOKEN",
            args.listen
        );
    }
    let protect_reads = args.protect_reads.unwrap_or(beyond_loopback);
    if protect_reads && token.is_none() {
        bail!("--protect-reads needs a bearer token: --token or ANKLE_DAEMON_TOKEN");
    }
    let dir = profiles_dir(args.profiles.as_deref());
    let profiles = Arc::new(
        ProfileCatalog::load_dir(&dir)
            .with_context(|| format!("cannot load the bench profiles in {}", dir.display()))?,
    );
    tracing::info!(profiles = ?profiles.names(), dir = %dir.display(), "profiles loaded");
    let serves = if args.bench_profiles.is_empty() {
        profiles.names().into_iter().map(str::to_owned).collect()
    } else {
        for p in &args.bench_profiles {
            if profiles.get(p).is_none() {
                bail!(
                    "--bench-profile {p}: no such profile (known: {})",
                    profiles.names().join(", ")
                );
            }
        }
        args.bench_profiles.clone()
    };
    let bench_id = args
        .bench_id
        .clone()
        .unwrap_or_else(|| crate::lab::default_bench_id(&args));
    if bench_id.is_empty() || bench_id.len() > 128 || bench_id.chars().any(char::is_control) {
        bail!("--bench-id must be 1 to 128 printable characters");
    }
    let db_url = match &args.db {
        Some(url) => url.clone(),
        None => default_db_url(&args.data_dir)
            .with_context(|| format!("cannot create {}", args.data_dir.display()))?,
    };
    let store = Arc::new(
        Store::open(&db_url, &args.data_dir, &bench_id)
            .await
            .with_context(|| {
                format!(
                    "cannot open the records ({}) in {}",
                    crate::store::Backend::of_url(&db_url).map_or("?", |b| b.name()),
                    args.data_dir.display()
                )
            })?,
    );
    tracing::info!(bench = %bench_id, backend = store.backend().name(), "records open");

    let plan_options = Arc::new(PlanOptions {
        heartbeat_timeout_ms: (args.heartbeat_timeout_ms > 0).then_some(args.heartbeat_timeout_ms),
    });
    let (stop_tx, stop_rx) = watch::channel(false);
    let (closing_tx, closing_rx) = watch::channel(false);
    let (target, emulator) = bench_target(&args, stop_rx).await?;
    let (link_tx, link_rx) = mpsc::channel(LINK_EVENT_CAPACITY);
    let link = spawn_link(target, link_tx);
    let (bus, _) = broadcast::channel(4096);
    let disk = Arc::new(DiskGuard::new(&args.data_dir, args.min_free_mb));
    // Every run held against its model (crate::twin): the emulator binary
    // replays it; without one, twin checks fail saying so.
    let twin = Arc::new(crate::twin::TwinConfig {
        store: store.clone(),
        profiles_dir: std::fs::canonicalize(&dir).unwrap_or_else(|_| dir.clone()),
        emulator_bin: locate_emulator(args.emulator_bin.as_deref())
            .inspect_err(|e| tracing::warn!("twin checks and calibrations unavailable: {e}"))
            .ok(),
    });
    let mut observers = observers;
    observers.push(crate::twin::observer_factory(twin.clone()));
    let manager = spawn_manager(
        store.clone(),
        link.clone(),
        link_rx,
        bus.clone(),
        observers,
        disk.clone(),
        Planning {
            profiles: profiles.clone(),
            options: plan_options.clone(),
            serves: serves.clone(),
        },
    );
    let identity = BenchIdentity {
        api_url: args
            .advertise_url
            .clone()
            .unwrap_or_else(|| format!("http://{}", args.listen)),
        serves,
    };
    let (beat_stop_tx, beat_stop) = watch::channel(false);
    let heartbeat = tokio::spawn(crate::lab::heartbeat(
        store.clone(),
        identity,
        manager.clone(),
        link.clone(),
        beat_stop,
    ));
    tokio::spawn(crate::lab::reaper(store.clone()));
    if store.is_lab() {
        tokio::spawn(crate::lab::listen(store.clone(), manager.wake_handle()));
    }
    let stopping = manager.clone();
    if let Err(e) = disk.check() {
        tracing::warn!("{e}: runs will be refused until space is freed");
    }
    if args.keep_runs > 0 {
        tokio::spawn(crate::runs::retention::run(store.clone(), args.keep_runs));
    }
    let bounds = crate::store::pruning::FileBounds {
        keep_days: args.keep_days,
        keep_bytes: args.keep_gb.map(|gb| (gb * 1e9) as u64),
    };
    if bounds.any() {
        tokio::spawn(crate::runs::retention::run_files(store.clone(), bounds));
    }
    if !crate::metrics::install() {
        tracing::warn!("another metrics recorder is installed: GET /metrics will answer 500");
    }
    let state = AppState {
        store,
        manager,
        link,
        profiles,
        plan_options,
        bus,
        closing: closing_rx,
        disk,
        twin,
    };
    let exposure = Exposure {
        access: Access {
            token: Token(token.map(Into::into)),
            protect_reads,
        },
        guard: SiteGuard::new(args.listen, &args.allow_hosts, &args.allow_origins),
    };
    let app = api::router_with(
        state,
        exposure,
        crate::console::routes(),
        crate::viewer::proxy_routes(proxy),
    );
    let listener = tokio::net::TcpListener::bind(args.listen)
        .await
        .with_context(|| format!("cannot listen on {}", args.listen))?;
    tracing::info!("HTTP API on http://{}/api/v1", listener.local_addr()?);
    tracing::info!("bench console on http://{}/", listener.local_addr()?);
    let shutdown = async move {
        shutdown_signal().await;
        // Queued and running runs end `interrupted` with their records, the
        // bench in the safe state; bounded, so a stuck link cannot hold it.
        match tokio::time::timeout(SHUTDOWN_RUNS_WITHIN, stopping.shutdown()).await {
            Ok(Ok(())) => tracing::info!("runs closed for shutdown"),
            Ok(Err(e)) => tracing::warn!("closing the runs at shutdown: {e}"),
            Err(_) => tracing::warn!(
                "the runs were not closed within {SHUTDOWN_RUNS_WITHIN:?}; the next start marks them interrupted"
            ),
        }
        // The bench leaves the lab (its row expires now).
        let _ = beat_stop_tx.send(true);
        let _ = heartbeat.await;
        // Ends the event streams, which would otherwise hold the shutdown.
        let _ = closing_tx.send(true);
    };
    api::conn::serve(listener, app, shutdown).await;
    let _ = stop_tx.send(true);
    if let Some(task) = emulator {
        let _ = task.await;
    }
    Ok(())
}

/// The bearer token: none when not given; refused when empty or only
/// white space (nobody could present it), or with white space around it
/// (a client's `Bearer` value is trimmed).
pub fn checked_token(raw: Option<&str>) -> anyhow::Result<Option<String>> {
    match raw {
        None => Ok(None),
        Some(t) if t.trim().is_empty() => {
            bail!(
                "--token / ANKLE_DAEMON_TOKEN is empty or white space only: give a real token or none"
            )
        }
        Some(t) if t.trim() != t => {
            bail!("--token / ANKLE_DAEMON_TOKEN has white space around it: give the token alone")
        }
        Some(t) => Ok(Some(t.to_owned())),
    }
}

/// The extra arguments of the emulator child: `--emulate-plant FILE`
/// becomes its `--plant FILE` (passed on unread), then `--emulator-arg`s.
fn emulator_args(args: &ServeArgs) -> Vec<String> {
    let mut out = Vec::new();
    if let Some(plant) = &args.emulate_plant {
        out.push("--plant".to_owned());
        out.push(plant.display().to_string());
    }
    out.extend(args.emulator_args.iter().cloned());
    out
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
            extra_args: emulator_args(args),
        };
        tracing::info!(bin = %spec.bin.display(), speed = spec.speed.as_arg(), "starting the emulated bench");
        let (task, link) = supervise_emulator(spec, stop).await?;
        let target = match link {
            EmulatorLink::Pty(path) => LinkTarget::Serial {
                path: path.display().to_string(),
                baud: args.baud,
            },
            EmulatorLink::Tcp(addr) => LinkTarget::Tcp(addr.to_string()),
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

/// How long SIGTERM waits for the run manager to close the runs.
const SHUTDOWN_RUNS_WITHIN: std::time::Duration = std::time::Duration::from_secs(5);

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
