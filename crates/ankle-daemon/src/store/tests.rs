//! The store's tests, each on both backends ([`super::testdb`]).

use std::fs;
use std::time::Duration;

use ankle_analysis::{RunInputs, SampleRow};
use ankle_protocol::Telemetry;
use sqlx::Row;

use super::lab::{Heartbeat, LeaseReleased, LeaseTaken};
use super::pruning::FileBounds;
use super::suites::{NewEntry, OnInterrupt};
use super::testdb::{test_dbs, with_database};
use super::*;
use crate::record::TrajectoryRequest;

fn request() -> RunRequest {
    RunRequest {
        profile: "multi-pma-4".into(),
        trajectory: TrajectoryRequest::Sine {
            amplitude_deg: 20.0,
            omega_rad_s: 1.0,
            offset_deg: 0.0,
            duration_s: 12.0,
        },
        load_kg: Some(3.0),
        seed: Some(1),
        gains: None,
        controller: None,
        limits: Default::default(),
        faults: Vec::new(),
        bench: None,
        submitted_by: None,
    }
}

fn by(submitter: &str) -> RunRequest {
    RunRequest {
        submitted_by: Some(submitter.into()),
        ..request()
    }
}

fn telemetry(i: u32) -> Telemetry {
    Telemetry {
        mcu_time_us: u64::from(i) * 1000,
        sample_seq: i,
        encoder_counts: i as i32,
        desired_angle_mdeg: 1000,
        ..Telemetry::default()
    }
}

fn serves() -> Vec<String> {
    vec!["multi-pma-4".into()]
}

async fn insert(store: &Store, request: &RunRequest) -> i64 {
    store
        .insert_run(NewRun {
            request,
            bench_id: request.bench.as_deref(),
            suite_id: None,
        })
        .await
        .expect("insert")
}

/// A suite's two entries, `one` and `two`, both `req` on any bench.
fn one_and_two(req: &RunRequest) -> [NewEntry<'_>; 2] {
    ["one", "two"].map(|name| NewEntry {
        name,
        request: req,
        bench_id: None,
    })
}

fn beat() -> Heartbeat {
    Heartbeat {
        profile: "multi-pma-4".into(),
        firmware: Some("ankle-fw 1.0".into()),
        state: "Disarmed".into(),
        link: "connected".into(),
        api_url: "http://127.0.0.1:1".into(),
        current_run: None,
    }
}

fn completed(store: &Store, id: i64) -> RunOutcome {
    RunOutcome {
        state: RunState::Completed,
        metrics: store.metrics_from_samples(id).expect("metrics"),
        measurements: Vec::new(),
        verdict: Verdict::Pass,
        reason: None,
    }
}

#[tokio::test]
async fn a_running_run_is_interrupted_at_reopen_and_keeps_its_samples() -> anyhow::Result<()> {
    for db in test_dbs().await {
        let dir = tempfile::tempdir()?;
        let id = {
            let store = Store::open(&db.url, dir.path(), "rig-1").await?;
            let id = insert(&store, &request()).await;
            store.set_running(id, &now_rfc3339()).await?;
            let mut w = SampleWriter::create(&store.samples_path(id), &RunInputs::default())?;
            for i in 0..10 {
                w.write(&SampleRow::from_telemetry(&telemetry(i)).with_host_rx_us(u64::from(i)))?;
            }
            w.finish()?;
            // A crash in the middle of a row: the file as a writer leaves
            // it, a flushed but unfinished zstd stream, its text ending in
            // half a row.
            use std::io::{Read as _, Write as _};
            let mut text = String::new();
            ankle_analysis::samples_file::open(&store.samples_path(id))?
                .read_to_string(&mut text)?;
            text.push_str("123,45");
            let mut z = zstd::Encoder::new(fs::File::create(store.samples_path(id))?, 3)?;
            z.write_all(text.as_bytes())?;
            z.flush()?;
            drop(z);
            id
        };
        let store = Store::open(&db.url, dir.path(), "rig-1").await?;
        let run = store
            .get_run(id)
            .await?
            .ok_or_else(|| anyhow::anyhow!("run gone"))?;
        assert_eq!(run.state, RunState::Interrupted, "{:?}", db.backend);
        assert_eq!(run.request, request());
        assert_eq!(run.bench_id.as_deref(), Some("rig-1"));
        assert_eq!(run.submitted_by, "anonymous");
        assert_eq!(run.metrics.map(|m| m.analysis.samples), Some(10));
        let mut text = String::new();
        std::io::Read::read_to_string(
            &mut ankle_analysis::samples_file::open(&store.samples_path(id))?,
            &mut text,
        )?;
        assert!(ankle_analysis::samples_file::is_zstd(
            &store.samples_path(id)
        )?);
        assert_eq!(
            text.lines().count(),
            13,
            "schema and run lines, header and the 10 complete rows"
        );
        assert_eq!(run.verdict, Some(Verdict::Fail));
        let files = store.run_files(id).await?.expect("files");
        assert_eq!(files.samples, store.samples_path(id));
    }
    Ok(())
}

#[tokio::test]
async fn queued_runs_end_with_one_bench_and_stay_for_the_lab() -> anyhow::Result<()> {
    for db in test_dbs().await {
        let dir = tempfile::tempdir()?;
        let id = {
            let store = Store::open(&db.url, dir.path(), "rig-1").await?;
            insert(&store, &request()).await
        };
        let store = Store::open(&db.url, dir.path(), "rig-1").await?;
        let state = store.get_run(id).await?.map(|r| r.state);
        match db.backend {
            Backend::Sqlite => assert_eq!(state, Some(RunState::Interrupted)),
            Backend::Postgres => assert_eq!(state, Some(RunState::Queued)),
        }
    }
    Ok(())
}

#[test]
fn a_server_url_gets_its_database_replaced() {
    assert_eq!(
        with_database("postgres://u@h:5/postgres", "t1"),
        "postgres://u@h:5/t1"
    );
    assert_eq!(
        with_database("postgres://u@h:5", "t1"),
        "postgres://u@h:5/t1"
    );
    assert_eq!(
        with_database("postgresql://u@h/x?sslmode=disable", "t1"),
        "postgresql://u@h/t1?sslmode=disable"
    );
}

#[tokio::test]
async fn runs_are_paged_newest_first() -> anyhow::Result<()> {
    for db in test_dbs().await {
        let dir = tempfile::tempdir()?;
        let store = Store::open(&db.url, dir.path(), "rig-1").await?;
        for _ in 0..5 {
            insert(&store, &request()).await;
        }
        let page = store.list_runs(2, 2).await?;
        assert_eq!(page.total, 5);
        let ids: Vec<i64> = page.runs.iter().map(|r| r.id).collect();
        assert_eq!(ids, vec![3, 2], "{:?}", db.backend);
    }
    Ok(())
}

#[tokio::test]
async fn retention_deletes_files_and_rows_of_old_finished_runs_only() -> anyhow::Result<()> {
    for db in test_dbs().await {
        let dir = tempfile::tempdir()?;
        let store = Store::open(&db.url, dir.path(), "rig-1").await?;
        let mut ids = Vec::new();
        for _ in 0..5 {
            ids.push(insert(&store, &request()).await);
        }
        for &id in &ids[..4] {
            store.set_running(id, &now_rfc3339()).await?;
            fs::write(store.samples_path(id), "")?;
            fs::write(store.recording_path(id), "rrd")?;
            store
                .append_event(
                    id,
                    &RunEvent {
                        at: now_rfc3339(),
                        bench_time_us: None,
                        kind: crate::record::RunEventKind::Run,
                        text: "t".into(),
                    },
                )
                .await?;
            store.finish_run(id, &completed(&store, id)).await?;
        }
        // ids[4] stays queued.
        let deleted = store.prune_finished(2).await?;
        assert_eq!(deleted, vec![ids[1], ids[0]]);
        for &id in &ids[..2] {
            assert!(store.get_run(id).await?.is_none());
            assert!(!store.samples_path(id).exists());
            assert!(!store.recording_path(id).exists());
        }
        for &id in &ids[2..] {
            assert!(store.get_run(id).await?.is_some());
        }
        assert!(store.samples_path(ids[3]).exists());
        let orphans: i64 = sqlx::query(
            "SELECT COUNT(*) FROM run_events WHERE run_id NOT IN (SELECT id FROM runs)",
        )
        .fetch_one(store.pool())
        .await?
        .try_get(0)?;
        assert_eq!(orphans, 0);
    }
    Ok(())
}

/// Table → sorted column names of the store's schema.
async fn columns(store: &Store) -> anyhow::Result<Vec<(String, Vec<String>)>> {
    let sql = match store.backend() {
        Backend::Sqlite => {
            "SELECT m.name, p.name FROM sqlite_master m, pragma_table_info(m.name) p
             WHERE m.type = 'table' AND m.name NOT LIKE 'sqlite_%' ORDER BY m.name, p.name"
        }
        Backend::Postgres => {
            "SELECT CAST(table_name AS TEXT), CAST(column_name AS TEXT) FROM information_schema.columns
             WHERE table_schema = current_schema() ORDER BY 1, 2"
        }
    };
    let mut tables: Vec<(String, Vec<String>)> = Vec::new();
    for row in sqlx::query(sql).fetch_all(store.pool()).await? {
        let (table, column): (String, String) = (row.try_get(0)?, row.try_get(1)?);
        match tables.last_mut() {
            Some((t, cols)) if *t == table => cols.push(column),
            _ => tables.push((table, vec![column])),
        }
    }
    Ok(tables)
}

#[tokio::test]
async fn both_backends_have_the_same_tables_and_columns() -> anyhow::Result<()> {
    let mut schemas = Vec::new();
    for db in test_dbs().await {
        let dir = tempfile::tempdir()?;
        let store = Store::open(&db.url, dir.path(), "rig-1").await?;
        schemas.push((db.backend, columns(&store).await?));
    }
    let (_, sqlite) = &schemas[0];
    let runs = sqlite
        .iter()
        .find(|(t, _)| t == "runs")
        .expect("runs table");
    for c in [
        "bench_id",
        "profile",
        "submitted_by",
        "suite_id",
        "samples_path",
        "recording_path",
    ] {
        assert!(runs.1.iter().any(|x| x == c), "runs.{c}");
    }
    for t in ["benches", "leases", "suites", "suite_runs", "run_events"] {
        assert!(sqlite.iter().any(|(x, _)| x == t), "table {t}");
    }
    if let Some((_, pg)) = schemas.get(1) {
        assert_eq!(sqlite, pg);
    }
    Ok(())
}

#[tokio::test]
async fn two_benches_claiming_at_once_take_every_run_exactly_once() -> anyhow::Result<()> {
    for db in test_dbs().await {
        let dir_a = tempfile::tempdir()?;
        let dir_b = tempfile::tempdir()?;
        let a = Store::open(&db.url, dir_a.path(), "rig-a").await?;
        let b = Store::open(&db.url, dir_b.path(), "rig-b").await?;
        let mut ids = Vec::new();
        for _ in 0..30 {
            ids.push(insert(&a, &request()).await);
        }
        // A run for another profile stays; one for rig-b goes to rig-b only.
        let other = insert(
            &a,
            &RunRequest {
                profile: "s-pma".into(),
                ..request()
            },
        )
        .await;
        let pinned = insert(
            &a,
            &RunRequest {
                bench: Some("rig-b".into()),
                ..request()
            },
        )
        .await;
        let take = |store: Store| async move {
            let mut got = Vec::new();
            while let Some(c) = store.claim_next(&serves()).await.expect("claim") {
                got.push(c.id);
                tokio::task::yield_now().await;
            }
            got
        };
        let (got_a, got_b) = tokio::join!(take(a.clone()), take(b.clone()));
        let mut all: Vec<i64> = got_a.iter().chain(&got_b).copied().collect();
        all.sort_unstable();
        let mut expected = ids.clone();
        expected.push(pinned);
        expected.sort_unstable();
        assert_eq!(all, expected, "{:?}: every run once", db.backend);
        assert!(got_b.contains(&pinned) && !got_a.contains(&pinned));
        let run = a.get_run(ids[0]).await?.expect("run");
        assert_eq!(run.state, RunState::Running);
        let holder = if got_a.contains(&ids[0]) {
            "rig-a"
        } else {
            "rig-b"
        };
        assert_eq!(run.bench_id.as_deref(), Some(holder));
        let files = a.run_files(ids[0]).await?.expect("files");
        assert!(files.samples.ends_with(format!("runs/{}.csv.zst", ids[0])));
        assert_eq!(
            a.get_run(other).await?.map(|r| r.state),
            Some(RunState::Queued)
        );
        assert_eq!(a.queue_for_bench(&serves()).await?, Vec::<i64>::new());
    }
    Ok(())
}

#[tokio::test]
async fn a_lease_refuses_others_expires_and_is_released_by_its_holder() -> anyhow::Result<()> {
    for db in test_dbs().await {
        let dir = tempfile::tempdir()?;
        let store = Store::open(&db.url, dir.path(), "rig-a").await?;
        store.beat(&beat()).await?;
        let hour = Duration::from_secs(3600);
        let LeaseTaken::Granted { lease, renewed } = store
            .take_lease("rig-a", "alice", "calibration", hour)
            .await?
        else {
            panic!("not granted")
        };
        assert!(!renewed);
        assert_eq!(lease.holder, "alice");
        assert!(matches!(
            store.take_lease("rig-a", "alice", "more", hour).await?,
            LeaseTaken::Granted { renewed: true, .. }
        ));
        match store.take_lease("rig-a", "bob", "x", hour).await? {
            LeaseTaken::HeldBy(l) => {
                assert_eq!((l.holder.as_str(), l.why.as_str()), ("alice", "more"))
            }
            other => panic!("{other:?}"),
        }
        // The claim honours the lease: bob's run waits, alice's goes.
        let bobs = insert(&store, &by("bob")).await;
        let alices = insert(&store, &by("alice")).await;
        let claimed = store.claim_next(&serves()).await?.map(|c| c.id);
        assert_eq!(claimed, Some(alices));
        assert_eq!(store.claim_next(&serves()).await?.map(|c| c.id), None);
        let listed = store.benches().await?;
        assert_eq!(listed.len(), 1);
        assert!(listed[0].alive);
        assert_eq!(
            listed[0].lease.as_ref().map(|l| l.holder.as_str()),
            Some("alice")
        );
        assert!(matches!(
            store.release_lease("rig-a", "bob").await?,
            LeaseReleased::HeldBy(_)
        ));
        assert_eq!(
            store.release_lease("rig-a", "alice").await?,
            LeaseReleased::Released
        );
        assert_eq!(store.claim_next(&serves()).await?.map(|c| c.id), Some(bobs));
        // An expired lease is nobody's.
        store
            .take_lease("rig-a", "carol", "", Duration::from_millis(1))
            .await?;
        tokio::time::sleep(Duration::from_millis(5)).await;
        assert!(store.lease_of("rig-a").await?.is_none());
        assert!(matches!(
            store.take_lease("rig-a", "dave", "", hour).await?,
            LeaseTaken::Granted { renewed: false, .. }
        ));
    }
    Ok(())
}

#[tokio::test]
async fn a_bench_whose_heartbeat_expired_has_its_run_interrupted_by_another() -> anyhow::Result<()>
{
    for db in test_dbs().await {
        let dir_a = tempfile::tempdir()?;
        let dir_b = tempfile::tempdir()?;
        let a = Store::open(&db.url, dir_a.path(), "rig-a").await?;
        let b = Store::open(&db.url, dir_b.path(), "rig-b").await?;
        a.beat(&beat()).await?;
        b.beat(&beat()).await?;
        let id = insert(&a, &request()).await;
        assert_eq!(b.claim_next(&serves()).await?.map(|c| c.id), Some(id));
        // Alive: nothing happens.
        assert!(a.reap_expired().await?.is_empty());
        sqlx::query("UPDATE benches SET expires_at_ms = $1 WHERE id = 'rig-b'")
            .bind(now_ms() - 1)
            .execute(a.pool())
            .await?;
        // Its own daemon never reaps itself.
        assert!(b.reap_expired().await?.is_empty());
        assert_eq!(a.reap_expired().await?, vec![id]);
        assert!(a.reap_expired().await?.is_empty(), "once");
        let run = a.get_run(id).await?.expect("run");
        assert_eq!(run.state, RunState::Interrupted);
        let reason = run.reason.unwrap_or_default();
        assert!(
            reason.starts_with("bench rig-b stopped answering: heartbeat expired at "),
            "{reason}"
        );
        let benches = a.benches().await?;
        assert_eq!(
            benches
                .iter()
                .map(|r| (r.id.as_str(), r.alive))
                .collect::<Vec<_>>(),
            [("rig-a", true), ("rig-b", false)]
        );
        // The late end of the dead bench's daemon does not overwrite it.
        let late = b.finish_run(id, &completed(&b, id)).await?;
        assert!(!late.recorded);
    }
    Ok(())
}

#[tokio::test]
async fn an_interrupted_suite_run_is_requeued_once_per_attempt_or_reported() -> anyhow::Result<()> {
    for db in test_dbs().await {
        let dir = tempfile::tempdir()?;
        let store = Store::open(&db.url, dir.path(), "rig-a").await?;
        let req = request();
        let entries = one_and_two(&req);
        let (requeue, runs) = store
            .create_suite("paper", OnInterrupt::Requeue, &entries)
            .await?;
        let (report, report_runs) = store
            .create_suite("robust", OnInterrupt::Report, &entries[..1])
            .await?;
        assert_eq!(
            store.get_run(runs[0]).await?.and_then(|r| r.suite_id),
            Some(requeue)
        );
        let mut current = runs[0];
        for attempt in 1..=MAX_ATTEMPTS {
            let suite = store.get_suite(requeue).await?.expect("suite");
            assert_eq!(suite.entries[0].run_id, current);
            assert_eq!(suite.entries[0].attempt, attempt);
            store.set_running(current, &now_rfc3339()).await?;
            let done = store.interrupt(current, "bench gone", "test").await?;
            assert!(done.recorded);
            match done.requeued {
                Some(new) => {
                    assert!(attempt < MAX_ATTEMPTS);
                    let run = store.get_run(new).await?.expect("new run");
                    assert_eq!(run.state, RunState::Queued);
                    assert_eq!(run.request, req);
                    current = new;
                }
                None => assert_eq!(attempt, MAX_ATTEMPTS, "attempts used up"),
            }
        }
        let suite = store.get_suite(requeue).await?.expect("suite");
        assert_eq!(suite.entries[0].state, Some(RunState::Interrupted));
        assert_eq!(suite.entries[1].state, Some(RunState::Queued));
        let done = store
            .interrupt(report_runs[0], "bench gone", "test")
            .await?;
        assert_eq!(done.requeued, None);
        let suite = store.get_suite(report).await?.expect("suite");
        assert_eq!(suite.entries[0].attempt, 1);
        // A stop with one bench keeps the queued runs of requeue suites.
        let stopping = store.queued_interrupted_by_stop().await?;
        match db.backend {
            Backend::Sqlite => assert!(!stopping.contains(&runs[1])),
            Backend::Postgres => assert!(stopping.is_empty()),
        }
    }
    Ok(())
}

// Retention (store/pruning.rs).

/// The run starts and leaves its two files (1000 bytes each).
async fn start_with_files(store: &Store, id: i64) {
    store
        .set_running(id, &now_rfc3339())
        .await
        .expect("running");
    fs::create_dir_all(store.data_dir().join("runs")).expect("runs dir");
    fs::write(store.samples_path(id), vec![b'x'; 1000]).expect("samples");
    fs::write(store.recording_path(id), vec![b'r'; 1000]).expect("recording");
}

async fn complete(store: &Store, id: i64) {
    let outcome = completed(store, id);
    store.finish_run(id, &outcome).await.expect("finish");
}

fn kept(store: &Store, id: i64) -> bool {
    store.samples_path(id).exists() && store.recording_path(id).exists()
}

const ALL_BYTES: FileBounds = FileBounds {
    keep_days: None,
    keep_bytes: Some(0),
};

#[tokio::test]
async fn retention_spares_runs_in_progress_and_the_runs_a_running_suite_needs() -> anyhow::Result<()>
{
    for db in test_dbs().await {
        let dir = tempfile::tempdir()?;
        let store = Store::open(&db.url, dir.path(), "rig-1").await?;
        let done = insert(&store, &request()).await;
        start_with_files(&store, done).await;
        complete(&store, done).await;
        let running = insert(&store, &request()).await;
        start_with_files(&store, running).await;
        // A queued run with files (as a re-queued one may have).
        let queued = insert(&store, &request()).await;
        fs::write(store.samples_path(queued), b"q")?;
        fs::write(store.recording_path(queued), b"q")?;
        let req = request();
        let entries = one_and_two(&req);
        let (_suite, members) = store
            .create_suite("s", OnInterrupt::Report, &entries)
            .await?;
        start_with_files(&store, members[0]).await;
        complete(&store, members[0]).await;
        start_with_files(&store, members[1]).await;

        // Every byte over the bound: only the finished run outside a
        // running suite loses its files.
        let pruned = store.prune_files(ALL_BYTES, crate::store::now_ms()).await?;
        let ids: Vec<(i64, &str, &str, u64)> = pruned
            .iter()
            .map(|p| (p.run_id, p.kind.as_str(), p.rule.as_str(), p.bytes))
            .collect();
        assert_eq!(
            ids,
            vec![
                (done, "samples", "keep-gb", 1000),
                (done, "recording", "keep-gb", 1000)
            ],
            "{:?}",
            db.backend
        );
        assert!(!store.samples_path(done).exists() && !store.recording_path(done).exists());
        for id in [running, members[0], members[1]] {
            assert!(kept(&store, id), "run {id} lost its files");
        }
        assert!(store.samples_path(queued).exists());
        // Recorded in the store and shown in the run's view.
        let view = store.get_run(done).await?.expect("run");
        assert_eq!(view.pruned.len(), 2);
        assert!(view.pruned.iter().all(|p| p.rule == "keep-gb"));
        assert!(
            store
                .get_run(running)
                .await?
                .expect("run")
                .pruned
                .is_empty()
        );
        assert_eq!(store.pruned_files(10).await?.len(), 2);

        // The suite done: its runs go too; the running run still stays.
        complete(&store, members[1]).await;
        let pruned = store.prune_files(ALL_BYTES, crate::store::now_ms()).await?;
        let runs: std::collections::BTreeSet<i64> = pruned.iter().map(|p| p.run_id).collect();
        assert_eq!(runs, [members[0], members[1]].into_iter().collect());
        assert!(kept(&store, running));
        // Nothing left to prune: a second pass removes nothing.
        assert!(
            store
                .prune_files(ALL_BYTES, crate::store::now_ms())
                .await?
                .is_empty()
        );
    }
    Ok(())
}

#[tokio::test]
async fn keep_days_removes_only_runs_finished_longer_ago_and_says_so() -> anyhow::Result<()> {
    for db in test_dbs().await {
        let dir = tempfile::tempdir()?;
        let store = Store::open(&db.url, dir.path(), "rig-1").await?;
        let id = insert(&store, &request()).await;
        start_with_files(&store, id).await;
        complete(&store, id).await;
        let one_day = FileBounds {
            keep_days: Some(1.0),
            keep_bytes: None,
        };
        let now = crate::store::now_ms();
        assert!(store.prune_files(one_day, now).await?.is_empty());
        assert!(kept(&store, id));
        // Two days later.
        let later = now + 2 * 86_400_000;
        let pruned = store.prune_files(one_day, later).await?;
        assert_eq!(pruned.len(), 2, "{:?}", db.backend);
        assert!(
            pruned
                .iter()
                .all(|p| p.rule == "keep-days" && p.run_id == id)
        );
        assert!(!store.samples_path(id).exists());
    }
    Ok(())
}
