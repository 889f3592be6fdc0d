//! Databases for tests: SQLite always, PostgreSQL on the server
//! `ANKLE_TEST_PG_URL` names (each caller gets its own fresh database
//! there). With `CI` set and no `ANKLE_TEST_PG_URL` a caller fails — CI
//! must never skip the PostgreSQL half silently; on a developer's machine
//! without it the PostgreSQL half is skipped with a printed line.

use std::sync::atomic::{AtomicU32, Ordering};

use super::{Backend, default_db_url};

/// The environment variable naming a PostgreSQL server for the tests.
pub const PG_URL_VAR: &str = "ANKLE_TEST_PG_URL";

/// A database for one test.
pub(crate) struct TestDb {
    /// Its `--db` URL.
    pub(crate) url: String,
    /// Its engine.
    pub(crate) backend: Backend,
    _dir: Option<tempfile::TempDir>,
}

static SEQ: AtomicU32 = AtomicU32::new(0);

/// `server_url` with its database replaced by `db`.
pub(crate) fn with_database(server_url: &str, db: &str) -> String {
    let (base, query) = match server_url.split_once('?') {
        Some((b, q)) => (b, Some(q)),
        None => (server_url, None),
    };
    let after_scheme = base.find("://").map_or(0, |i| i + 3);
    let host_end = base[after_scheme..]
        .find('/')
        .map_or(base.len(), |i| after_scheme + i);
    let mut url = format!("{}/{db}", &base[..host_end]);
    if let Some(q) = query {
        url.push('?');
        url.push_str(q);
    }
    url
}

/// A fresh PostgreSQL database, when the environment names a server.
async fn postgres_db() -> Option<TestDb> {
    let Ok(server) = std::env::var(PG_URL_VAR) else {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI is set but {PG_URL_VAR} is not: the PostgreSQL half of the store tests would be skipped \
             (scripts/postgres.sh starts a server and sets it)"
        );
        println!("{PG_URL_VAR} is not set: PostgreSQL tests skipped on this machine");
        return None;
    };
    sqlx::any::install_default_drivers();
    let name = format!(
        "ankle_test_{}_{}_{}",
        std::process::id(),
        SEQ.fetch_add(1, Ordering::Relaxed),
        chrono::Utc::now().timestamp_micros()
    );
    let mut conn = <sqlx::AnyConnection as sqlx::Connection>::connect(&server)
        .await
        .unwrap_or_else(|e| panic!("{PG_URL_VAR}={server}: cannot connect: {e}"));
    sqlx::query(&format!("CREATE DATABASE {name}"))
        .execute(&mut conn)
        .await
        .unwrap_or_else(|e| panic!("CREATE DATABASE on {server}: {e}"));
    Some(TestDb {
        url: with_database(&server, &name),
        backend: Backend::Postgres,
        _dir: None,
    })
}

/// A fresh database of every backend available (see the module documentation).
pub(crate) async fn test_dbs() -> Vec<TestDb> {
    let dir = tempfile::tempdir().expect("temp dir");
    let sqlite = TestDb {
        url: default_db_url(dir.path()).expect("sqlite url"),
        backend: Backend::Sqlite,
        _dir: Some(dir),
    };
    let mut dbs = vec![sqlite];
    dbs.extend(postgres_db().await);
    dbs
}
