//! Fresh PostgreSQL databases for the tests, on the server that
//! `scripts/postgres.sh start` runs (its URL in `ANKLE_TEST_PG_URL`;
//! `scripts/test.sh` starts it and exports it).
//!
//! Each [`PgDatabase`] is a new database, created with the `psql` client
//! and dropped (`WITH (FORCE)`) when the value is dropped. No server is a
//! test failure, never a skip.

use std::process::Command;
use std::sync::atomic::{AtomicU32, Ordering};

/// The variable holding the server URL.
pub const URL_VAR: &str = "ANKLE_TEST_PG_URL";

/// The test server's URL (`postgres://user@host:port/db`); panics naming
/// the command that starts one when it is not set.
pub fn server_url() -> String {
    match std::env::var(URL_VAR) {
        Ok(url) if !url.trim().is_empty() => url.trim().to_owned(),
        _ => panic!(
            "{URL_VAR} is not set: start the test server with \
             `export {URL_VAR}=$(scripts/postgres.sh start)` (scripts/test.sh does)"
        ),
    }
}

/// `url` with its database (the path) replaced by `db`.
pub fn with_database(url: &str, db: &str) -> String {
    let (base, query) = match url.split_once('?') {
        Some((b, q)) => (b, Some(q)),
        None => (url, None),
    };
    let authority_start = base.find("://").map_or(0, |i| i + 3);
    let server = match base[authority_start..].find('/') {
        Some(i) => &base[..authority_start + i],
        None => base,
    };
    match query {
        Some(q) => format!("{server}/{db}?{q}"),
        None => format!("{server}/{db}"),
    }
}

fn psql(url: &str, sql: &str) -> Result<String, String> {
    let psql = std::env::var("ANKLE_TEST_PSQL").unwrap_or_else(|_| "psql".into());
    let out = Command::new(&psql)
        .args([
            "-X",
            "-q",
            "-t",
            "-A",
            "-v",
            "ON_ERROR_STOP=1",
            "-d",
            url,
            "-c",
            sql,
        ])
        .output()
        .map_err(|e| format!("cannot run {psql}: {e}"))?;
    if out.status.success() {
        Ok(String::from_utf8_lossy(&out.stdout).trim().to_owned())
    } else {
        Err(format!(
            "{psql} {sql:?}: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        ))
    }
}

/// A database of its own on the test server, dropped with the value.
#[derive(Debug)]
pub struct PgDatabase {
    /// Its name.
    pub name: String,
    /// Its URL, for `ankle-daemon --db`.
    pub url: String,
    server: String,
}

static COUNTER: AtomicU32 = AtomicU32::new(0);

impl PgDatabase {
    /// Create a fresh database named after `label` (letters, digits and `_`
    /// kept), this process and a counter; panics when the server refuses.
    pub fn create(label: &str) -> Self {
        let server = server_url();
        let label: String = label
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() {
                    c.to_ascii_lowercase()
                } else {
                    '_'
                }
            })
            .take(30)
            .collect();
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let name = format!("t{}_{n}_{label}", std::process::id());
        psql(&server, &format!("CREATE DATABASE \"{name}\""))
            .unwrap_or_else(|e| panic!("cannot create a test database on {server}: {e}"));
        Self {
            url: with_database(&server, &name),
            name,
            server,
        }
    }

    /// Run one SQL statement on this database; its rows as `psql -tA` prints them.
    pub fn query(&self, sql: &str) -> String {
        psql(&self.url, sql).unwrap_or_else(|e| panic!("{e}"))
    }
}

impl Drop for PgDatabase {
    fn drop(&mut self) {
        if let Err(e) = psql(
            &self.server,
            &format!("DROP DATABASE IF EXISTS \"{}\" WITH (FORCE)", self.name),
        ) {
            eprintln!("leaving test database {}: {e}", self.name);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::with_database;

    #[test]
    fn the_database_of_a_url_is_replaced() {
        assert_eq!(
            with_database("postgres://postgres@127.0.0.1:5432/postgres", "t1"),
            "postgres://postgres@127.0.0.1:5432/t1"
        );
        assert_eq!(
            with_database("postgres://u@h:1", "t1"),
            "postgres://u@h:1/t1"
        );
        assert_eq!(
            with_database("postgresql://u@h:1/x?sslmode=disable", "t1"),
            "postgresql://u@h:1/t1?sslmode=disable"
        );
    }
}
