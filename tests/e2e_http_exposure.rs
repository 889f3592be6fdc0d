//! The HTTP API as a lab would expose it, from the outside (a real daemon
//! on the emulated bench): no cross-site e-stop, no DNS rebinding, bounded
//! connections, a token that cannot be white space.

use std::io::{Read, Write};
use std::net::TcpStream;
use std::process::Command;
use std::time::{Duration, Instant};

use ankle_e2e::{Daemon, RELAXED_WATCHDOG, bin, profiles_dir, sine_run};

fn raw(daemon: &Daemon, request: &str) -> String {
    let addr = daemon.url.trim_start_matches("http://");
    let mut s = TcpStream::connect(addr).expect("connect");
    s.set_read_timeout(Some(Duration::from_secs(10)))
        .expect("timeout");
    s.write_all(request.as_bytes()).expect("write");
    let mut out = String::new();
    let _ = s.read_to_string(&mut out);
    out
}

fn status_of(response: &str) -> u16 {
    response
        .split_whitespace()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0)
}

#[test]
fn a_web_page_cannot_press_the_estop_or_submit_a_run() {
    let dir = tempfile::tempdir().expect("temp dir");
    let daemon = Daemon::start(dir.path(), &["--emulate"]);
    daemon.wait_connected(Duration::from_secs(20));
    let host = daemon.url.trim_start_matches("http://").to_owned();
    // The report's curl: a "simple" cross-site request.
    let estop = format!(
        "POST /api/v1/estop HTTP/1.1\r\nHost: {host}\r\nOrigin: http://evil.example\r\n\
         Content-Type: text/plain\r\nContent-Length: 1\r\nConnection: close\r\n\r\nx"
    );
    let answer = raw(&daemon, &estop);
    assert_eq!(status_of(&answer), 403, "{answer}");
    assert!(answer.contains("\"cross_origin\""), "{answer}");
    assert!(
        !answer
            .to_ascii_lowercase()
            .contains("access-control-allow-origin")
    );
    let body = sine_run("multi-pma-4", 20.0, 1.0, 1.0).to_string();
    let run = format!(
        "POST /api/v1/runs HTTP/1.1\r\nHost: {host}\r\nOrigin: http://evil.example\r\n\
         Content-Type: text/plain\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    );
    assert_eq!(status_of(&raw(&daemon, &run)), 403);
    // Without an Origin the text/plain body is still refused.
    let plain = format!(
        "POST /api/v1/runs HTTP/1.1\r\nHost: {host}\r\nContent-Type: text/plain\r\n\
         Content-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    );
    let answer = raw(&daemon, &plain);
    assert_eq!(status_of(&answer), 415, "{answer}");
    // DNS rebinding: the page's own name in Host.
    let rebound = "POST /api/v1/estop HTTP/1.1\r\nHost: rebind.evil.example:8080\r\n\
                   Content-Length: 0\r\nConnection: close\r\n\r\n";
    let answer = raw(&daemon, rebound);
    assert_eq!(status_of(&answer), 421, "{answer}");
    // Nothing happened on the bench.
    let bench = daemon.get("/api/v1/bench").json();
    assert_eq!(bench["runs"]["estop_latched"], false, "{bench}");
    assert_eq!(daemon.get("/api/v1/runs").json()["total"], 0);
}

#[test]
fn idle_connections_cannot_starve_the_daemon() {
    let dir = tempfile::tempdir().expect("temp dir");
    let daemon = Daemon::start(dir.path(), &["--emulate"]);
    let addr = daemon.url.trim_start_matches("http://").to_owned();
    // A client that got in first keeps being served during the flood.
    let mut admitted = TcpStream::connect(&addr).expect("connect");
    admitted
        .set_read_timeout(Some(Duration::from_secs(5)))
        .expect("timeout");
    let health = format!("GET /api/v1/health HTTP/1.1\r\nHost: {addr}\r\n\r\n");
    let ask = |s: &mut TcpStream| -> bool {
        if s.write_all(health.as_bytes()).is_err() {
            return false;
        }
        let mut buf = [0u8; 4096];
        matches!(s.read(&mut buf), Ok(n) if n > 0 && buf[..n].starts_with(b"HTTP/1.1 200"))
    };
    assert!(ask(&mut admitted));
    // 600 connections that never send a request (more than the limit, 512).
    let flood: Vec<TcpStream> = (0..600)
        .filter_map(|_| TcpStream::connect(&addr).ok())
        .collect();
    assert!(flood.len() > 512, "opened {}", flood.len());
    std::thread::sleep(Duration::from_millis(500));
    assert!(ask(&mut admitted), "an admitted connection is still served");
    // A connection beyond the limit is closed at once.
    let mut late = TcpStream::connect(&addr).expect("connect");
    late.set_read_timeout(Some(Duration::from_secs(5)))
        .expect("timeout");
    assert!(!ask(&mut late), "a connection beyond the limit is refused");
    // The header-read timeout (10 s) frees the idle ones.
    let start = Instant::now();
    loop {
        let mut fresh = TcpStream::connect(&addr).expect("connect");
        fresh
            .set_read_timeout(Some(Duration::from_secs(5)))
            .expect("timeout");
        if ask(&mut fresh) {
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "idle connections still hold the daemon after 20 s"
        );
        std::thread::sleep(Duration::from_millis(250));
    }
    // The idle connections were closed by the daemon.
    let mut first = flood.into_iter().next().expect("one");
    first
        .set_read_timeout(Some(Duration::from_secs(1)))
        .expect("timeout");
    let mut buf = [0u8; 16];
    assert!(matches!(first.read(&mut buf), Ok(0) | Err(_)));
}

#[test]
fn a_white_space_token_is_refused_at_start() {
    let dir = tempfile::tempdir().expect("temp dir");
    for token in ["   ", "", " s3cret "] {
        let out = Command::new(bin("ankle-daemon"))
            .arg("--data-dir")
            .arg(dir.path())
            .arg("--profiles")
            .arg(profiles_dir())
            .args([
                "--listen",
                "127.0.0.1:0",
                "--tcp",
                "127.0.0.1:9",
                "--token",
                token,
            ])
            .output()
            .expect("run ankle-daemon");
        assert!(!out.status.success(), "token {token:?} accepted");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            stderr.contains("white space") || stderr.contains("empty"),
            "{stderr}"
        );
    }
}

#[test]
fn protected_reads_need_the_token_and_health_does_not() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut daemon = Daemon::start(
        dir.path(),
        &[
            "--emulate",
            "--token",
            "s3cret",
            "--protect-reads",
            RELAXED_WATCHDOG[0],
            RELAXED_WATCHDOG[1],
        ],
    );
    for path in ["/api/v1/bench", "/api/v1/runs", "/api/v1/openapi.json"] {
        assert_eq!(daemon.get(path).status, 401, "{path}");
    }
    assert_eq!(daemon.get("/api/v1/health").status, 200);
    daemon.token = Some("s3cret".into());
    assert_eq!(daemon.get("/api/v1/bench").status, 200);
}
