//! The router in-process (`tower::ServiceExt::oneshot`): the guards, the
//! limits and the extractors' refusals, each a JSON error. The bench link
//! points at a closed port (never connects), so nothing here needs a bench.

use std::sync::Arc;

use axum::Router;
use axum::body::Body;
use axum::http::{Request, StatusCode, header};
use http_body_util::BodyExt;
use serde_json::{Value, json};
use tokio::sync::{broadcast, mpsc, watch};
use tower::ServiceExt;

use super::{Access, AppState, Exposure, MAX_BODY_BYTES, SiteGuard, Token};
use crate::link::{LinkTarget, spawn_link};
use crate::runs::manager::{Planning, spawn_manager};
use crate::runs::plan::{PlanOptions, ProfileCatalog};
use crate::store::disk::DiskGuard;
use crate::store::testdb::{TestDb, test_dbs};
use crate::store::{Backend, Store};

struct Fixture {
    app: Router,
    store: Arc<Store>,
    _dir: tempfile::TempDir,
    _closing: watch::Sender<bool>,
}

async fn fixture_with(token: Option<&str>, protect_reads: bool, min_free_mb: u64) -> Fixture {
    fixture_on(None, token, protect_reads, min_free_mb).await
}

/// The router over the database `db` (`None`: SQLite in the fixture's directory).
async fn fixture_on(
    db: Option<&str>,
    token: Option<&str>,
    protect_reads: bool,
    min_free_mb: u64,
) -> Fixture {
    let dir = tempfile::tempdir().expect("temp dir");
    let store = match db {
        Some(url) => Store::open(url, dir.path(), "test-bench").await,
        None => Store::open_sqlite(dir.path(), "test-bench").await,
    };
    let store = Arc::new(store.expect("store"));
    let (link_tx, link_rx) = mpsc::channel(16);
    // Port 9 (discard) on loopback: nothing listens, the link never connects.
    let link = spawn_link(LinkTarget::Tcp("127.0.0.1:9".into()), link_tx);
    let (bus, _) = broadcast::channel(16);
    let disk = Arc::new(DiskGuard::new(dir.path(), min_free_mb));
    let profiles = Arc::new(
        ProfileCatalog::load_dir(
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../bench-configs"),
        )
        .expect("profiles"),
    );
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
    let state = AppState {
        store: store.clone(),
        manager,
        link,
        profiles,
        plan_options,
        bus,
        closing,
        disk,
        twin: Arc::new(crate::twin::TwinConfig {
            store: store.clone(),
            profiles_dir: std::path::PathBuf::from("bench-configs"),
            emulator_bin: None,
        }),
    };
    let exposure = Exposure {
        access: Access {
            token: Token(token.map(Into::into)),
            protect_reads,
        },
        guard: SiteGuard::new(
            "127.0.0.1:8080".parse().expect("addr"),
            &["bench.lab".into()],
            &["http://dash.lab".into()],
        ),
    };
    Fixture {
        // The daemon's whole service: the API and the console's routes.
        app: super::router_with(
            state,
            exposure,
            crate::console::routes(),
            crate::viewer::proxy_routes(None),
        ),
        store,
        _dir: dir,
        _closing: closing_tx,
    }
}

async fn fixture() -> Fixture {
    fixture_with(None, false, 0).await
}

fn request(method: &str, uri: &str) -> axum::http::request::Builder {
    Request::builder()
        .method(method)
        .uri(uri)
        .header(header::HOST, "127.0.0.1:8080")
}

async fn send(app: &Router, req: Request<Body>) -> (StatusCode, Option<String>, Value) {
    let response = app.clone().oneshot(req).await.expect("infallible");
    let status = response.status();
    let content_type = response
        .headers()
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .map(str::to_owned);
    let bytes = response
        .into_body()
        .collect()
        .await
        .expect("body")
        .to_bytes();
    let body = serde_json::from_slice(&bytes).unwrap_or(Value::Null);
    (status, content_type, body)
}

fn post_json(uri: &str, body: impl Into<Body>) -> Request<Body> {
    request("POST", uri)
        .header(header::CONTENT_TYPE, "application/json")
        .body(body.into())
        .expect("request")
}

fn sine(duration_s: f64) -> Value {
    json!({"profile": "multi-pma-4", "trajectory":
        {"kind": "sine", "amplitude_deg": 20, "omega_rad_s": 1, "duration_s": duration_s}})
}

#[track_caller]
fn assert_error(got: &(StatusCode, Option<String>, Value), status: StatusCode, code: &str) {
    assert_eq!(got.0, status, "{:?}", got.2);
    assert!(
        got.1
            .as_deref()
            .is_some_and(|c| c.starts_with("application/json")),
        "JSON error: {got:?}"
    );
    assert_eq!(got.2["error"], code, "{:?}", got.2);
    assert!(got.2["message"].as_str().is_some_and(|m| !m.is_empty()));
}

#[tokio::test]
async fn a_cross_site_simple_request_cannot_press_the_estop() {
    let f = fixture().await;
    // The curl of the report: text/plain from a foreign origin.
    let req = request("POST", "/api/v1/estop")
        .header(header::ORIGIN, "http://evil.example")
        .header(header::CONTENT_TYPE, "text/plain")
        .body(Body::from("x"))
        .expect("request");
    assert_error(
        &send(&f.app, req).await,
        StatusCode::FORBIDDEN,
        "cross_origin",
    );
    // The same without Origin (a non-browser client) still is not JSON.
    let req = request("POST", "/api/v1/estop")
        .header(header::CONTENT_TYPE, "text/plain")
        .body(Body::from("x"))
        .expect("request");
    assert_error(
        &send(&f.app, req).await,
        StatusCode::UNSUPPORTED_MEDIA_TYPE,
        "unsupported_media_type",
    );
    // A form post of a run.
    let req = request("POST", "/api/v1/runs")
        .header(header::CONTENT_TYPE, "application/x-www-form-urlencoded")
        .body(Body::from(sine(2.0).to_string()))
        .expect("request");
    assert_error(
        &send(&f.app, req).await,
        StatusCode::UNSUPPORTED_MEDIA_TYPE,
        "unsupported_media_type",
    );
    // A run without any content type.
    let req = request("POST", "/api/v1/runs")
        .body(Body::from(sine(2.0).to_string()))
        .expect("request");
    assert_error(
        &send(&f.app, req).await,
        StatusCode::UNSUPPORTED_MEDIA_TYPE,
        "unsupported_media_type",
    );
    // A GET from a foreign origin, and Origin: null (sandboxed pages).
    for origin in ["http://evil.example", "null"] {
        let req = request("GET", "/api/v1/bench")
            .header(header::ORIGIN, origin)
            .body(Body::empty())
            .expect("request");
        assert_error(
            &send(&f.app, req).await,
            StatusCode::FORBIDDEN,
            "cross_origin",
        );
    }
}

#[tokio::test]
async fn allowed_and_own_origins_pass_and_only_they_get_cors() {
    let f = fixture().await;
    let req = request("GET", "/api/v1/health")
        .header(header::ORIGIN, "http://dash.lab")
        .body(Body::empty())
        .expect("request");
    let response = f.app.clone().oneshot(req).await.expect("infallible");
    assert_eq!(response.status(), StatusCode::OK);
    assert_eq!(
        response.headers().get(header::ACCESS_CONTROL_ALLOW_ORIGIN),
        Some(&"http://dash.lab".parse().expect("header"))
    );
    let req = request("GET", "/api/v1/health")
        .header(header::ORIGIN, "http://127.0.0.1:8080")
        .body(Body::empty())
        .expect("request");
    let response = f.app.clone().oneshot(req).await.expect("infallible");
    assert_eq!(response.status(), StatusCode::OK);
    assert!(
        response
            .headers()
            .get(header::ACCESS_CONTROL_ALLOW_ORIGIN)
            .is_none()
    );
}

#[tokio::test]
async fn a_rebound_host_is_misdirected() {
    let f = fixture().await;
    for host in ["evil.example", "evil.example:8080", "10.1.2.3:8080"] {
        let req = Request::builder()
            .method("POST")
            .uri("/api/v1/estop")
            .header(header::HOST, host)
            .body(Body::empty())
            .expect("request");
        assert_error(
            &send(&f.app, req).await,
            StatusCode::MISDIRECTED_REQUEST,
            "misdirected_host",
        );
    }
    for host in ["localhost:8080", "bench.lab", "[::1]:8080"] {
        let req = Request::builder()
            .uri("/api/v1/health")
            .header(header::HOST, host)
            .body(Body::empty())
            .expect("request");
        assert_eq!(send(&f.app, req).await.0, StatusCode::OK, "{host}");
    }
}

#[tokio::test]
async fn bodies_malformed_duplicated_or_invalid() {
    let f = fixture().await;
    assert_error(
        &send(&f.app, post_json("/api/v1/runs", "{\"profile\": ")).await,
        StatusCode::BAD_REQUEST,
        "malformed_json",
    );
    let dup = r#"{"profile":"multi-pma-4","profile":"s-pma","trajectory":{"kind":"sine","amplitude_deg":20,"omega_rad_s":1,"duration_s":2}}"#;
    assert_error(
        &send(&f.app, post_json("/api/v1/runs", dup)).await,
        StatusCode::BAD_REQUEST,
        "duplicate_key",
    );
    let cases = [
        (
            json!({"kind": "sine", "amplitude_deg": 20, "omega_rad_s": 1e300, "duration_s": 2}),
            "trajectory.omega_rad_s",
        ),
        (
            json!({"kind": "chirp", "amplitude_deg": 20, "f0_hz": 1, "f1_hz": 1e300, "duration_s": 2}),
            "trajectory.f1_hz",
        ),
        (
            json!({"kind": "ramp", "from_deg": 0, "to_deg": 10, "rate_deg_s": 1e300, "duration_s": 2}),
            "trajectory.rate_deg_s",
        ),
        (
            json!({"kind": "step", "from_deg": 0, "to_deg": 10, "at_s": 1e300, "duration_s": 2}),
            "trajectory.at_s",
        ),
        (
            json!({"kind": "sine", "amplitude_deg": 20, "omega_rad_s": 1, "duration_s": 5e-324}),
            "trajectory.duration_s",
        ),
        (
            json!({"kind": "sine", "amplitude_deg": 20, "omega_rad_s": 1, "duration_s": 601}),
            "trajectory.duration_s",
        ),
        (
            json!({"kind": "sine", "amplitude_deg": 20, "omega_rad_s": 1, "duration_s": 86400}),
            "trajectory.duration_s",
        ),
    ];
    for (trajectory, field) in cases {
        let body = json!({"profile": "multi-pma-4", "trajectory": trajectory});
        let got = send(&f.app, post_json("/api/v1/runs", body.to_string())).await;
        assert_error(&got, StatusCode::UNPROCESSABLE_ENTITY, "validation_failed");
        assert_eq!(got.2["field"], field, "{body}");
    }
    let leak = json!({"profile": "multi-pma-4", "trajectory": sine(2.0)["trajectory"],
        "faults": [{"at_s": 0, "fault": {"kind": "leaking_pma", "side": "a", "index": 0, "leak_orifice_mm": 1e300}}]});
    let got = send(&f.app, post_json("/api/v1/runs", leak.to_string())).await;
    assert_error(&got, StatusCode::UNPROCESSABLE_ENTITY, "validation_failed");
    assert_eq!(got.2["field"], "faults[0].fault.leak_orifice_mm");
    // A valid request is queued (the bench is not connected: it waits).
    let got = send(&f.app, post_json("/api/v1/runs", sine(2.0).to_string())).await;
    assert_eq!(got.0, StatusCode::CREATED, "{:?}", got.2);
}

#[tokio::test]
async fn the_largest_point_table_fits_and_a_larger_body_is_a_json_413() {
    let f = fixture().await;
    let points: Vec<Value> = (0..100_000)
        .map(|i| json!({"t_s": f64::from(i) * 0.001, "angle_deg": -12.345_678}))
        .collect();
    let body = json!({"profile": "multi-pma-4",
        "trajectory": {"kind": "points", "points": points, "duration_s": 100.0}})
    .to_string();
    assert!(body.len() < MAX_BODY_BYTES, "{} bytes", body.len());
    let got = send(&f.app, post_json("/api/v1/runs", body)).await;
    assert_eq!(got.0, StatusCode::CREATED, "{:?}", got.2);
    let too_big = format!("{{\"profile\":\"{}\"}}", "x".repeat(MAX_BODY_BYTES));
    assert_error(
        &send(&f.app, post_json("/api/v1/runs", too_big)).await,
        StatusCode::PAYLOAD_TOO_LARGE,
        "payload_too_large",
    );
}

#[tokio::test]
async fn ids_are_canonical_and_never_echoed() {
    let f = fixture().await;
    let long = "9".repeat(10_000);
    for id in ["+1", "01", "1.0", "-1", long.as_str()] {
        let got = send(
            &f.app,
            request("GET", &format!("/api/v1/runs/{id}"))
                .body(Body::empty())
                .expect("request"),
        )
        .await;
        assert_error(&got, StatusCode::NOT_FOUND, "not_found");
        assert!(
            !got.2["message"]
                .as_str()
                .unwrap_or_default()
                .contains("999")
        );
    }
    for q in [
        "page=0",
        "per_page=0",
        "per_page=201",
        "page=%2B1",
        "page=x",
    ] {
        let got = send(
            &f.app,
            request("GET", &format!("/api/v1/runs?{q}"))
                .body(Body::empty())
                .expect("request"),
        )
        .await;
        assert_error(&got, StatusCode::BAD_REQUEST, "bad_query");
    }
}

#[tokio::test]
async fn other_statuses_are_json_too() {
    let f = fixture().await;
    let got = send(
        &f.app,
        request("DELETE", "/api/v1/estop")
            .body(Body::empty())
            .expect("request"),
    )
    .await;
    assert_error(&got, StatusCode::METHOD_NOT_ALLOWED, "method_not_allowed");
    let got = send(
        &f.app,
        request("GET", "/api/v1/runs/1/recording.rrd")
            .body(Body::empty())
            .expect("request"),
    )
    .await;
    assert_error(&got, StatusCode::NOT_FOUND, "not_found");
}

#[tokio::test]
async fn the_token_guards_writes_and_with_protect_reads_everything_but_health() {
    let f = fixture_with(Some("s3cret"), false, 0).await;
    let estop = || {
        request("POST", "/api/v1/estop")
            .body(Body::empty())
            .expect("request")
    };
    assert_error(
        &send(&f.app, estop()).await,
        StatusCode::UNAUTHORIZED,
        "unauthorized",
    );
    let bench = || {
        request("GET", "/api/v1/bench")
            .body(Body::empty())
            .expect("request")
    };
    assert_eq!(send(&f.app, bench()).await.0, StatusCode::OK);

    let f = fixture_with(Some("s3cret"), true, 0).await;
    assert_error(
        &send(&f.app, bench()).await,
        StatusCode::UNAUTHORIZED,
        "unauthorized",
    );
    for path in ["/api/v1/runs", "/api/v1/events", "/api/v1/openapi.json"] {
        let got = send(
            &f.app,
            request("GET", path).body(Body::empty()).expect("request"),
        )
        .await;
        assert_error(&got, StatusCode::UNAUTHORIZED, "unauthorized");
    }
    let health = request("GET", "/api/v1/health")
        .body(Body::empty())
        .expect("request");
    assert_eq!(send(&f.app, health).await.0, StatusCode::OK);
    let with_token = request("GET", "/api/v1/bench")
        .header(header::AUTHORIZATION, "Bearer s3cret")
        .body(Body::empty())
        .expect("request");
    assert_eq!(send(&f.app, with_token).await.0, StatusCode::OK);
}

#[tokio::test]
async fn a_full_disk_refuses_runs_with_507() {
    let f = fixture_with(None, false, u64::MAX).await;
    let got = send(&f.app, post_json("/api/v1/runs", sine(2.0).to_string())).await;
    assert_error(&got, StatusCode::INSUFFICIENT_STORAGE, "disk_full");
}

#[tokio::test]
async fn the_openapi_document_states_the_bounds_the_daemon_enforces() {
    use crate::record::bounds;
    let f = fixture().await;
    let (_, _, doc) = send(
        &f.app,
        request("GET", "/api/v1/openapi.json")
            .body(Body::empty())
            .expect("request"),
    )
    .await;
    let schemas = &doc["components"]["schemas"];
    let sine = schemas["TrajectoryRequest"]["oneOf"]
        .as_array()
        .and_then(|v| {
            v.iter()
                .find(|s| s["properties"]["kind"]["enum"][0] == "sine")
        })
        .expect("sine variant")
        .clone();
    let p = &sine["properties"];
    assert_eq!(
        p["amplitude_deg"]["minimum"].as_f64(),
        Some(bounds::ANGLE_DEG.0)
    );
    assert_eq!(
        p["amplitude_deg"]["maximum"].as_f64(),
        Some(bounds::ANGLE_DEG.1)
    );
    assert_eq!(
        p["omega_rad_s"]["maximum"].as_f64(),
        Some(bounds::OMEGA_RAD_S.1)
    );
    assert_eq!(
        p["duration_s"]["minimum"].as_f64(),
        Some(bounds::DURATION_S.0)
    );
    assert_eq!(
        p["duration_s"]["maximum"].as_f64(),
        Some(bounds::DURATION_S.1)
    );
    assert_eq!(
        schemas["RunRequest"]["properties"]["load_kg"]["maximum"].as_f64(),
        Some(bounds::LOAD_KG.1)
    );
    // The bounds the first schemathesis run found missing: an empty point
    // table, control characters in a lease holder, the same inside a suite.
    let points = schemas["TrajectoryRequest"]["oneOf"]
        .as_array()
        .and_then(|v| {
            v.iter()
                .find(|s| s["properties"]["kind"]["enum"][0] == "points")
        })
        .expect("points variant");
    assert_eq!(points["properties"]["points"]["minItems"], 1, "{points}");
    let holder = &schemas["LeaseRequest"]["properties"]["holder"];
    assert_eq!(
        holder["pattern"],
        super::bounds::NO_CONTROL_PATTERN,
        "{holder}"
    );
    assert_eq!(holder["minLength"], 1);
    assert_eq!(
        schemas["LeaseRequest"]["properties"]["duration_s"]["maximum"],
        super::bounds::MAX_LEASE_S
    );
    assert_eq!(schemas["SuiteRequest"]["properties"]["runs"]["minItems"], 1);
    assert_eq!(
        schemas["RunRequest"]["properties"]["gains"]["enum"],
        json!(["experiment", "simulation"])
    );
    assert_eq!(
        schemas["Controller"]["enum"],
        json!(["paper", "model"]),
        "{}",
        schemas["Controller"]
    );
    let profiles = &schemas["RunRequest"]["properties"]["profile"]["enum"];
    assert!(
        profiles
            .as_array()
            .is_some_and(|p| p.contains(&json!("multi-pma-4"))),
        "{profiles}"
    );
    let get_run = &doc["paths"]["/api/v1/runs/{id}"]["get"]["responses"];
    for code in ["200", "401", "403", "404", "408", "421", "500"] {
        assert!(
            get_run.get(code).is_some(),
            "GET /runs/{{id}} documents {code}"
        );
    }
}

fn json_request(method: &str, uri: &str, body: &Value) -> Request<Body> {
    request(method, uri)
        .header(header::CONTENT_TYPE, "application/json")
        .body(Body::from(body.to_string()))
        .expect("request")
}

fn get(uri: &str) -> Request<Body> {
    request("GET", uri).body(Body::empty()).expect("request")
}

async fn beat(store: &Store) {
    store
        .beat(&crate::store::lab::Heartbeat {
            profile: "multi-pma-4,s-pma".into(),
            firmware: None,
            state: "unknown".into(),
            link: "disconnected".into(),
            api_url: "http://127.0.0.1:8080".into(),
            current_run: None,
        })
        .await
        .expect("beat");
}

#[tokio::test]
async fn leases_refuse_other_submitters_with_409_naming_the_holder() {
    for db in test_dbs().await {
        leases_on(&db).await;
    }
}

async fn leases_on(db: &TestDb) {
    let f = fixture_on(Some(&db.url), None, false, 0).await;
    beat(&f.store).await;
    let (status, _, benches) = send(&f.app, get("/api/v1/benches")).await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(benches["benches"][0]["id"], "test-bench");
    assert_eq!(benches["benches"][0]["alive"], true);
    assert_eq!(benches["benches"][0]["lease"], Value::Null);
    let lease = json!({"holder": "alice", "why": "calibration", "duration_s": 3600});
    let uri = "/api/v1/benches/test-bench/lease";
    let got = send(&f.app, json_request("POST", uri, &lease)).await;
    assert_eq!(got.0, StatusCode::CREATED, "{:?}", got.2);
    assert_eq!(got.2["holder"], "alice");
    let got = send(&f.app, json_request("POST", uri, &lease)).await;
    assert_eq!(got.0, StatusCode::OK, "renewed: {:?}", got.2);
    let bob = json!({"holder": "bob", "duration_s": 60});
    let got = send(&f.app, json_request("POST", uri, &bob)).await;
    assert_error(&got, StatusCode::CONFLICT, "conflict");
    assert!(
        got.2["message"].as_str().is_some_and(|m| m
            .starts_with("bench test-bench is leased by alice until ")
            && m.ends_with("(calibration)")),
        "{:?}",
        got.2
    );
    // Runs: bob's (and an anonymous one) refused, alice's queued.
    let mut run = sine(2.0);
    run["submitted_by"] = json!("bob");
    run["bench"] = json!("test-bench");
    let got = send(&f.app, post_json("/api/v1/runs", run.to_string())).await;
    assert_error(&got, StatusCode::CONFLICT, "conflict");
    let got = send(&f.app, post_json("/api/v1/runs", sine(2.0).to_string())).await;
    match db.backend {
        // One bench: the run is this (leased) bench's.
        Backend::Sqlite => assert_error(&got, StatusCode::CONFLICT, "conflict"),
        // The lab queue: queued; no leased bench will take it.
        Backend::Postgres => assert_eq!(got.0, StatusCode::CREATED, "{:?}", got.2),
    }
    run["submitted_by"] = json!("alice");
    let got = send(&f.app, post_json("/api/v1/runs", run.to_string())).await;
    assert_eq!(got.0, StatusCode::CREATED, "{:?}", got.2);
    assert_eq!(got.2["submitted_by"], "alice");
    assert_eq!(got.2["bench_id"], "test-bench", "the bench it asked for");
    assert_eq!(got.2["suite_id"], Value::Null);
    // Release: bob may not, alice may.
    let got = send(
        &f.app,
        json_request("DELETE", uri, &json!({"holder": "bob"})),
    )
    .await;
    assert_error(&got, StatusCode::CONFLICT, "conflict");
    let got = send(
        &f.app,
        json_request("DELETE", uri, &json!({"holder": "alice"})),
    )
    .await;
    assert_eq!(got.0, StatusCode::NO_CONTENT);
    run["submitted_by"] = json!("bob");
    let got = send(&f.app, post_json("/api/v1/runs", run.to_string())).await;
    assert_eq!(got.0, StatusCode::CREATED, "{:?}", got.2);
    // Unknown benches and bad bodies.
    let got = send(
        &f.app,
        json_request("POST", "/api/v1/benches/nope/lease", &lease),
    )
    .await;
    assert_error(&got, StatusCode::NOT_FOUND, "not_found");
    let got = send(
        &f.app,
        json_request("POST", uri, &json!({"holder": "", "duration_s": 1})),
    )
    .await;
    assert_error(&got, StatusCode::UNPROCESSABLE_ENTITY, "validation_failed");
    let got = send(
        &f.app,
        json_request("POST", uri, &json!({"holder": "a", "duration_s": 0})),
    )
    .await;
    assert_error(&got, StatusCode::UNPROCESSABLE_ENTITY, "validation_failed");
    run["bench"] = json!("rig-9");
    let got = send(&f.app, post_json("/api/v1/runs", run.to_string())).await;
    assert_error(&got, StatusCode::NOT_FOUND, "not_found");
    run["bench"] = json!("test-bench");
    let got = send(&f.app, post_json("/api/v1/runs", run.to_string())).await;
    assert_eq!(got.0, StatusCode::CREATED, "{:?}", got.2);
}

#[tokio::test]
async fn a_suite_is_queued_in_one_request_and_reports_its_entries() {
    for db in test_dbs().await {
        let f = fixture_on(Some(&db.url), None, false, 0).await;
        suite_on(&f).await;
    }
}

async fn suite_on(f: &Fixture) {
    let suite = json!({"name": "paper", "on_interrupt": "requeue", "runs": [
        {"name": "case-1", "request": sine(2.0)},
        {"name": "case-2", "request": sine(3.0)},
    ]});
    let got = send(&f.app, post_json("/api/v1/suites", suite.to_string())).await;
    assert_eq!(got.0, StatusCode::CREATED, "{:?}", got.2);
    let id = got.2["id"].as_i64().expect("id");
    assert_eq!(got.2["runs"][1]["name"], "case-2");
    let run_id = got.2["runs"][0]["run_id"].as_i64().expect("run id");
    let (status, _, view) = send(&f.app, get(&format!("/api/v1/suites/{id}"))).await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(view["state"], "running");
    assert_eq!(view["verdict"], "pending");
    assert_eq!(view["counts"]["total"], 2);
    assert_eq!(view["counts"]["queued"], 2);
    assert_eq!(view["runs"][0]["attempt"], 1);
    assert_eq!(view["runs"][0]["run_id"], run_id);
    let (_, _, run) = send(&f.app, get(&format!("/api/v1/runs/{run_id}"))).await;
    assert_eq!(run["suite_id"], id);
    // Validation names the entry; duplicate names; limits.
    let bad = json!({"name": "x", "runs": [
        {"name": "a", "request": sine(2.0)},
        {"name": "b", "request": {"profile": "nope", "trajectory": sine(1.0)["trajectory"]}},
    ]});
    let got = send(&f.app, post_json("/api/v1/suites", bad.to_string())).await;
    assert_error(&got, StatusCode::UNPROCESSABLE_ENTITY, "validation_failed");
    assert_eq!(got.2["field"], "runs[1].request.profile");
    let dup = json!({"name": "x", "runs": [
        {"name": "a", "request": sine(2.0)}, {"name": "a", "request": sine(2.0)}]});
    let got = send(&f.app, post_json("/api/v1/suites", dup.to_string())).await;
    assert_eq!(got.2["field"], "runs[1].name");
    let empty = json!({"name": "x", "runs": []});
    let got = send(&f.app, post_json("/api/v1/suites", empty.to_string())).await;
    assert_error(&got, StatusCode::UNPROCESSABLE_ENTITY, "validation_failed");
    let got = send(&f.app, get("/api/v1/suites/999")).await;
    assert_error(&got, StatusCode::NOT_FOUND, "not_found");
    let got = send(&f.app, get("/api/v1/suites/01")).await;
    assert_error(&got, StatusCode::NOT_FOUND, "not_found");
    // The list: newest first, paged, with the counts; bad paging is a 400.
    let (status, _, list) = send(&f.app, get("/api/v1/suites?per_page=1")).await;
    assert_eq!(status, StatusCode::OK, "{list:?}");
    assert_eq!(
        (list["total"].as_u64(), list["per_page"].as_u64()),
        (Some(1), Some(1))
    );
    assert_eq!(list["suites"][0]["id"], id);
    assert_eq!(list["suites"][0]["name"], "paper");
    assert_eq!(list["suites"][0]["counts"]["queued"], 2);
    assert_eq!(list["suites"][0]["verdict"], "pending");
    let (_, _, beyond) = send(&f.app, get("/api/v1/suites?page=2&per_page=1")).await;
    assert_eq!(beyond["suites"].as_array().map(Vec::len), Some(0));
    for bad in ["page=0", "per_page=0", "per_page=101", "page=x", "page=01"] {
        let got = send(&f.app, get(&format!("/api/v1/suites?{bad}"))).await;
        assert_error(&got, StatusCode::BAD_REQUEST, "bad_query");
        assert!(got.2["field"].as_str().is_some(), "{bad}: {:?}", got.2);
    }
}

async fn raw(app: &Router, req: Request<Body>) -> (StatusCode, axum::http::HeaderMap, Vec<u8>) {
    let response = app.clone().oneshot(req).await.expect("infallible");
    let status = response.status();
    let headers = response.headers().clone();
    let bytes = response
        .into_body()
        .collect()
        .await
        .expect("body")
        .to_bytes();
    (status, headers, bytes.to_vec())
}

fn grpc_read() -> axum::http::request::Builder {
    request("POST", crate::viewer::GRPC_READ_PATHS[0])
        .header(header::CONTENT_TYPE, "application/grpc-web+proto")
        .header("x-grpc-web", "1")
}

#[tokio::test]
async fn the_console_page_is_public_with_a_strict_csp_while_the_api_keeps_its_token() {
    let f = fixture_with(Some("s3cret"), true, 0).await;
    let empty = || Body::empty();
    let (status, headers, body) =
        raw(&f.app, request("GET", "/").body(empty()).expect("req")).await;
    assert_eq!(status, StatusCode::OK);
    assert!(
        headers[header::CONTENT_TYPE]
            .to_str()
            .unwrap_or_default()
            .starts_with("text/html")
    );
    let csp = headers[header::CONTENT_SECURITY_POLICY]
        .to_str()
        .unwrap_or_default();
    assert!(
        csp.contains("script-src 'self'") && !csp.contains("unsafe"),
        "{csp}"
    );
    assert!(String::from_utf8_lossy(&body).contains("/console/main.js"));
    let (status, _, _) = raw(
        &f.app,
        request("GET", "/console/main.js")
            .body(empty())
            .expect("req"),
    )
    .await;
    assert_eq!(status, StatusCode::OK);
    // The data still needs the token.
    let (status, _, _) = send(
        &f.app,
        request("GET", "/api/v1/bench").body(empty()).expect("req"),
    )
    .await;
    assert_eq!(status, StatusCode::UNAUTHORIZED);
    // The viewer: rerun's page without third-party links, its wasm.
    let (status, headers, body) = raw(
        &f.app,
        request("GET", "/viewer/").body(empty()).expect("req"),
    )
    .await;
    assert_eq!(status, StatusCode::OK);
    let csp = headers[header::CONTENT_SECURITY_POLICY]
        .to_str()
        .unwrap_or_default();
    assert!(
        csp.contains("'wasm-unsafe-eval'") && !csp.contains("unsafe-inline"),
        "{csp}"
    );
    assert!(!String::from_utf8_lossy(&body).contains("fonts.googleapis.com"));
    let (status, headers, _) = raw(
        &f.app,
        request("GET", "/viewer/re_viewer_bg.wasm")
            .body(empty())
            .expect("req"),
    )
    .await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(headers[header::CONTENT_TYPE], "application/wasm");
    // A cross-site page cannot read it either (the guards apply to everything).
    let (status, _, _) = raw(
        &f.app,
        Request::builder()
            .method("GET")
            .uri("/")
            .header(header::HOST, "evil.example")
            .body(empty())
            .expect("req"),
    )
    .await;
    assert_eq!(status, StatusCode::MISDIRECTED_REQUEST);
    // Two Host headers: ambiguous, refused whichever comes first.
    let (status, _, _) = raw(
        &f.app,
        request("GET", "/")
            .header(header::HOST, "evil.example")
            .body(empty())
            .expect("req"),
    )
    .await;
    assert_eq!(status, StatusCode::BAD_REQUEST);
}

#[tokio::test]
async fn the_viewers_grpc_reads_pass_the_guards_as_reads_and_nothing_else_does() {
    // No token: the read reaches the (absent) proxy: 503, not 415.
    let f = fixture().await;
    let (status, _, _) = raw(
        &f.app,
        grpc_read().body(Body::from(vec![0u8; 5])).expect("req"),
    )
    .await;
    assert_eq!(status, StatusCode::SERVICE_UNAVAILABLE);
    // Cross-site: refused like any API request.
    let (status, _, _) = raw(
        &f.app,
        grpc_read()
            .header(header::ORIGIN, "http://evil.example")
            .body(Body::from(vec![0u8; 5]))
            .expect("req"),
    )
    .await;
    assert_eq!(status, StatusCode::FORBIDDEN);
    // The write method is not forwarded, and a grpc-web body elsewhere is still 415.
    let (status, _, _) = raw(
        &f.app,
        request(
            "POST",
            "/rerun.sdk_comms.v1alpha1.MessageProxyService/WriteMessages",
        )
        .header(header::CONTENT_TYPE, "application/grpc-web+proto")
        .body(Body::from(vec![0u8; 5]))
        .expect("req"),
    )
    .await;
    assert_eq!(status, StatusCode::UNSUPPORTED_MEDIA_TYPE);
    let (status, _, _) = raw(
        &f.app,
        request("POST", "/api/v1/estop")
            .header(header::CONTENT_TYPE, "application/grpc-web+proto")
            .body(Body::from(vec![0u8; 5]))
            .expect("req"),
    )
    .await;
    assert_eq!(status, StatusCode::UNSUPPORTED_MEDIA_TYPE);
    // --token: a read, open; --protect-reads: needs the token.
    let f = fixture_with(Some("s3cret"), false, 0).await;
    let (status, _, _) = raw(
        &f.app,
        grpc_read().body(Body::from(vec![0u8; 5])).expect("req"),
    )
    .await;
    assert_eq!(status, StatusCode::SERVICE_UNAVAILABLE);
    let f = fixture_with(Some("s3cret"), true, 0).await;
    let (status, _, _) = raw(
        &f.app,
        grpc_read().body(Body::from(vec![0u8; 5])).expect("req"),
    )
    .await;
    assert_eq!(status, StatusCode::UNAUTHORIZED);
    let (status, _, _) = raw(
        &f.app,
        grpc_read()
            .header(header::AUTHORIZATION, "Bearer s3cret")
            .body(Body::from(vec![0u8; 5]))
            .expect("req"),
    )
    .await;
    assert_eq!(status, StatusCode::SERVICE_UNAVAILABLE);
}

#[tokio::test]
async fn runs_filters_are_checked() {
    let f = fixture().await;
    let empty = || Body::empty();
    for (query, ok) in [
        (
            "state=completed&verdict=pass&profile=multi-pma-4&bench=rig-1",
            true,
        ),
        ("state=done", false),
        ("verdict=maybe", false),
        ("bench=", false),
        ("profile=a%01b", false),
    ] {
        let (status, _, body) = send(
            &f.app,
            request("GET", &format!("/api/v1/runs?{query}"))
                .body(empty())
                .expect("req"),
        )
        .await;
        if ok {
            assert_eq!(
                (status, body["total"].as_u64()),
                (StatusCode::OK, Some(0)),
                "{query}"
            );
        } else {
            assert_eq!(status, StatusCode::BAD_REQUEST, "{query}: {body}");
        }
    }
}

#[tokio::test]
async fn a_file_retention_removed_answers_404_saying_when_and_by_which_rule() {
    use crate::store::pruning::FileBounds;
    let f = fixture().await;
    let store = &f.store;
    let req: crate::record::RunRequest = serde_json::from_value(sine(1.0)).expect("request");
    let id = store
        .insert_run(crate::store::NewRun {
            request: &req,
            bench_id: None,
            suite_id: None,
        })
        .await
        .expect("insert");
    store
        .set_running(id, &crate::store::now_rfc3339())
        .await
        .expect("running");
    std::fs::create_dir_all(store.data_dir().join("runs")).expect("runs dir");
    std::fs::write(store.samples_path(id), b"").expect("samples");
    std::fs::write(store.recording_path(id), b"rrd").expect("recording");
    let outcome = crate::store::RunOutcome {
        state: crate::record::RunState::Completed,
        metrics: store.metrics_from_samples(id).expect("metrics"),
        measurements: Vec::new(),
        verdict: crate::record::Verdict::Pass,
        reason: None,
    };
    store.finish_run(id, &outcome).await.expect("finish");
    let bounds = FileBounds {
        keep_days: None,
        keep_bytes: Some(0),
    };
    let pruned = store
        .prune_files(bounds, crate::store::now_ms())
        .await
        .expect("prune");
    assert_eq!(pruned.len(), 2);
    let (status, _, run) = send(&f.app, get(&format!("/api/v1/runs/{id}"))).await;
    assert_eq!(status, StatusCode::OK);
    let kinds: Vec<&str> = run["pruned"]
        .as_array()
        .expect("pruned")
        .iter()
        .filter_map(|p| p["kind"].as_str())
        .collect();
    assert_eq!(kinds.len(), 2, "{run}");
    assert!(kinds.contains(&"samples") && kinds.contains(&"recording"));
    let at = |kind: &str| {
        run["pruned"]
            .as_array()
            .and_then(|a| a.iter().find(|p| p["kind"] == kind))
            .and_then(|p| p["pruned_at"].as_str())
            .map(str::to_owned)
            .expect("pruned_at")
    };
    for (path, kind) in [
        ("samples", "samples"),
        ("samples.parquet", "samples"),
        ("recording.mcap", "samples"),
        ("recording.rrd", "recording"),
    ] {
        let got = send(&f.app, get(&format!("/api/v1/runs/{id}/{path}"))).await;
        assert_error(&got, StatusCode::NOT_FOUND, "not_found");
        let message = got.2["message"].as_str().unwrap_or_default();
        assert!(
            message.contains(&format!(
                "{kind} file was removed by retention (keep-gb) at "
            )) && message.contains(&at(kind)),
            "{path}: {message}"
        );
    }
    let (status, _, retention) = send(&f.app, get("/api/v1/retention")).await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(retention["pruned"].as_array().map(Vec::len), Some(2));
}
