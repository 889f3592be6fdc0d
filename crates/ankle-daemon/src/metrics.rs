//! `GET /metrics`: the daemon in Prometheus text format, for a lab's
//! Prometheus and Grafana (`metrics` facade, `metrics-exporter-prometheus`
//! renderer).
//!
//! Two kinds of figures:
//! * **counted where they happen** (lock-free handles, so the link thread
//!   may count without waiting on anyone): HTTP requests by method, matched
//!   route and status with latency histograms ([`track_http`]), heartbeat
//!   gaps ([`heartbeat_gap`]), ingested samples ([`samples_ingested`],
//!   `rate()` of it is the ingest rate in samples/s), runs finished by state
//!   and verdict ([`run_finished`]);
//! * **read at scrape time** from what the daemon already publishes: the
//!   link's state and totals (bytes, frames, errors by kind), runs in the
//!   store by bench, state and verdict, the queue depth, the store's pool.
//!
//! Every name starts `ankle_`; units are in the names (`_seconds`,
//! `_bytes`), counters end `_total`.

use std::sync::OnceLock;
use std::time::{Duration, Instant};

use axum::extract::{MatchedPath, Request, State};
use axum::http::header;
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use metrics::{Counter, Histogram, counter, gauge, histogram};
use metrics_exporter_prometheus::{Matcher, PrometheusBuilder, PrometheusHandle};
use sqlx::Row;

use crate::api::AppState;
use crate::api::error::ApiError;
use crate::link::LinkState;

/// HTTP requests: `method`, `route` (the matched route template, or
/// `unmatched`), `status`.
pub const HTTP_REQUESTS: &str = "ankle_http_requests_total";
/// Time to the response head, by `method` and `route` (a stream's body,
/// e.g. `/events`, is not included).
pub const HTTP_DURATION: &str = "ankle_http_request_duration_seconds";
/// Gap between consecutive heartbeats the link sent (period 10 ms).
pub const HEARTBEAT_GAP: &str = "ankle_link_heartbeat_gap_seconds";
/// Telemetry samples taken into a run.
pub const SAMPLES_INGESTED: &str = "ankle_ingest_samples_total";
/// Runs this daemon finished, by `state` and `verdict`.
pub const RUNS_FINISHED: &str = "ankle_runs_finished_total";

const HTTP_BUCKETS_S: &[f64] = &[
    0.000_5, 0.001, 0.002_5, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0, 30.0,
];
const HEARTBEAT_BUCKETS_S: &[f64] = &[
    0.005, 0.008, 0.009, 0.010, 0.011, 0.012, 0.015, 0.02, 0.03, 0.05, 0.09, 0.2, 0.5, 1.0,
];
/// How often histogram samples are folded in when nobody scrapes (bounds
/// the memory of an unscraped daemon).
const UPKEEP_EVERY: Duration = Duration::from_secs(5);

struct Installed {
    handle: PrometheusHandle,
    heartbeat_gap: Histogram,
    samples: Counter,
}

static INSTALLED: OnceLock<Option<Installed>> = OnceLock::new();

/// Install the recorder (once per process; later calls are no-ops) and
/// start its upkeep on the current runtime. `false` when another recorder
/// was installed first (then `/metrics` answers 503).
pub fn install() -> bool {
    let installed = INSTALLED.get_or_init(|| {
        let builder = PrometheusBuilder::new()
            .set_buckets_for_metric(Matcher::Full(HTTP_DURATION.into()), HTTP_BUCKETS_S)
            .and_then(|b| {
                b.set_buckets_for_metric(Matcher::Full(HEARTBEAT_GAP.into()), HEARTBEAT_BUCKETS_S)
            })
            .ok()?;
        let handle = builder.install_recorder().ok()?;
        describe();
        Some(Installed {
            handle,
            heartbeat_gap: histogram!(HEARTBEAT_GAP),
            samples: counter!(SAMPLES_INGESTED),
        })
    });
    if let Some(i) = installed
        && let Ok(runtime) = tokio::runtime::Handle::try_current()
    {
        static UPKEEP: OnceLock<()> = OnceLock::new();
        UPKEEP.get_or_init(|| {
            let handle = i.handle.clone();
            runtime.spawn(async move {
                let mut every = tokio::time::interval(UPKEEP_EVERY);
                loop {
                    every.tick().await;
                    handle.run_upkeep();
                }
            });
        });
    }
    installed.is_some()
}

fn describe() {
    use metrics::{describe_counter, describe_gauge, describe_histogram};
    describe_counter!(
        HTTP_REQUESTS,
        "HTTP requests by method, matched route and status"
    );
    describe_histogram!(
        HTTP_DURATION,
        "Seconds from the request to its response head"
    );
    describe_histogram!(
        HEARTBEAT_GAP,
        "Seconds between consecutive heartbeats sent to the MCU"
    );
    describe_counter!(SAMPLES_INGESTED, "Telemetry samples taken into a run");
    describe_counter!(
        RUNS_FINISHED,
        "Runs this daemon finished, by state and verdict"
    );
    describe_gauge!(
        "ankle_link_up",
        "1 when the bench MCU is connected and answering"
    );
    describe_gauge!(
        "ankle_link_state",
        "1 for the link's current state (label state)"
    );
    describe_counter!("ankle_link_rx_bytes_total", "Bytes received from the MCU");
    describe_counter!("ankle_link_tx_bytes_total", "Bytes sent to the MCU");
    describe_counter!(
        "ankle_link_rx_frames_total",
        "Good frames received from the MCU"
    );
    describe_counter!("ankle_link_tx_frames_total", "Frames sent to the MCU");
    describe_counter!(
        "ankle_link_frame_errors_total",
        "Frames rejected, by kind (crc, cobs, other)"
    );
    describe_counter!(
        "ankle_link_seq_gaps_total",
        "Places where the MCU's envelope sequence skipped"
    );
    describe_counter!(
        "ankle_link_frames_missing_total",
        "Frames missing by the envelope sequence"
    );
    describe_counter!(
        "ankle_link_protocol_violations_total",
        "Messages the MCU should not have sent"
    );
    describe_counter!("ankle_link_connects_total", "Sessions established");
    describe_gauge!(
        "ankle_link_heartbeat_worst_gap_seconds",
        "Worst heartbeat gap of the session"
    );
    describe_gauge!(
        "ankle_runs",
        "Runs in the store, by bench, state and verdict"
    );
    describe_gauge!("ankle_run_queue_depth", "Queued runs this bench may take");
    describe_gauge!(
        "ankle_store_pool_connections",
        "Store pool connections, by state (idle, in_use)"
    );
    describe_gauge!(
        "ankle_store_pool_max_connections",
        "Most connections of the store pool"
    );
}

/// The link sent a heartbeat `gap` after the previous one.
pub fn heartbeat_gap(gap: Duration) {
    if let Some(Some(i)) = INSTALLED.get() {
        i.heartbeat_gap.record(gap.as_secs_f64());
    }
}

/// `n` telemetry samples were taken into a run.
pub fn samples_ingested(n: u64) {
    if let Some(Some(i)) = INSTALLED.get() {
        i.samples.increment(n);
    }
}

/// A run ended in `state` with `verdict` (`none` when it has none).
pub fn run_finished(state: &'static str, verdict: &'static str) {
    counter!(RUNS_FINISHED, "state" => state, "verdict" => verdict).increment(1);
}

/// Middleware: count every request by method, matched route and status,
/// and time it to its response head.
pub async fn track_http(request: Request, next: Next) -> Response {
    let method = request.method().as_str().to_owned();
    let route = request
        .extensions()
        .get::<MatchedPath>()
        .map_or_else(|| "unmatched".to_owned(), |p| p.as_str().to_owned());
    let started = Instant::now();
    let response = next.run(request).await;
    let status = response.status().as_u16().to_string();
    histogram!(HTTP_DURATION, "method" => method.clone(), "route" => route.clone())
        .record(started.elapsed().as_secs_f64());
    counter!(HTTP_REQUESTS, "method" => method, "route" => route, "status" => status).increment(1);
    response
}

fn link_state_name(state: LinkState) -> &'static str {
    match state {
        LinkState::Disconnected => "disconnected",
        LinkState::Connecting => "connecting",
        LinkState::Connected => "connected",
        LinkState::Stale => "stale",
    }
}

/// Set the figures read at scrape time.
async fn read_state(s: &AppState) -> Result<(), ApiError> {
    let bench = s.store.bench_id().to_owned();
    let health = s.link.health();
    gauge!("ankle_link_up", "bench" => bench.clone())
        .set(f64::from(u8::from(health.state.is_connected())));
    for state in [
        LinkState::Disconnected,
        LinkState::Connecting,
        LinkState::Connected,
        LinkState::Stale,
    ] {
        gauge!("ankle_link_state", "bench" => bench.clone(), "state" => link_state_name(state))
            .set(f64::from(u8::from(health.state == state)));
    }
    let c = &health.counters;
    let totals: [(&'static str, u64); 8] = [
        ("ankle_link_rx_bytes_total", c.rx_bytes),
        ("ankle_link_tx_bytes_total", c.tx_bytes),
        ("ankle_link_rx_frames_total", c.rx_frames),
        ("ankle_link_tx_frames_total", c.tx_frames),
        ("ankle_link_seq_gaps_total", c.seq_gaps),
        ("ankle_link_frames_missing_total", c.frames_missing),
        (
            "ankle_link_protocol_violations_total",
            c.protocol_violations,
        ),
        ("ankle_link_connects_total", health.connects),
    ];
    for (name, value) in totals {
        counter!(name, "bench" => bench.clone()).absolute(value);
    }
    for (kind, value) in [
        ("crc", c.crc_errors),
        ("cobs", c.cobs_errors),
        ("other", c.other_frame_errors),
    ] {
        counter!("ankle_link_frame_errors_total", "bench" => bench.clone(), "kind" => kind)
            .absolute(value);
    }
    gauge!("ankle_link_heartbeat_worst_gap_seconds", "bench" => bench.clone())
        .set(health.heartbeat_worst_gap_us as f64 * 1e-6);

    let rows = sqlx::query(
        "SELECT COALESCE(bench_id, ''), state, COALESCE(verdict, 'none'), COUNT(*) FROM runs
         GROUP BY bench_id, state, verdict",
    )
    .fetch_all(s.store.pool())
    .await
    .map_err(|e| ApiError::Internal(format!("metrics: counting runs: {e}")))?;
    let mut queued_here = 0i64;
    for r in rows {
        let get = |e: sqlx::Error| ApiError::Internal(format!("metrics: counting runs: {e}"));
        let run_bench: String = r.try_get(0).map_err(get)?;
        let state: String = r.try_get(1).map_err(get)?;
        let verdict: String = r.try_get(2).map_err(get)?;
        let n: i64 = r.try_get(3).map_err(get)?;
        if state == "queued" && (run_bench.is_empty() || run_bench == bench) {
            queued_here += n;
        }
        gauge!("ankle_runs", "bench" => run_bench, "state" => state, "verdict" => verdict)
            .set(n as f64);
    }
    gauge!("ankle_run_queue_depth", "bench" => bench).set(queued_here as f64);

    let pool = s.store.pool();
    let idle = pool.num_idle() as f64;
    gauge!("ankle_store_pool_connections", "state" => "idle").set(idle);
    gauge!("ankle_store_pool_connections", "state" => "in_use").set(f64::from(pool.size()) - idle);
    gauge!("ankle_store_pool_max_connections").set(f64::from(pool.options().get_max_connections()));
    Ok(())
}

/// `GET /metrics`: Prometheus text format 0.0.4.
pub async fn scrape(State(s): State<AppState>) -> Result<Response, ApiError> {
    let Some(Some(installed)) = INSTALLED.get() else {
        return Err(ApiError::Internal(
            "the metrics recorder is not installed".into(),
        ));
    };
    read_state(&s).await?;
    Ok((
        [(
            header::CONTENT_TYPE,
            "text/plain; version=0.0.4; charset=utf-8",
        )],
        installed.handle.render(),
    )
        .into_response())
}
