//! The HTTP API from the outside: bad requests of every kind get their
//! status code and a JSON error naming the field, and the daemon keeps
//! serving; the bearer token; the OpenAPI document; the live event stream;
//! the `ankle-daemon run` client.

use std::io::{BufRead, BufReader};
use std::process::Command;
use std::time::{Duration, Instant};

use ankle_e2e::{Answer, Daemon, RELAXED_WATCHDOG, bin, sine_run};
use serde_json::{Value, json};

fn assert_error(a: &Answer, status: u16, code: &str, field: Option<&str>) {
    assert_eq!(a.status, status, "{}", a.text);
    assert!(
        a.content_type
            .as_deref()
            .unwrap_or_default()
            .starts_with("application/json"),
        "JSON error body: {a:?}"
    );
    let body = a.json();
    assert_eq!(body["error"], code, "{body}");
    assert!(
        body["message"].as_str().is_some_and(|m| !m.is_empty()),
        "{body}"
    );
    if let Some(field) = field {
        assert_eq!(body["field"], field, "{body}");
    }
}

fn sine(amplitude_deg: f64, duration_s: f64) -> Value {
    json!({"kind": "sine", "amplitude_deg": amplitude_deg, "omega_rad_s": 1, "duration_s": duration_s})
}

#[test]
fn bad_requests_get_their_status_and_a_json_error() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut daemon = Daemon::start(
        dir.path(),
        &[
            "--emulate",
            "--token",
            "s3cret",
            RELAXED_WATCHDOG[0],
            RELAXED_WATCHDOG[1],
        ],
    );
    daemon.token = Some("s3cret".into());
    let post = |d: &Daemon, body: &str| d.post("/api/v1/runs", body);

    assert_error(
        &post(&daemon, "{\"profile\": \"multi-pma-4\", "),
        400,
        "malformed_json",
        None,
    );
    assert_error(
        &post(&daemon, "not json at all"),
        400,
        "malformed_json",
        None,
    );
    let cases: Vec<(Value, &str)> = vec![
        (
            json!({"profile": "no-such-bench", "trajectory": sine(20.0, 12.0)}),
            "profile",
        ),
        (
            json!({"profile": "multi-pma-4", "trajectory": sine(45.0, 12.0)}),
            "trajectory.amplitude_deg",
        ),
        (
            json!({"profile": "multi-pma-4", "trajectory": sine(20.0, 0.0)}),
            "trajectory.duration_s",
        ),
        (
            json!({"profile": "multi-pma-4", "trajectory": sine(20.0, -3.0)}),
            "trajectory.duration_s",
        ),
        (
            json!({"profile": "multi-pma-4", "trajectory": sine(20.0, 12.0), "colour": "red"}),
            "colour",
        ),
        (
            json!({"profile": "multi-pma-4", "trajectory": {"kind": "sine", "amplitude_deg": 20,
            "omega_rad_s": 1, "duration_s": 12, "phase": 1}}),
            "trajectory.phase",
        ),
        (
            json!({"profile": "multi-pma-4", "trajectory": {"kind": "zigzag"}}),
            "trajectory.kind",
        ),
        (json!({"trajectory": sine(20.0, 12.0)}), "profile"),
        (
            json!({"profile": "multi-pma-4", "trajectory": sine(20.0, 12.0), "load_kg": "heavy"}),
            "load_kg",
        ),
        (
            json!({"profile": "multi-pma-4", "trajectory": sine(20.0, 12.0), "load_kg": -1}),
            "load_kg",
        ),
        (
            json!({"profile": "multi-pma-4", "trajectory": sine(20.0, 12.0), "gains": "fast"}),
            "gains",
        ),
        (
            json!({"profile": "multi-pma-4", "trajectory": sine(20.0, 12.0),
            "limits": {"speed_deg_s": {"max": 1}}}),
            "limits.speed_deg_s",
        ),
        (
            json!({"profile": "multi-pma-4", "trajectory": sine(20.0, 12.0),
            "limits": {"rmse_deg": {"min": 2, "max": 1}}}),
            "limits.rmse_deg",
        ),
        (
            json!({"profile": "s-pma", "trajectory": sine(20.0, 12.0), "faults": [{"at_s": 1,
            "fault": {"kind": "stuck_valve", "side": "a", "index": 3, "open": true}}]}),
            "faults[0].fault.index",
        ),
        (
            json!({"profile": "multi-pma-4", "trajectory": {"kind": "points", "duration_s": 2,
            "points": [{"t_s": 0, "angle_deg": 0}, {"t_s": 0, "angle_deg": 5}]}}),
            "trajectory.points[1].t_s",
        ),
    ];
    for (body, field) in &cases {
        assert_error(
            &post(&daemon, &body.to_string()),
            422,
            "validation_failed",
            Some(field),
        );
    }
    assert_error(&daemon.get("/api/v1/runs/999"), 404, "not_found", None);
    assert_error(&daemon.get("/api/v1/runs/abc"), 404, "not_found", None);
    assert_error(
        &daemon.post("/api/v1/runs/999/abort", ""),
        404,
        "not_found",
        None,
    );
    assert_error(&daemon.get("/api/v1/profiles/nope"), 404, "not_found", None);
    assert_error(&daemon.get("/api/v1/nothing-here"), 404, "not_found", None);
    assert_error(
        &daemon.get("/api/v1/runs?page=0"),
        400,
        "bad_query",
        Some("page"),
    );
    assert_error(
        &daemon.get("/api/v1/runs?per_page=many"),
        400,
        "bad_query",
        Some("per_page"),
    );

    // Without the token: every mutating endpoint refuses, reads still work.
    daemon.token = None;
    for path in [
        "/api/v1/runs",
        "/api/v1/estop",
        "/api/v1/estop/reset",
        "/api/v1/runs/1/abort",
    ] {
        assert_error(&daemon.post(path, "{}"), 401, "unauthorized", None);
    }
    daemon.token = Some("wrong".into());
    assert_error(
        &post(
            &daemon,
            &sine_run("multi-pma-4", 20.0, 1.0, 1.0).to_string(),
        ),
        401,
        "unauthorized",
        None,
    );
    daemon.token = None;
    assert_eq!(daemon.get("/api/v1/profiles").status, 200);

    // E-stop latched: a run conflicts with the bench state.
    daemon.token = Some("s3cret".into());
    daemon.wait_connected(Duration::from_secs(15));
    assert_eq!(daemon.post("/api/v1/estop", "").status, 200);
    assert_error(
        &post(
            &daemon,
            &daemon
                .for_this_bench(sine_run("multi-pma-4", 20.0, 1.0, 1.0))
                .to_string(),
        ),
        409,
        "conflict",
        None,
    );
    assert_eq!(daemon.post("/api/v1/estop/reset", "").status, 200);

    // Still serving, and nothing was recorded by the refused requests.
    assert_eq!(daemon.get("/api/v1/health").json()["status"], "ok");
    assert_eq!(daemon.get("/api/v1/runs").json()["total"], 0);
    let id = daemon.submit(&sine_run("multi-pma-4", 10.0, 2.0, 0.5));
    assert_eq!(
        daemon.wait_finished(id, Duration::from_secs(30))["state"],
        "completed"
    );
}

#[test]
fn beyond_loopback_the_token_is_mandatory() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = Command::new(bin("ankle-daemon"))
        .args(["--emulate", "--listen", "0.0.0.0:0", "--data-dir"])
        .arg(dir.path())
        .env_remove("ANKLE_DAEMON_TOKEN")
        .output()
        .expect("run ankle-daemon");
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("token"),
        "{out:?}"
    );
}

#[test]
fn profiles_bench_openapi_and_the_run_record() {
    let dir = tempfile::tempdir().expect("temp dir");
    let daemon = Daemon::start(dir.path(), &["--emulate", "--emulate-speed", "max"]);
    let profiles = daemon.get("/api/v1/profiles").json();
    let names: Vec<&str> = profiles
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|p| p["name"].as_str())
        .collect();
    assert_eq!(names, ["d-pma", "multi-pma-2", "multi-pma-4", "s-pma"]);
    let p = daemon.get("/api/v1/profiles/multi-pma-4").json();
    assert_eq!(p["bench"]["pmas_per_side"], 4);
    assert_eq!(p["ankle"]["load_mass_kg"], 3.0);

    let bench = daemon.wait_connected(Duration::from_secs(15));
    let link = &bench["link"];
    assert_eq!(link["firmware"]["name"], "ankle-emulator");
    assert_eq!(link["firmware"]["is_virtual"], true);
    assert_eq!(
        link["firmware"]["schema_fingerprint"],
        link["host_schema_fingerprint"]
    );
    assert!(
        link["counters"]["rx_frames"].as_u64().unwrap_or(0) > 0,
        "{bench}"
    );

    let doc = daemon.get("/api/v1/openapi.json").json();
    assert!(
        doc["openapi"]
            .as_str()
            .unwrap_or_default()
            .starts_with("3."),
        "{doc}"
    );
    for (path, method) in [
        ("/api/v1/health", "get"),
        ("/api/v1/bench", "get"),
        ("/api/v1/profiles", "get"),
        ("/api/v1/profiles/{name}", "get"),
        ("/api/v1/runs", "get"),
        ("/api/v1/runs", "post"),
        ("/api/v1/runs/{id}", "get"),
        ("/api/v1/runs/{id}/samples", "get"),
        ("/api/v1/runs/{id}/recording.rrd", "get"),
        ("/api/v1/runs/{id}/abort", "post"),
        ("/api/v1/estop", "post"),
        ("/api/v1/estop/reset", "post"),
        ("/api/v1/events", "get"),
    ] {
        assert!(
            doc["paths"][path][method].is_object(),
            "{method} {path} in the OpenAPI document"
        );
    }
    assert!(doc["components"]["schemas"]["RunRequest"].is_object());
    assert!(doc["components"]["schemas"]["Run"].is_object());

    let id = daemon.submit(&sine_run("multi-pma-4", 20.0, 1.0, 12.0));
    let run = daemon.wait_finished(id, Duration::from_secs(60));
    for key in [
        "id",
        "state",
        "request",
        "created_at",
        "started_at",
        "finished_at",
        "metrics",
        "verdict",
        "reason",
        "events",
        "measurements",
    ] {
        assert!(run.get(key).is_some(), "run has {key}: {run}");
    }
    let m = &run["metrics"];
    for key in [
        "samples",
        "rmse_deg",
        "err_min_deg",
        "err_max_deg",
        "stall_time_s",
        "recruitment_histogram",
        "corrupted_frames",
        "dropped_frames",
    ] {
        assert!(m.get(key).is_some(), "metrics have {key}: {m}");
    }
    assert_eq!(
        run["request"]["load_kg"], 3.0,
        "defaults filled in from the profile"
    );
    let csv = daemon.samples_csv(id);
    assert!(csv.starts_with("# ankle-hil samples v2\n# run: {"), "{csv}");
    let header = ankle_e2e::csv_lines(&csv).next().unwrap_or_default();
    assert!(
        header.contains("mcu_time_us") && header.contains("angle_deg"),
        "{header}"
    );
    let page = daemon.get("/api/v1/runs?page=1&per_page=1").json();
    assert_eq!(page["total"], 1);
    assert_eq!(page["runs"][0]["id"], id);
}

#[test]
fn the_event_stream_shows_a_run_live() {
    let dir = tempfile::tempdir().expect("temp dir");
    let daemon = Daemon::start(
        dir.path(),
        &["--emulate", RELAXED_WATCHDOG[0], RELAXED_WATCHDOG[1]],
    );
    daemon.wait_connected(Duration::from_secs(15));
    let url = format!("{}/api/v1/events?decimate=100", daemon.url);
    let reader = std::thread::spawn(move || {
        let client = reqwest::blocking::Client::builder()
            .timeout(Duration::from_secs(30))
            .build()
            .expect("client");
        let response = client.get(url).send().expect("GET /events");
        assert!(
            response.headers()["content-type"]
                .to_str()
                .unwrap_or_default()
                .starts_with("text/event-stream")
        );
        let mut events = Vec::new();
        let deadline = Instant::now() + Duration::from_secs(20);
        for line in BufReader::new(response).lines() {
            let Ok(line) = line else { break };
            if let Some(data) = line.strip_prefix("data:") {
                let v: Value = serde_json::from_str(data.trim()).unwrap_or(Value::Null);
                let end = v["type"] == "run_state" && v["state"] == "completed";
                events.push(v);
                if end || Instant::now() > deadline {
                    break;
                }
            }
        }
        events
    });
    std::thread::sleep(Duration::from_millis(300));
    let id = daemon.submit(&sine_run("multi-pma-4", 20.0, 1.0, 1.0));
    let events = reader.join().expect("reader thread");
    let samples: Vec<&Value> = events.iter().filter(|e| e["type"] == "sample").collect();
    // 1 s at 1 kHz, every 100th sample.
    assert!(
        (8..=11).contains(&samples.len()),
        "{} samples",
        samples.len()
    );
    assert!(samples.iter().all(|s| s["run_id"] == id));
    let states: Vec<&str> = events
        .iter()
        .filter(|e| e["type"] == "run_state")
        .filter_map(|e| e["state"].as_str())
        .collect();
    assert_eq!(states, ["queued", "running", "completed"]);
}

#[test]
fn the_run_client_waits_and_exits_with_the_verdict() {
    let dir = tempfile::tempdir().expect("temp dir");
    let daemon = Daemon::start(dir.path(), &["--emulate", "--emulate-speed", "max"]);
    daemon.wait_connected(Duration::from_secs(15));
    let client = |args: &[&str]| {
        Command::new(bin("ankle-daemon"))
            .arg("run")
            .args(["--url", &daemon.url])
            .args(args)
            .env_remove("ANKLE_DAEMON_TOKEN")
            .output()
            .expect("run the client")
    };
    let ok = client(&[
        "--profile",
        "multi-pma-4",
        "--trajectory",
        "sine:20:1",
        "--duration",
        "12",
        "--wait",
    ]);
    let stdout = String::from_utf8_lossy(&ok.stdout);
    assert!(ok.status.success(), "{ok:?}");
    assert!(
        stdout.contains("completed") && stdout.contains("verdict pass"),
        "{stdout}"
    );
    assert!(stdout.contains("rmse"), "{stdout}");
    let refused = client(&[
        "--profile",
        "multi-pma-4",
        "--trajectory",
        "sine:60:1",
        "--duration",
        "2",
        "--wait",
    ]);
    assert_eq!(refused.status.code(), Some(2), "{refused:?}");
    assert!(String::from_utf8_lossy(&refused.stderr).contains("trajectory.amplitude_deg"));
    // A run that does not pass: aborted through the API while the client waits.
    let waiting = std::thread::spawn({
        let url = daemon.url.clone();
        move || {
            Command::new(bin("ankle-daemon"))
                .args([
                    "run",
                    "--url",
                    &url,
                    "--profile",
                    "multi-pma-4",
                    "--trajectory",
                    "sine:20:1",
                ])
                .args(["--duration", "600", "--wait"])
                .env_remove("ANKLE_DAEMON_TOKEN")
                .output()
                .expect("run the client")
        }
    });
    let deadline = Instant::now() + Duration::from_secs(20);
    let id = loop {
        let page = daemon.get("/api/v1/runs").json();
        if page["runs"][0]["state"] == "running" && page["total"] == 2 {
            break page["runs"][0]["id"].as_i64().unwrap_or(0);
        }
        assert!(
            Instant::now() < deadline,
            "second run did not start: {page}"
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    assert_eq!(
        daemon.post(&format!("/api/v1/runs/{id}/abort"), "").status,
        202
    );
    let out = waiting.join().expect("client thread");
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    assert!(String::from_utf8_lossy(&out.stdout).contains("aborted"));
}
