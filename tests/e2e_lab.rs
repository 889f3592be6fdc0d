//! A lab of eight emulated benches sharing one PostgreSQL database (from
//! `scripts/postgres.sh`, `ANKLE_TEST_PG_URL`): a 60-run suite submitted with
//! `ankle-daemon suite FILE --wait` fans out over them and completes with
//! every run exactly once; one daemon killed (SIGKILL) mid-suite leaves its
//! run `interrupted`, which the suite (`on_interrupt = "requeue"`) runs again
//! on another bench; the suite's wall time is compared with the same suite
//! on one bench. Leases: a bench leased by alice refuses bob's run with 409
//! naming alice, and every daemon of the lab lists the lease.

use std::collections::{BTreeMap, BTreeSet};
use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::mpsc;
use std::thread;
use std::time::{Duration, Instant};

use ankle_e2e::pg::PgDatabase;
use ankle_e2e::{Daemon, bin, profile_path, wait_for};
use serde_json::{Value, json};

/// The two tests start ten daemons between them: one at a time, so that
/// neither starves the other of the machine's cores.
static ONE_LAB_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// The lab's profiles; bench `rig-N` serves `PROFILES[N % 4]`.
const PROFILES: [&str; 4] = ["s-pma", "d-pma", "multi-pma-2", "multi-pma-4"];
const BENCHES: usize = 8;
const RUNS: usize = 60;
/// Bench time of each run, s.
const RUN_S: f64 = 1.0;

/// `ankle-daemon --emulate` as bench `id` of the lab in `db`. The benches run
/// in real time, as a lab's do: at `--emulate-speed max` eight daemons and
/// their emulators on two cores starve each other (runs then fail
/// "Configure: no reply from the MCU within 2s" or "no telemetry from the
/// bench for 5 s": the daemon's link deadlines are wall-clock), and the
/// ratio would only measure the CPU.
fn start_bench(root: &Path, db: &PgDatabase, id: &str, profile: &str) -> Daemon {
    let emulator_profile = format!(
        "--emulator-arg=--profile={}",
        profile_path(profile).display()
    );
    Daemon::start(
        &root.join(id),
        &[
            "--emulate",
            &emulator_profile,
            "--bench-profile",
            profile,
            "--db",
            &db.url,
            "--bench-id",
            id,
            // Ten daemons and their emulators on two cores: a 1 s MCU
            // watchdog (the default is tested in e2e_link_loss).
            "--heartbeat-timeout-ms",
            "1000",
        ],
    )
}

/// Start benches `(id, profile)` in parallel (each waits for its `/health`
/// and its link), in the given order.
fn start_lab(root: &Path, db: &PgDatabase, benches: &[(String, &'static str)]) -> Vec<Daemon> {
    thread::scope(|s| {
        let handles: Vec<_> = benches
            .iter()
            .map(|(id, profile)| {
                s.spawn(move || {
                    let d = start_bench(root, db, id, profile);
                    d.wait_connected(Duration::from_secs(30));
                    d
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("bench start"))
            .collect()
    })
}

/// The 60-run suite file: short sine runs over the lab's profiles, each its
/// own ω and seed (so each run's record is distinguishable).
fn suite_toml(name: &str) -> String {
    let mut s = format!(
        "name = \"{name}\"\non_interrupt = \"requeue\"\n\n[defaults]\nsubmitted_by = \"ci\"\n\
         limits = {{ samples = {{ min = {n}, max = {n} }} }}\n",
        n = (RUN_S * 1000.0) as u64
    );
    for k in 0..RUNS {
        let profile = PROFILES[k % PROFILES.len()];
        let omega = 1.0 + (k / PROFILES.len()) as f64 * 0.1;
        s.push_str(&format!(
            "\n[[run]]\nname = \"r{k:02}-{profile}\"\nprofile = \"{profile}\"\nseed = {seed}\n\
             trajectory = {{ kind = \"sine\", amplitude_deg = 15.0, omega_rad_s = {omega:.1}, duration_s = {RUN_S} }}\n",
            seed = k + 1
        ));
    }
    s
}

/// `ankle-daemon suite FILE --url URL --wait` as a child process; its
/// stdout lines arrive on the channel.
struct SuiteCli {
    child: Child,
    lines: mpsc::Receiver<String>,
    seen: Vec<String>,
}

impl SuiteCli {
    fn start(file: &Path, url: &str) -> Self {
        let mut child = Command::new(bin("ankle-daemon"))
            .arg("suite")
            .arg(file)
            .args(["--url", url, "--wait"])
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("start ankle-daemon suite");
        let stdout = child.stdout.take().expect("stdout");
        let (tx, lines) = mpsc::channel();
        thread::spawn(move || {
            for line in BufReader::new(stdout).lines() {
                let Ok(line) = line else { break };
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        Self {
            child,
            lines,
            seen: Vec::new(),
        }
    }

    /// The suite id from the first line (`suite 7 "name" submitted: …`).
    fn suite_id(&mut self) -> i64 {
        let line = self
            .lines
            .recv_timeout(Duration::from_secs(30))
            .expect("the suite CLI's first line");
        self.seen.push(line.clone());
        line.strip_prefix("suite ")
            .and_then(|r| r.split_whitespace().next())
            .and_then(|id| id.parse().ok())
            .unwrap_or_else(|| panic!("unexpected first line: {line}"))
    }

    /// Wait for the exit; the exit status and everything printed.
    fn finish(mut self, timeout: Duration) -> (ExitStatus, Vec<String>) {
        let deadline = Instant::now() + timeout;
        let status = loop {
            if let Some(status) = self.child.try_wait().expect("wait") {
                break status;
            }
            if Instant::now() > deadline {
                let _ = self.child.kill();
                panic!("the suite CLI did not finish within {timeout:?}");
            }
            thread::sleep(Duration::from_millis(50));
        };
        // The reader thread ends at EOF; take whatever is left.
        while let Ok(line) = self.lines.recv_timeout(Duration::from_secs(5)) {
            self.seen.push(line);
        }
        (status, self.seen)
    }
}

fn suite_status(d: &Daemon, id: i64) -> Value {
    let a = d.get(&format!("/api/v1/suites/{id}"));
    assert_eq!(a.status, 200, "GET suite {id}: {}", a.text);
    a.json()
}

/// Every run of the lab whose `suite_id` is `id` (paged through `/runs`).
fn runs_of_suite(d: &Daemon, id: i64) -> Vec<Value> {
    let mut out = Vec::new();
    for page in 1.. {
        let a = d.get(&format!("/api/v1/runs?page={page}&per_page=200"));
        assert_eq!(a.status, 200, "{}", a.text);
        let body = a.json();
        let runs = body["runs"].as_array().cloned().unwrap_or_default();
        if runs.is_empty() {
            break;
        }
        out.extend(runs.into_iter().filter(|r| r["suite_id"] == id));
    }
    out
}

/// Run the 60-run suite through the CLI against `daemon` (bench
/// `front`); `kill`, if given, is called once, with the first entry seen
/// running on another bench. Returns the suite id, the CLI's output and the
/// wall time.
fn run_suite(
    root: &Path,
    name: &str,
    daemon: &Daemon,
    front: &str,
    mut kill: Option<&mut dyn FnMut(&Value)>,
) -> (i64, Vec<String>, Duration) {
    let file = root.join(format!("{name}.toml"));
    std::fs::write(&file, suite_toml(name)).expect("write the suite file");
    let t0 = Instant::now();
    let mut cli = SuiteCli::start(&file, &daemon.url);
    let id = cli.suite_id();
    if let Some(kill) = kill.as_mut() {
        let deadline = Instant::now() + Duration::from_secs(60);
        let victim = loop {
            let s = suite_status(daemon, id);
            let running = s["runs"].as_array().into_iter().flatten().find(|r| {
                r["state"] == "running" && r["bench_id"].is_string() && r["bench_id"] != front
            });
            if let Some(r) = running {
                break r.clone();
            }
            assert!(Instant::now() < deadline, "no run on a bench: {s}");
            thread::sleep(Duration::from_millis(20));
        };
        kill(&victim);
    }
    let (status, lines) = cli.finish(Duration::from_secs(400));
    let wall = t0.elapsed();
    one_run_per_bench_at_a_time(&runs_of_suite(daemon, id));
    assert!(
        status.success(),
        "the suite CLI exits 0 for a passed suite ({status}):\n{}",
        lines.join("\n")
    );
    (id, lines, wall)
}

/// A bench runs one run at a time: on each bench, the runs' `[started_at,
/// finished_at]` intervals do not overlap (RFC 3339 UTC with the same
/// format sort as text).
fn one_run_per_bench_at_a_time(runs: &[Value]) {
    let mut by_bench: BTreeMap<&str, Vec<(&str, &str, i64)>> = BTreeMap::new();
    for r in runs {
        if let (Some(b), Some(s), Some(f)) = (
            r["bench_id"].as_str(),
            r["started_at"].as_str(),
            r["finished_at"].as_str(),
        ) {
            by_bench
                .entry(b)
                .or_default()
                .push((s, f, r["id"].as_i64().unwrap_or(-1)));
        }
    }
    for (bench, mut spans) in by_bench {
        spans.sort();
        for w in spans.windows(2) {
            assert!(
                w[1].0 >= w[0].1,
                "bench {bench} ran two runs at once: run {} {}..{} and run {} {}..{}",
                w[0].2,
                w[0].0,
                w[0].1,
                w[1].2,
                w[1].0,
                w[1].1
            );
        }
    }
}

#[test]
fn sixty_runs_fan_out_over_eight_benches_and_survive_a_killed_daemon() {
    let _one = ONE_LAB_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let root = tempfile::tempdir().expect("temp dir");
    let db = PgDatabase::create("lab");
    let benches: Vec<(String, &'static str)> = (0..BENCHES)
        .map(|n| (format!("rig-{n}"), PROFILES[n % PROFILES.len()]))
        .collect();
    let lab = start_lab(root.path(), &db, &benches);

    // Every bench is listed by any daemon (from its heartbeat row) and alive.
    wait_for(
        Duration::from_secs(15),
        "every bench listed as connected",
        || {
            let listed = lab[BENCHES - 1].get("/api/v1/benches").json();
            let live: BTreeSet<String> = listed["benches"]
                .as_array()
                .into_iter()
                .flatten()
                .filter(|b| b["alive"] == true && b["link"] == "connected")
                .filter_map(|b| b["id"].as_str().map(str::to_owned))
                .collect();
            live.len() == BENCHES
        },
    );

    // Mid-suite, kill the daemon of a bench holding a running run (SIGKILL:
    // no goodbye); the CLI talks to rig-0, which is never the one.
    let pids: Vec<u32> = lab.iter().map(|d| d.pid().expect("running")).collect();
    let mut killed: Option<(String, i64)> = None;
    let mut kill = |victim: &Value| {
        let bench = victim["bench_id"].as_str().expect("bench id").to_owned();
        let n: usize = bench
            .strip_prefix("rig-")
            .and_then(|n| n.parse().ok())
            .expect("rig-N");
        let pid = nix::unistd::Pid::from_raw(i32::try_from(pids[n]).expect("pid"));
        nix::sys::signal::kill(pid, nix::sys::signal::Signal::SIGKILL).expect("SIGKILL");
        killed = Some((bench, victim["run_id"].as_i64().expect("run id")));
    };
    let (id, lines, wall) = run_suite(root.path(), "lab", &lab[0], "rig-0", Some(&mut kill));
    let (killed_bench, victim_run) = killed.expect("a daemon was killed");
    let daemon = &lab[0];
    // The run the dead bench held: the one seen running when it was killed
    // (or, had that just ended, the next one it took) — exactly one.
    let all = runs_of_suite(daemon, id);
    let held: Vec<i64> = all
        .iter()
        .filter(|r| r["bench_id"] == killed_bench.as_str() && r["state"] == "interrupted")
        .filter_map(|r| r["id"].as_i64())
        .collect();
    assert_eq!(
        held.len(),
        1,
        "one run interrupted on {killed_bench} (seen running: {victim_run}): {held:?}"
    );
    let killed_run = held[0];

    // The suite as the lab records it.
    let suite = suite_status(daemon, id);
    assert_eq!(suite["state"], "finished", "{suite}");
    assert_eq!(suite["verdict"], "passed", "{suite}");
    assert_eq!(suite["counts"]["total"], RUNS, "{suite}");
    assert_eq!(suite["counts"]["passed"], RUNS, "{suite}");
    assert!(
        suite["counts"]["requeued"].as_u64().unwrap_or(0) >= 1,
        "{suite}"
    );
    let entries = suite["runs"].as_array().expect("runs").clone();
    assert_eq!(entries.len(), RUNS);
    let names: BTreeSet<&str> = entries.iter().filter_map(|e| e["name"].as_str()).collect();
    let expected: BTreeSet<String> = (0..RUNS)
        .map(|k| format!("r{k:02}-{}", PROFILES[k % PROFILES.len()]))
        .collect();
    assert_eq!(
        names,
        expected.iter().map(String::as_str).collect::<BTreeSet<_>>()
    );
    let entry_runs: BTreeSet<i64> = entries
        .iter()
        .filter_map(|e| e["run_id"].as_i64())
        .collect();
    assert_eq!(entry_runs.len(), RUNS, "one run id per entry, none shared");
    for e in &entries {
        assert_eq!(e["state"], "completed", "{e}");
        assert_eq!(e["verdict"], "pass", "{e}");
    }

    // The killed daemon's run: interrupted, kept in the record, and its entry
    // ran again elsewhere (attempt 2).
    let interrupted = daemon.run(killed_run);
    assert_eq!(interrupted["state"], "interrupted", "{interrupted}");
    assert_eq!(interrupted["bench_id"], killed_bench.as_str());
    assert!(
        interrupted["reason"]
            .as_str()
            .unwrap_or_default()
            .contains(&killed_bench),
        "the reason names the bench: {interrupted}"
    );
    let retried: Vec<&Value> = entries
        .iter()
        .filter(|e| e["attempt"].as_u64().unwrap_or(1) > 1)
        .collect();
    assert!(!retried.is_empty(), "the interrupted run was re-queued");
    for e in &retried {
        assert_ne!(e["bench_id"], killed_bench.as_str(), "{e}");
        assert!(!entry_runs.contains(&killed_run));
    }

    // Every run of the suite in the records: the 60 entries' runs, plus only
    // interrupted attempts — nothing lost, nothing run twice.
    let mut per_bench: BTreeMap<String, usize> = BTreeMap::new();
    let mut interrupted_runs = 0;
    for r in &all {
        let rid = r["id"].as_i64().expect("id");
        if entry_runs.contains(&rid) {
            assert_eq!(r["state"], "completed", "{r}");
            assert_eq!(r["metrics"]["samples"], (RUN_S * 1000.0) as u64, "{r}");
            assert_eq!(r["metrics"]["sequence"]["missing_samples"], 0, "{r}");
            *per_bench
                .entry(r["bench_id"].as_str().unwrap_or("?").to_owned())
                .or_default() += 1;
        } else {
            assert_eq!(r["state"], "interrupted", "a run beside the entries: {r}");
            interrupted_runs += 1;
        }
    }
    assert_eq!(all.len(), RUNS + interrupted_runs, "{all:?}");
    assert_eq!(
        interrupted_runs as u64,
        suite["counts"]["requeued"].as_u64().unwrap_or(0)
    );
    // The profile's benches took its runs, and every live bench took some.
    for (bench, count) in &per_bench {
        assert!(*count > 0, "{bench}");
    }
    for (id_, _) in benches.iter().filter(|(b, _)| *b != killed_bench) {
        assert!(
            per_bench.contains_key(id_),
            "{id_} ran nothing: {per_bench:?}"
        );
    }
    // The CLI's table: a row per entry and the verdict line.
    let rows = lines.iter().filter(|l| l.starts_with('r')).count();
    assert_eq!(rows, RUNS, "{}", lines.join("\n"));
    assert!(
        lines
            .last()
            .is_some_and(|l| l.contains("passed") && l.contains("60 runs")),
        "{}",
        lines.join("\n")
    );
    // Every daemon of the lab sees the dead bench as not alive.
    let other = (1..BENCHES)
        .find(|n| format!("rig-{n}") != killed_bench)
        .expect("a live daemon besides rig-0");
    let benches_now = lab[other].get("/api/v1/benches").json();
    let dead = benches_now["benches"]
        .as_array()
        .into_iter()
        .flatten()
        .find(|b| b["id"] == killed_bench.as_str())
        .cloned()
        .expect("the dead bench is listed");
    assert_eq!(dead["alive"], false, "{dead}");
    drop(lab);
    drop(db);

    // The same suite on one bench serving every profile, in sequence.
    let solo_db = PgDatabase::create("solo");
    let solo = Daemon::start(
        &root.path().join("solo"),
        &[
            "--emulate",
            "--db",
            &solo_db.url,
            "--bench-id",
            "solo",
            "--heartbeat-timeout-ms",
            "1000",
        ],
    );
    solo.wait_connected(Duration::from_secs(30));
    let (solo_id, _, solo_wall) = run_suite(root.path(), "solo", &solo, "solo", None);
    let solo_suite = suite_status(&solo, solo_id);
    assert_eq!(solo_suite["verdict"], "passed", "{solo_suite}");
    println!(
        "lab suite: {RUNS} runs of {RUN_S} s on {BENCHES} benches (one killed) in {:.1} s; \
         on one bench in sequence {:.1} s; ratio sequential / lab = {:.2} \
         (per bench: {per_bench:?}; {} cores)",
        wall.as_secs_f64(),
        solo_wall.as_secs_f64(),
        solo_wall.as_secs_f64() / wall.as_secs_f64(),
        thread::available_parallelism().map_or(0, |n| n.get()),
    );
}

#[test]
fn a_lease_refuses_other_holders_and_every_daemon_lists_it() {
    let _one = ONE_LAB_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let root = tempfile::tempdir().expect("temp dir");
    let db = PgDatabase::create("lease");
    let lab = start_lab(
        root.path(),
        &db,
        &[
            ("rig-a".to_owned(), "multi-pma-4"),
            ("rig-b".to_owned(), "multi-pma-4"),
        ],
    );
    let (a, b) = (&lab[0], &lab[1]);
    let lease = a.post(
        "/api/v1/benches/rig-a/lease",
        &json!({"holder": "alice", "why": "calibration", "duration_s": 600}).to_string(),
    );
    assert_eq!(lease.status, 201, "{}", lease.text);
    assert_eq!(lease.json()["holder"], "alice", "{}", lease.text);

    // Bob's run on rig-a, through either daemon: 409 naming alice.
    let mut run = ankle_e2e::sine_run("multi-pma-4", 15.0, 1.0, 1.0);
    run["bench"] = json!("rig-a");
    run["submitted_by"] = json!("bob");
    for d in [a, b] {
        let refused = d.post("/api/v1/runs", &run.to_string());
        assert_eq!(refused.status, 409, "{}", refused.text);
        let message = refused.json()["message"]
            .as_str()
            .unwrap_or_default()
            .to_owned();
        assert!(
            message.contains("leased by alice") && message.contains("calibration"),
            "{message}"
        );
    }
    // Bob cannot take or release alice's lease; alice renews it (200).
    let bobs = b.post(
        "/api/v1/benches/rig-a/lease",
        &json!({"holder": "bob", "why": "tests", "duration_s": 60}).to_string(),
    );
    assert_eq!(bobs.status, 409, "{}", bobs.text);
    assert!(bobs.text.contains("alice"), "{}", bobs.text);
    assert_eq!(
        b.delete(
            "/api/v1/benches/rig-a/lease",
            &json!({"holder": "bob"}).to_string()
        )
        .status,
        409
    );
    let renewed = b.post(
        "/api/v1/benches/rig-a/lease",
        &json!({"holder": "alice", "why": "calibration", "duration_s": 900}).to_string(),
    );
    assert_eq!(renewed.status, 200, "{}", renewed.text);
    // An unknown bench: 404, for a lease and for a run.
    assert_eq!(
        a.post(
            "/api/v1/benches/rig-z/lease",
            &json!({"holder": "alice", "duration_s": 60}).to_string()
        )
        .status,
        404
    );
    let mut nowhere = run.clone();
    nowhere["bench"] = json!("rig-z");
    assert_eq!(a.post("/api/v1/runs", &nowhere.to_string()).status, 404);

    // Every daemon lists both benches and alice's lease on rig-a.
    for d in [a, b] {
        let benches = d.get("/api/v1/benches").json();
        let list = benches["benches"].as_array().cloned().unwrap_or_default();
        let find = |id: &str| {
            list.iter()
                .find(|x| x["id"] == id)
                .cloned()
                .unwrap_or_else(|| panic!("{id} not listed: {benches}"))
        };
        let (ra, rb) = (find("rig-a"), find("rig-b"));
        assert_eq!(ra["lease"]["holder"], "alice", "{ra}");
        assert_eq!(ra["lease"]["why"], "calibration", "{ra}");
        assert!(ra["lease"]["until"].is_string(), "{ra}");
        assert_eq!(rb["lease"], Value::Null, "{rb}");
        assert_eq!(ra["alive"], true, "{ra}");
        assert_eq!(rb["alive"], true, "{rb}");
        assert!(ra["api_url"].as_str().is_some_and(|u| u == a.url), "{ra}");
    }

    // Alice's own run goes to rig-a.
    let mut alices = run.clone();
    alices["submitted_by"] = json!("alice");
    let id = b.submit(&alices);
    let done = b.wait_finished(id, Duration::from_secs(60));
    assert_eq!(done["state"], "completed", "{done}");
    assert_eq!(done["bench_id"], "rig-a", "{done}");
    assert_eq!(done["submitted_by"], "alice", "{done}");

    // Released: bob's run is accepted.
    assert_eq!(
        a.delete(
            "/api/v1/benches/rig-a/lease",
            &json!({"holder": "alice"}).to_string()
        )
        .status,
        204
    );
    let id = a.submit(&run);
    let done = a.wait_finished(id, Duration::from_secs(60));
    assert_eq!(done["state"], "completed", "{done}");
    assert_eq!(done["bench_id"], "rig-a", "{done}");
}
