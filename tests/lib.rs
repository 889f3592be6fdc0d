//! Harness of the end-to-end tests: the real `ankle-daemon` and
//! `ankle-emulator` binaries as separate processes, a real pseudo-terminal
//! between them, and a real HTTP client.
//!
//! The binaries are the workspace's `target/<profile>/ankle-daemon` and
//! `ankle-emulator`; the test command (`scripts/test.sh`) builds them first
//! (`cargo build --workspace --bins`), and [`bin`] builds them itself when
//! they are missing.

use std::io::{BufRead, BufReader};
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::{Arc, Mutex, Once};
use std::thread;
use std::time::{Duration, Instant};

use serde_json::Value;

pub mod fake_mcu;
pub mod paper_cases;
pub mod pg;

/// The workspace root.
pub fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_owned)
        .unwrap_or_else(|| PathBuf::from(".."))
}

/// The bench profiles directory.
pub fn profiles_dir() -> PathBuf {
    workspace().join("bench-configs")
}

/// Path of a profile file.
pub fn profile_path(name: &str) -> PathBuf {
    profiles_dir().join(format!("{name}.toml"))
}

fn target_dir() -> PathBuf {
    // A test executable is target/<profile>/deps/<name>-<hash>, a binary
    // target/<profile>/<name>.
    let exe = std::env::current_exe().expect("test executable path");
    let dir = exe.parent().expect("executable directory");
    if dir.ends_with("deps") {
        dir.parent().unwrap_or(dir).to_owned()
    } else {
        dir.to_owned()
    }
}

static BUILD: Once = Once::new();

/// Path of the workspace binary `name` (`ankle-daemon`, `ankle-emulator`),
/// built with `cargo build` if it is not there yet.
pub fn bin(name: &str) -> PathBuf {
    let path = target_dir().join(name);
    if !path.is_file() {
        BUILD.call_once(|| {
            let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
            let status = Command::new(cargo)
                .args(["build", "-p", "ankle-daemon", "-p", "ankle-emulator"])
                .current_dir(workspace())
                .status()
                .expect("run cargo build");
            assert!(status.success(), "cargo build of the binaries failed");
        });
    }
    assert!(
        path.is_file(),
        "{} missing: run `cargo build --workspace --bins`",
        path.display()
    );
    path
}

/// Daemon options for tests at realtime speed that do not test the
/// watchdog: a 300 ms heartbeat timeout instead of the default 90 ms, so a
/// loaded 2-core CI machine that stalls a process for 100 ms does not trip
/// the bench (the default is tested in `e2e_link_loss`).
pub const RELAXED_WATCHDOG: [&str; 2] = ["--heartbeat-timeout-ms", "300"];

/// A free TCP port on loopback.
pub fn free_port() -> u16 {
    let l = TcpListener::bind("127.0.0.1:0").expect("bind an ephemeral port");
    l.local_addr().expect("local addr").port()
}

/// Lines a child wrote to a stream, collected by a thread.
#[derive(Debug, Clone, Default)]
pub struct Lines(Arc<Mutex<Vec<String>>>);

impl Lines {
    fn collect<R: std::io::Read + Send + 'static>(stream: R, echo: &'static str) -> Self {
        let lines = Self::default();
        let sink = lines.0.clone();
        thread::spawn(move || {
            for line in BufReader::new(stream).lines() {
                let Ok(line) = line else { break };
                if std::env::var_os("E2E_ECHO").is_some() {
                    eprintln!("[{echo}] {line}");
                }
                sink.lock().unwrap_or_else(|e| e.into_inner()).push(line);
            }
        });
        lines
    }

    /// Everything so far.
    pub fn snapshot(&self) -> Vec<String> {
        self.0.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }

    /// The lines that are JSON objects.
    pub fn json(&self) -> Vec<Value> {
        self.snapshot()
            .iter()
            .filter_map(|l| serde_json::from_str::<Value>(l).ok())
            .filter(Value::is_object)
            .collect()
    }
}

/// Send SIGTERM to a child.
fn terminate(child: &Child) {
    if let Ok(pid) = i32::try_from(child.id()) {
        let _ = nix::sys::signal::kill(
            nix::unistd::Pid::from_raw(pid),
            nix::sys::signal::Signal::SIGTERM,
        );
    }
}

/// An `ankle-emulator serve` process.
#[derive(Debug)]
pub struct Emulator {
    child: Child,
    /// Its stderr (JSON event lines).
    pub stderr: Lines,
    /// Its stdout (the PTY slave path).
    pub stdout: Lines,
}

impl Emulator {
    /// `ankle-emulator serve --link LINK` plus `args`; returns once the link exists.
    pub fn start(link: &Path, args: &[&str]) -> Self {
        let _ = std::fs::remove_file(link);
        let mut child = Command::new(bin("ankle-emulator"))
            .arg("serve")
            .arg("--link")
            .arg(link)
            .arg("--profile")
            .arg(profile_path("multi-pma-4"))
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start ankle-emulator serve");
        let stdout = Lines::collect(child.stdout.take().expect("stdout"), "emulator");
        let stderr = Lines::collect(child.stderr.take().expect("stderr"), "emulator");
        let emulator = Self {
            child,
            stderr,
            stdout,
        };
        wait_for(Duration::from_secs(10), "the emulator's PTY link", || {
            std::fs::symlink_metadata(link).is_ok()
        });
        emulator
    }

    /// Kill it (SIGKILL) and reap it.
    pub fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }

    /// Its JSON event lines with `"event": name`.
    pub fn events(&self, name: &str) -> Vec<Value> {
        self.stderr
            .json()
            .into_iter()
            .filter(|e| e["event"] == name)
            .collect()
    }
}

impl Drop for Emulator {
    fn drop(&mut self) {
        self.kill();
    }
}

/// An `ankle-daemon` process and an HTTP client for it.
#[derive(Debug)]
pub struct Daemon {
    child: Option<Child>,
    /// `http://127.0.0.1:PORT`.
    pub url: String,
    /// Its `--data-dir`.
    pub data_dir: PathBuf,
    /// Its stderr.
    pub stderr: Lines,
    /// Bearer token sent with every request, if any.
    pub token: Option<String>,
    /// The PostgreSQL database given as `--db` under `ANKLE_TEST_DB=postgres`.
    pub db: Option<Arc<pg::PgDatabase>>,
    http: reqwest::blocking::Client,
}

/// With `ANKLE_TEST_DB=postgres`, every daemon started without `--db` gets
/// `--db` on a PostgreSQL database of its own on `ANKLE_TEST_PG_URL` — one per
/// data directory, so a daemon restarted on the same directory finds the
/// records of the one before (the database lives while a [`Daemon`] of that
/// directory does). Unset (or `sqlite`): the daemon's SQLite default.
pub const DB_VAR: &str = "ANKLE_TEST_DB";

fn postgres_for(data_dir: &Path) -> Option<Arc<pg::PgDatabase>> {
    use std::collections::HashMap;
    use std::sync::Weak;
    static DATABASES: Mutex<Option<HashMap<PathBuf, Weak<pg::PgDatabase>>>> = Mutex::new(None);
    match std::env::var(DB_VAR).as_deref() {
        Ok("postgres") => {}
        Ok("") | Ok("sqlite") | Err(_) => return None,
        Ok(other) => panic!("{DB_VAR}={other}: expected `postgres` or `sqlite`"),
    }
    let mut map = DATABASES.lock().unwrap_or_else(|e| e.into_inner());
    let map = map.get_or_insert_with(HashMap::new);
    if let Some(db) = map.get(data_dir).and_then(Weak::upgrade) {
        return Some(db);
    }
    let label = data_dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let db = Arc::new(pg::PgDatabase::create(&label));
    map.insert(data_dir.to_owned(), Arc::downgrade(&db));
    Some(db)
}

/// An HTTP answer.
#[derive(Debug, Clone)]
pub struct Answer {
    /// Status code.
    pub status: u16,
    /// `Location` header.
    pub location: Option<String>,
    /// `Content-Type` header.
    pub content_type: Option<String>,
    /// Body text.
    pub text: String,
}

impl Answer {
    /// The body as JSON (`Value::Null` if it is not JSON).
    pub fn json(&self) -> Value {
        serde_json::from_str(&self.text).unwrap_or(Value::Null)
    }
}

impl Daemon {
    /// Start `ankle-daemon --data-dir DATA --listen 127.0.0.1:<free> ARGS`
    /// and wait until it answers `/health`.
    pub fn start(data_dir: &Path, args: &[&str]) -> Self {
        Self::start_with_env(data_dir, args, &[])
    }

    /// A daemon on the PIL bench at max speed (`--emulate-pil --pil-firmware
    /// <ELF> --emulate-speed max`) plus `args`.
    pub fn start_pil_max_speed(data_dir: &Path, args: &[&str]) -> Self {
        let firmware = pil_firmware().display().to_string();
        let mut all = vec![
            "--emulate-pil",
            "--pil-firmware",
            &firmware,
            "--emulate-speed",
            "max",
        ];
        all.extend_from_slice(args);
        Self::start(data_dir, &all)
    }

    /// An MCU reset 1 s into a `run_s` run on multi-pma-4 fails the run
    /// ("MCU reset") and keeps its samples up to the reset; the link
    /// handshakes again (a second connect) and a 1 s run then completes
    /// with all its 1000 samples. The daemon's bench is connected.
    pub fn check_mcu_reset_mid_run(&self, run_s: f64) {
        let mut body = sine_run("multi-pma-4", 20.0, 1.0, run_s);
        body["faults"] = serde_json::json!([{"at_s": 1.0, "fault": {"kind": "mcu_reset"}}]);
        let run = self.wait_finished(self.submit(&body), Duration::from_secs(60));
        assert_eq!(run["state"], "failed", "{run}");
        assert!(
            run["reason"]
                .as_str()
                .unwrap_or_default()
                .contains("MCU reset"),
            "{run}"
        );
        let samples = run["metrics"]["samples"].as_u64().unwrap_or(0);
        assert!(
            (900..(run_s * 1000.0) as u64).contains(&samples),
            "samples up to the reset kept: {run}"
        );
        let bench = self.wait_connected(Duration::from_secs(30));
        assert!(
            bench["link"]["connects"].as_u64().unwrap_or(0) >= 2,
            "{bench}"
        );
        let next = self.wait_finished(
            self.submit(&sine_run("multi-pma-4", 20.0, 1.0, 1.0)),
            Duration::from_secs(60),
        );
        assert_eq!(next["state"], "completed", "{next}");
        assert_eq!(next["metrics"]["samples"], 1000, "{next}");
    }

    /// [`Daemon::start`] with extra environment variables.
    ///
    /// The port comes from [`free_port`], which gives the port back before
    /// the daemon binds it: a test starting several daemons at once (the
    /// lab) can see two of them pick the same one. A daemon that exits at
    /// start because it `cannot listen on` its port is started again on
    /// another (at most 5 times); any other exit at start fails the test.
    pub fn start_with_env(data_dir: &Path, args: &[&str], env: &[(&str, &str)]) -> Self {
        for _ in 0..4 {
            match Self::try_start(data_dir, args, env) {
                Ok(daemon) => return daemon,
                Err(stderr) if stderr.contains("cannot listen on") => continue,
                Err(stderr) => panic!("{stderr}"),
            }
        }
        Self::try_start(data_dir, args, env).unwrap_or_else(|stderr| panic!("{stderr}"))
    }

    /// One start: the daemon answering `/health`, or what it said when it
    /// exited at start.
    fn try_start(data_dir: &Path, args: &[&str], env: &[(&str, &str)]) -> Result<Self, String> {
        let port = free_port();
        let db = if args.iter().any(|a| *a == "--db" || a.starts_with("--db=")) {
            None
        } else {
            postgres_for(data_dir)
        };
        let db_args: Vec<&str> = db.iter().flat_map(|d| ["--db", d.url.as_str()]).collect();
        let mut child = Command::new(bin("ankle-daemon"))
            .arg("--data-dir")
            .arg(data_dir)
            .args(&db_args)
            .arg("--listen")
            .arg(format!("127.0.0.1:{port}"))
            .arg("--profiles")
            .arg(profiles_dir())
            .arg("--emulator-bin")
            .arg(bin("ankle-emulator"))
            .args(args)
            .envs(env.iter().copied())
            .current_dir(workspace())
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start ankle-daemon");
        let stderr = Lines::collect(child.stderr.take().expect("stderr"), "daemon");
        let mut daemon = Self {
            child: Some(child),
            url: format!("http://127.0.0.1:{port}"),
            data_dir: data_dir.to_owned(),
            stderr,
            token: None,
            db,
            http: reqwest::blocking::Client::builder()
                .timeout(Duration::from_secs(30))
                .build()
                .expect("HTTP client"),
        };
        let deadline = Instant::now() + Duration::from_secs(20);
        while Instant::now() < deadline {
            if let Some(status) = daemon.try_wait() {
                // Its last lines may still be on their way through the pipe.
                thread::sleep(Duration::from_millis(200));
                return Err(format!(
                    "ankle-daemon exited at start ({status}):\n{}",
                    daemon.stderr.snapshot().join("\n")
                ));
            }
            if daemon
                .try_get("/api/v1/health")
                .is_some_and(|a| a.status == 200)
            {
                return Ok(daemon);
            }
            thread::sleep(Duration::from_millis(50));
        }
        panic!("ankle-daemon did not answer /health within 20 s");
    }

    /// The daemon's process id (while it runs).
    pub fn pid(&self) -> Option<u32> {
        self.child.as_ref().map(Child::id)
    }

    /// Wait for the daemon to exit by itself (after a signal), at most `timeout`.
    pub fn wait_exit(&mut self, timeout: Duration) -> Option<ExitStatus> {
        let deadline = Instant::now() + timeout;
        while Instant::now() < deadline {
            if let Some(status) = self.try_wait() {
                self.child = None;
                return Some(status);
            }
            thread::sleep(Duration::from_millis(20));
        }
        None
    }

    fn try_wait(&mut self) -> Option<ExitStatus> {
        self.child
            .as_mut()
            .and_then(|c| c.try_wait().ok().flatten())
    }

    fn request(&self, rb: reqwest::blocking::RequestBuilder) -> reqwest::Result<Answer> {
        let rb = match &self.token {
            Some(t) => rb.bearer_auth(t),
            None => rb,
        };
        let r = rb.send()?;
        let header = |name: reqwest::header::HeaderName| {
            r.headers()
                .get(name)
                .and_then(|v| v.to_str().ok())
                .map(str::to_owned)
        };
        let location = header(reqwest::header::LOCATION);
        let content_type = header(reqwest::header::CONTENT_TYPE);
        let status = r.status().as_u16();
        Ok(Answer {
            status,
            location,
            content_type,
            text: r.text()?,
        })
    }

    fn try_get(&self, path: &str) -> Option<Answer> {
        self.request(self.http.get(format!("{}{path}", self.url)))
            .ok()
    }

    /// `GET path`.
    pub fn get(&self, path: &str) -> Answer {
        self.request(self.http.get(format!("{}{path}", self.url)))
            .unwrap_or_else(|e| panic!("GET {path}: {e}"))
    }

    /// `POST path` with a raw body.
    pub fn post(&self, path: &str, body: &str) -> Answer {
        self.request(
            self.http
                .post(format!("{}{path}", self.url))
                .header("content-type", "application/json")
                .body(body.to_owned()),
        )
        .unwrap_or_else(|e| panic!("POST {path}: {e}"))
    }

    /// `DELETE path` with a JSON body.
    pub fn delete(&self, path: &str, body: &str) -> Answer {
        self.request(
            self.http
                .delete(format!("{}{path}", self.url))
                .header("content-type", "application/json")
                .body(body.to_owned()),
        )
        .unwrap_or_else(|e| panic!("DELETE {path}: {e}"))
    }

    /// `POST /api/v1/runs` with `body`; asserts 201 and returns the run id.
    pub fn submit(&self, body: &Value) -> i64 {
        let a = self.post("/api/v1/runs", &body.to_string());
        assert_eq!(a.status, 201, "POST /runs: {}", a.text);
        let id = a.json()["id"].as_i64().expect("run id");
        assert_eq!(
            a.location.as_deref(),
            Some(format!("/api/v1/runs/{id}").as_str())
        );
        id
    }

    /// `GET /api/v1/runs/{id}` as JSON.
    pub fn run(&self, id: i64) -> Value {
        let a = self.get(&format!("/api/v1/runs/{id}"));
        assert_eq!(a.status, 200, "GET run {id}: {}", a.text);
        let mut run: Value = a.json();
        // The harness adds the run's whole event log (`GET /runs/{id}/events`,
        // paged) as `events`, for the tests that read it.
        run["events"] = Value::Array(self.run_events(id));
        run
    }

    /// Run `id`'s whole event log, every page of `GET /runs/{id}/events`.
    pub fn run_events(&self, id: i64) -> Vec<Value> {
        let mut events = Vec::new();
        for page in 1.. {
            let r = self.get(&format!(
                "/api/v1/runs/{id}/events?page={page}&per_page=500"
            ));
            assert_eq!(r.status, 200, "GET run {id} events: {}", r.text);
            let body: Value = r.json();
            let got = body["events"].as_array().cloned().unwrap_or_default();
            let done = got.len() < 500;
            events.extend(got);
            if done {
                break;
            }
        }
        events
    }

    /// Wait until run `id` has ended; returns it.
    pub fn wait_finished(&self, id: i64, timeout: Duration) -> Value {
        let deadline = Instant::now() + timeout;
        loop {
            let run = self.run(id);
            let state = run["state"].as_str().unwrap_or_default();
            if !matches!(state, "queued" | "running") {
                return run;
            }
            assert!(
                Instant::now() < deadline,
                "run {id} still {state} after {timeout:?}"
            );
            thread::sleep(Duration::from_millis(50));
        }
    }

    /// Wait until run `id` has at least `elapsed_s` of bench time.
    pub fn wait_progress(&self, id: i64, elapsed_s: f64, timeout: Duration) {
        let deadline = Instant::now() + timeout;
        loop {
            let run = self.run(id);
            if run["progress"]["elapsed_s"].as_f64().unwrap_or(0.0) >= elapsed_s {
                return;
            }
            assert!(
                run["state"] == "running" || run["state"] == "queued",
                "run {id} ended early: {run}"
            );
            assert!(
                Instant::now() < deadline,
                "run {id} did not reach {elapsed_s} s: {run}"
            );
            thread::sleep(Duration::from_millis(20));
        }
    }

    /// Whether this daemon is one of a lab (its records in PostgreSQL): a run
    /// that names no bench then goes to the lab's queue, not to this bench.
    pub fn is_lab(&self) -> bool {
        self.db.is_some()
    }

    /// This daemon's own bench id, from the lab's bench list (the row whose
    /// `api_url` is this daemon's).
    pub fn own_bench_id(&self) -> String {
        let benches = self.get("/api/v1/benches").json();
        benches["benches"]
            .as_array()
            .into_iter()
            .flatten()
            .find(|b| b["api_url"] == self.url.as_str())
            .and_then(|b| b["id"].as_str())
            .unwrap_or_else(|| panic!("no bench row of {} in {benches}", self.url))
            .to_owned()
    }

    /// `request` for this daemon's own bench: unchanged for one bench; in a
    /// lab it names the bench, so the single-bench semantics the caller tests
    /// (e-stop refusals, this daemon's queue) apply to it.
    pub fn for_this_bench(&self, mut request: Value) -> Value {
        if self.is_lab() {
            request["bench"] = Value::String(self.own_bench_id());
        }
        request
    }

    /// Wait until the bench link is connected.
    pub fn wait_connected(&self, timeout: Duration) -> Value {
        let deadline = Instant::now() + timeout;
        loop {
            let bench = self.get("/api/v1/bench").json();
            if bench["link"]["state"] == "connected" {
                return bench;
            }
            assert!(
                Instant::now() < deadline,
                "bench not connected after {timeout:?}: {bench}"
            );
            thread::sleep(Duration::from_millis(50));
        }
    }

    /// Wait until run `id`'s twin check has ended (`done` or `failed`);
    /// returns its `twin` object.
    pub fn wait_twin(&self, id: i64, timeout: Duration) -> Value {
        let deadline = Instant::now() + timeout;
        loop {
            let run = self.run(id);
            let state = run["twin"]["state"].as_str().unwrap_or_default();
            if matches!(state, "done" | "failed") {
                return run["twin"].clone();
            }
            assert!(
                Instant::now() < deadline,
                "run {id}'s twin still {state:?} after {timeout:?}: {run}"
            );
            thread::sleep(Duration::from_millis(50));
        }
    }

    /// The samples CSV of run `id` (header + rows).
    pub fn samples_csv(&self, id: i64) -> String {
        let a = self.get(&format!("/api/v1/runs/{id}/samples"));
        assert_eq!(a.status, 200, "samples of run {id}: {}", a.text);
        a.text
    }

    /// Kill the daemon (SIGKILL): no chance to clean up.
    pub fn kill(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }

    /// Stop the daemon (SIGTERM) and wait for it.
    pub fn stop(&mut self) -> Option<ExitStatus> {
        let mut c = self.child.take()?;
        terminate(&c);
        c.wait().ok()
    }
}

impl Drop for Daemon {
    fn drop(&mut self) {
        if let Some(c) = self.child.as_ref() {
            terminate(c);
        }
        if let Some(mut c) = self.child.take() {
            let deadline = Instant::now() + Duration::from_secs(5);
            while Instant::now() < deadline {
                if c.try_wait().ok().flatten().is_some() {
                    return;
                }
                thread::sleep(Duration::from_millis(20));
            }
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// Poll `ok` until it holds or `timeout` passes (then panic naming `what`).
pub fn wait_for(timeout: Duration, what: &str, mut ok: impl FnMut() -> bool) {
    let deadline = Instant::now() + timeout;
    while !ok() {
        assert!(Instant::now() < deadline, "timed out waiting for {what}");
        thread::sleep(Duration::from_millis(20));
    }
}

/// A sine trajectory request body.
pub fn sine_run(profile: &str, amplitude_deg: f64, omega_rad_s: f64, duration_s: f64) -> Value {
    serde_json::json!({
        "profile": profile,
        "trajectory": {"kind": "sine", "amplitude_deg": amplitude_deg,
                       "omega_rad_s": omega_rad_s, "duration_s": duration_s},
    })
}

/// `ankle-emulator simulate` of the same case; its JSON summary.
pub fn simulate(
    profile: &str,
    trajectory: &str,
    duration_s: f64,
    load_kg: f64,
    seed: u64,
    gains: &str,
) -> Value {
    simulate_to(profile, trajectory, duration_s, load_kg, seed, gains, None)
}

/// [`simulate`], also writing its per-sample CSV to `csv` when given.
pub fn simulate_to(
    profile: &str,
    trajectory: &str,
    duration_s: f64,
    load_kg: f64,
    seed: u64,
    gains: &str,
    csv: Option<&Path>,
) -> Value {
    let mut cmd = Command::new(bin("ankle-emulator"));
    if let Some(csv) = csv {
        cmd.arg("simulate").arg("--csv").arg(csv);
    } else {
        cmd.arg("simulate");
    }
    let out = cmd
        .arg("--profile")
        .arg(profile_path(profile))
        .args(["--trajectory", trajectory])
        .arg("--duration")
        .arg(duration_s.to_string())
        .arg("--load-kg")
        .arg(load_kg.to_string())
        .arg("--seed")
        .arg(seed.to_string())
        .args(["--gains", gains])
        .output()
        .expect("run ankle-emulator simulate");
    assert!(
        out.status.success(),
        "simulate failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("simulate prints JSON")
}

/// The lines of a samples CSV without its `#` comment lines (the schema
/// and run lines): the header row, then one row per sample.
pub fn csv_lines(csv: &str) -> impl Iterator<Item = &str> {
    csv.lines().filter(|l| !l.starts_with('#'))
}

/// Number of data rows of a samples CSV text (without its comment lines
/// and header).
pub fn csv_rows(csv: &str) -> usize {
    csv_lines(csv).count().saturating_sub(1)
}

/// The PIL firmware ELF (`scripts/cross-build.sh` builds it; `scripts/test.sh`
/// runs that first). A missing firmware fails the test: nothing is skipped.
pub fn pil_firmware() -> PathBuf {
    let path = workspace().join("firmware/target/thumbv7m-none-eabi/release/ankle-pil");
    assert!(
        path.is_file(),
        "no PIL firmware at {} — run scripts/cross-build.sh",
        path.display()
    );
    path
}

/// An `ankle-emulator plant` process: the PIL firmware under QEMU and the plant.
#[derive(Debug)]
pub struct PilBench {
    child: Child,
    /// Its stderr (JSON event lines).
    pub stderr: Lines,
}

impl PilBench {
    /// `ankle-emulator plant --link LINK --firmware <PIL ELF>` plus `args`;
    /// returns once the link exists.
    pub fn start(link: &Path, args: &[&str]) -> Self {
        let _ = std::fs::remove_file(link);
        let mut child = Command::new(bin("ankle-emulator"))
            .arg("plant")
            .arg("--link")
            .arg(link)
            .arg("--firmware")
            .arg(pil_firmware())
            .arg("--profile")
            .arg(profile_path("multi-pma-4"))
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start ankle-emulator plant");
        let stderr = Lines::collect(child.stderr.take().expect("stderr"), "pil");
        let bench = Self { child, stderr };
        wait_for(Duration::from_secs(20), "the PIL bench's link", || {
            std::fs::symlink_metadata(link).is_ok()
        });
        bench
    }

    /// Its JSON event lines with `"event": name`.
    pub fn events(&self, name: &str) -> Vec<Value> {
        self.stderr
            .json()
            .into_iter()
            .filter(|e| e["event"] == name)
            .collect()
    }
}

impl Drop for PilBench {
    fn drop(&mut self) {
        terminate(&self.child);
        let deadline = Instant::now() + Duration::from_secs(5);
        while Instant::now() < deadline {
            if let Ok(Some(_)) = self.child.try_wait() {
                return;
            }
            thread::sleep(Duration::from_millis(20));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
