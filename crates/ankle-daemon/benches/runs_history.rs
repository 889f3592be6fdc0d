//! `GET /runs` with a history of 10 000 runs: what the console's runs view
//! costs, and where the time goes.
//!
//! One run is recorded through the store as the daemon records it (a
//! multi-PMA run's real metrics, measurements and event log), then copied
//! in SQL into 10 000 runs over four profiles, three end states, two
//! verdicts and two benches. Printed, median and worst of `REPS` (20):
//!
//! * the store's steps ([`Store::list_runs_timed`]): count, the page's ids,
//!   its rows, their event summaries; and the page's JSON;
//! * the whole request through the daemon's router in process (guards,
//!   handler, JSON), for the console's queries: the first page, a deep page,
//!   and filtered pages.
//!
//! `cargo bench -p ankle-daemon --bench runs_history` (release), or
//! `cargo bench -p ankle-daemon --bench runs_history --profile dev` (the
//! debug build the tests and the console's figures use: the slower one).
//! Env: `RUNS` (10000), `REPS` (20).

use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

use ankle_daemon::api::{Access, AppState, Exposure, SiteGuard, Token};
use ankle_daemon::link::{LinkTarget, spawn_link};
use ankle_daemon::record::{
    Measurement, RunEvent, RunEventKind, RunMetricsView, RunRequest, RunState, Verdict,
};
use ankle_daemon::runs::manager::{Planning, spawn_manager};
use ankle_daemon::runs::plan::{PlanOptions, ProfileCatalog};
use ankle_daemon::store::disk::DiskGuard;
use ankle_daemon::store::run_filter::{ListTimings, RunFilter};
use ankle_daemon::store::{NewRun, RunOutcome, Store};
use axum::body::Body;
use axum::http::{Request, StatusCode, header};
use http_body_util::BodyExt;
use sqlx::{Connection, Row};
use tokio::sync::{broadcast, mpsc, watch};
use tower::ServiceExt;

/// A multi-PMA step run's request, metrics and measurements, as the daemon
/// stored them.
const REQUEST: &str = r#"{"profile":"multi-pma-4","trajectory":{"kind":"step","from_deg":0.0,"to_deg":10.0,"at_s":0.2,"duration_s":1.0},"load_kg":3.0,"seed":1,"gains":"experiment","controller":"paper"}"#;
const METRICS: &str = r#"{"samples":1000,"duration_s":0.999,"rmse_deg":3.587552531740823,"err_min_deg":0.0,"err_max_deg":10.0,"stall_intervals_s":[[0.0,0.25]],"stall_time_s":0.25,"stall_criteria":{"window_s":0.1,"halt_speed_deg_per_s":2.0,"merge_gap_s":0.1,"min_duration_s":0.2,"min_error_deg":1.5},"recruitment_histogram":{"side_a":[0,300,100,100,500],"side_b":[0,400,600,0,0]},"recruitment_timeline":[{"start_s":0.0,"end_s":0.25,"n_a":1,"n_b":1},{"start_s":0.25,"end_s":0.3,"n_a":2,"n_b":1},{"start_s":0.3,"end_s":0.35,"n_a":3,"n_b":2},{"start_s":0.35,"end_s":0.39999999999999997,"n_a":4,"n_b":2},{"start_s":0.39999999999999997,"end_s":0.44999999999999996,"n_a":1,"n_b":1},{"start_s":0.44999999999999996,"end_s":0.5,"n_a":2,"n_b":1},{"start_s":0.5,"end_s":0.5499999999999999,"n_a":3,"n_b":2},{"start_s":0.5499999999999999,"end_s":0.999,"n_a":4,"n_b":2}],"sequence":{"missing_samples":0,"sequence_gaps":0,"out_of_order_samples":0},"air_g":0.567,"valve_switchings":104,"valve_switchings_per_s":104.10410410410411,"corrupted_frames":0,"dropped_frames":0,"mcu_reported_samples":1000,"accounting":{"received_frames":1000,"samples":1000,"duplicate_samples":0,"reordered_samples":0,"late_samples":0,"missing_samples":0,"surplus_samples":0,"rate_violations":0,"device_samples":1000}}"#;
const MEASUREMENTS: &str = r#"[{"name":"corrupted_frames","value":0.0,"max":0.0,"outcome":"pass"},{"name":"dropped_frames","value":0.0,"outcome":"pass"},{"name":"duplicate_samples","value":0.0,"outcome":"pass"},{"name":"err_max_deg","value":10.0,"outcome":"pass"},{"name":"err_min_deg","value":0.0,"outcome":"pass"},{"name":"missing_samples","value":0.0,"max":0.0,"outcome":"pass"},{"name":"rate_violations","value":0.0,"max":0.0,"outcome":"pass"},{"name":"reordered_samples","value":0.0,"outcome":"pass"},{"name":"rmse_deg","value":3.587552531740823,"outcome":"pass"},{"name":"samples","value":1000.0,"min":1.0,"outcome":"pass"},{"name":"stall_time_s","value":0.25,"outcome":"pass"},{"name":"surplus_samples","value":0.0,"max":0.0,"outcome":"pass"}]"#;
const EVENTS: &[(&str, Option<u64>, RunEventKind, &str)] = &[
    (
        "2026-12-21T14:08:58.645Z",
        None,
        RunEventKind::Run,
        "started on the bench",
    ),
    (
        "2026-12-21T14:08:58.652Z",
        None,
        RunEventKind::State,
        "MCU state Armed (HostCommand)",
    ),
    (
        "2026-12-21T14:08:58.652Z",
        None,
        RunEventKind::State,
        "MCU state Running (HostCommand)",
    ),
    (
        "2026-12-21T14:08:58.687Z",
        Some(6_399_000),
        RunEventKind::State,
        "MCU state Armed (TrajectoryDone)",
    ),
    (
        "2026-12-21T14:08:58.687Z",
        Some(6_399_000),
        RunEventKind::Run,
        "run finished: TrajectoryDone, 1000 samples sent",
    ),
];

fn env_or(name: &str, default: usize) -> usize {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

/// "median M ms, worst W ms" of `xs`.
fn summary(xs: &mut [Duration]) -> String {
    xs.sort();
    let median = xs[(xs.len() - 1) / 2];
    let worst = xs[xs.len() - 1];
    format!("median {:7.2} ms, worst {:7.2} ms", ms(median), ms(worst))
}

/// Record one run as the daemon does, then copy it into `runs` runs.
async fn history(store: &Store, db_file: &Path, runs: usize) -> anyhow::Result<()> {
    let request: RunRequest = serde_json::from_str(REQUEST)?;
    let id = store
        .insert_run(NewRun {
            request: &request,
            bench_id: Some("bench-1"),
            suite_id: None,
        })
        .await?;
    store.set_running(id, "2026-12-21T14:08:58.640Z").await?;
    for (at, bench_time_us, kind, text) in EVENTS {
        store
            .append_event(
                id,
                &RunEvent {
                    at: (*at).into(),
                    bench_time_us: *bench_time_us,
                    kind: *kind,
                    text: (*text).into(),
                },
            )
            .await?;
    }
    let metrics: RunMetricsView = serde_json::from_str(METRICS)?;
    let measurements: Vec<Measurement> = serde_json::from_str(MEASUREMENTS)?;
    store
        .finish_run(
            id,
            &RunOutcome {
                state: RunState::Completed,
                metrics,
                measurements,
                verdict: Verdict::Pass,
                reason: None,
            },
        )
        .await?;
    // The copies, in one transaction of our own connection to the file.
    let url = format!("sqlite://{}", db_file.display());
    let mut conn = sqlx::SqliteConnection::connect(&url).await?;
    let columns: Vec<String> = sqlx::query("SELECT name FROM pragma_table_info('runs')")
        .fetch_all(&mut conn)
        .await?
        .iter()
        .map(|r| r.try_get::<String, _>(0))
        .collect::<Result<_, _>>()?;
    let varied = |c: &str| -> String {
        match c {
            "profile" => "CASE n.i % 4 WHEN 0 THEN 'multi-pma-4' WHEN 1 THEN 'multi-pma-2' \
                          WHEN 2 THEN 'd-pma' ELSE 's-pma' END"
                .into(),
            "state" => {
                "CASE n.i % 10 WHEN 0 THEN 'failed' WHEN 1 THEN 'aborted' ELSE 'completed' END"
                    .into()
            }
            "verdict" => "CASE n.i % 3 WHEN 0 THEN 'fail' ELSE 'pass' END".into(),
            "bench_id" => "CASE n.i % 2 WHEN 0 THEN 'bench-1' ELSE 'bench-2' END".into(),
            other => format!("r.{other}"),
        }
    };
    let copied: Vec<&String> = columns.iter().filter(|c| *c != "id").collect();
    let sql = format!(
        "WITH RECURSIVE n(i) AS (SELECT 1 UNION ALL SELECT i + 1 FROM n WHERE i < {})
         INSERT INTO runs ({}) SELECT {} FROM runs r, n WHERE r.id = {id}",
        runs.saturating_sub(1),
        copied
            .iter()
            .map(|c| c.as_str())
            .collect::<Vec<_>>()
            .join(", "),
        copied
            .iter()
            .map(|c| varied(c))
            .collect::<Vec<_>>()
            .join(", "),
    );
    let mut tx = conn.begin().await?;
    sqlx::query(&sql).execute(&mut *tx).await?;
    sqlx::query(&format!(
        "INSERT INTO run_events (run_id, at, bench_time_us, kind, text)
         SELECT r.id, e.at, e.bench_time_us, e.kind, e.text
         FROM runs r JOIN run_events e ON e.run_id = {id} WHERE r.id <> {id} ORDER BY r.id, e.id"
    ))
    .execute(&mut *tx)
    .await?;
    tx.commit().await?;
    Ok(())
}

/// The daemon's router over `store` (the bench link points at a closed
/// port: no bench needed to list runs).
fn router(store: Arc<Store>, dir: &Path) -> anyhow::Result<axum::Router> {
    let (link_tx, link_rx) = mpsc::channel(16);
    let link = spawn_link(LinkTarget::Tcp("127.0.0.1:9".into()), link_tx);
    let (bus, _) = broadcast::channel(16);
    let disk = Arc::new(DiskGuard::new(dir, 0));
    let profiles_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../bench-configs");
    let profiles = Arc::new(ProfileCatalog::load_dir(&profiles_dir)?);
    let plan_options = Arc::new(PlanOptions::default());
    let manager = spawn_manager(
        store.clone(),
        link.clone(),
        link_rx,
        bus.clone(),
        Vec::new(),
        disk.clone(),
        Planning {
            profiles: profiles.clone(),
            options: plan_options.clone(),
            serves: profiles.names().into_iter().map(str::to_owned).collect(),
        },
    );
    let (closing_tx, closing) = watch::channel(false);
    std::mem::forget(closing_tx);
    let state = AppState {
        store: store.clone(),
        manager,
        link,
        profiles,
        plan_options,
        bus,
        closing,
        disk,
        twin: Arc::new(ankle_daemon::twin::TwinConfig {
            store,
            profiles_dir,
            emulator_bin: None,
        }),
    };
    let exposure = Exposure {
        access: Access {
            token: Token(None),
            protect_reads: false,
        },
        guard: SiteGuard::new("127.0.0.1:8080".parse()?, &[], &[]),
    };
    Ok(ankle_daemon::api::router(state, exposure))
}

#[tokio::main]
async fn main() -> anyhow::Result<()> {
    let runs = env_or("RUNS", 10_000);
    let reps = env_or("REPS", 20).max(1);
    let dir = tempfile::tempdir()?;
    let store = Arc::new(Store::open_sqlite(dir.path(), "bench-1").await?);
    let t0 = Instant::now();
    history(&store, &dir.path().join("ankle.sqlite3"), runs).await?;
    println!(
        "runs_history: {runs} runs recorded in {:.1} s; {reps} repetitions each",
        t0.elapsed().as_secs_f64()
    );

    let filtered = RunFilter {
        profile: Some("multi-pma-4".into()),
        state: Some(RunState::Completed),
        ..RunFilter::default()
    };
    let cases: [(&str, RunFilter, u64); 4] = [
        ("all runs, page 1", RunFilter::default(), 1),
        ("all runs, page 250 (the oldest)", RunFilter::default(), 250),
        ("profile+state, page 50", filtered, 50),
        (
            "bench+verdict, page 100",
            RunFilter {
                bench: Some("bench-2".into()),
                verdict: Some(Verdict::Pass),
                ..RunFilter::default()
            },
            100,
        ),
    ];
    println!("store, per step (per_page 20):");
    for (name, filter, page) in &cases {
        let mut steps: [Vec<Duration>; 6] = Default::default();
        let mut bytes = 0;
        for _ in 0..reps {
            let t = Instant::now();
            let (
                list,
                ListTimings {
                    acquire,
                    count,
                    ids,
                    rows,
                    events,
                },
            ) = store.list_runs_timed(filter, *page, 20).await?;
            let listed = t.elapsed();
            let t = Instant::now();
            bytes = serde_json::to_vec(&list)?.len();
            let json = t.elapsed();
            assert_eq!(list.runs.len(), 20, "{name}: a full page");
            for (slot, d) in
                steps
                    .iter_mut()
                    .zip([acquire + count, ids, rows, events, json, listed + json])
            {
                slot.push(d);
            }
        }
        let [count, ids, rows, events, json, total] = &mut steps;
        println!("  {name}:");
        println!("    count           {}", summary(count));
        println!("    page ids        {}", summary(ids));
        println!("    rows            {}", summary(rows));
        println!("    event summaries {}", summary(events));
        println!("    JSON ({bytes} B) {}", summary(json));
        println!("    total           {}", summary(total));
    }

    let app = router(store.clone(), dir.path())?;
    println!("GET /api/v1/runs through the router (guards, handler, JSON):");
    for query in [
        "per_page=20",
        "page=250&per_page=20",
        "page=50&per_page=20&profile=multi-pma-4&state=completed",
        "state=running&per_page=50",
        "state=queued&per_page=50",
    ] {
        let mut times = Vec::with_capacity(reps);
        for _ in 0..reps {
            let request = Request::builder()
                .uri(format!("/api/v1/runs?{query}"))
                .header(header::HOST, "127.0.0.1:8080")
                .body(Body::empty())?;
            let t = Instant::now();
            let response = app.clone().oneshot(request).await?;
            let status = response.status();
            let body = response.into_body().collect().await?.to_bytes();
            times.push(t.elapsed());
            anyhow::ensure!(status == StatusCode::OK, "{query}: {status}");
            anyhow::ensure!(!body.is_empty());
        }
        println!("  ?{query:58} {}", summary(&mut times));
    }
    Ok(())
}
