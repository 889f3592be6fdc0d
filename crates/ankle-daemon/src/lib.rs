//! `ankle-daemon`: the host side of the ankle-hil bench.
//!
//! * [`link`]: the serial (or TCP) link to the bench MCU — handshake with the
//!   schema-fingerprint check, heartbeat with flow-control acknowledgement,
//!   reconnect with backoff, link-health counters.
//! * [`emulate`]: `--emulate` — start `ankle-emulator serve` as a child
//!   process on a pseudo-terminal and use it as the bench.
//! * [`runs`]: the run manager (one bench, one run at a time, a queue), the
//!   run model exposed over HTTP, measurements with limits and the verdict.
//! * [`record`]: the request and record model of a run (request, state,
//!   metrics, measurements, events) and the bounds of its fields.
//! * [`store`]: durable records — SQLite under `--data-dir` or a lab's
//!   PostgreSQL (sqlx), one samples CSV per run under `--data-dir`.
//! * [`lab`]: the bench's heartbeat row, the reaper of runs of benches that
//!   stopped answering, the lab queue's wake-ups (PostgreSQL LISTEN/NOTIFY).
//! * [`api`]: the axum HTTP API under `/api/v1`, SSE `/events`, OpenAPI
//!   generated from the handlers (utoipa), bearer-token guard.
//! * [`metrics`]: `GET /metrics` (Prometheus text): link, runs, queue,
//!   ingest, HTTP requests, store pool.
//! * [`observer`]: the [`observer::RunObserver`] hook (e.g. the rerun recorder).
//! * [`records`]: a run's samples as Parquet and MCAP, a suite's as one
//!   Parquet table, produced on request and streamed.
//! * [`rerun`]: the rerun recording of every run (`.rrd`, `--rerun` live viewer).
//! * [`twin`]: every run held against its model (the emulator binary's
//!   `twin`), and a bench's calibrations (its `calibrate`), as child processes.
//! * [`console`]: the bench console, one page at `/`; [`viewer`]: rerun's web
//!   viewer in it and the gRPC proxy it reads the live run from.
//! * [`client`]: `ankle-daemon run …`, the operator's command-line client.
//! * [`suite_file`]: suite files (`bench-configs/suites/*.toml`) → the
//!   `POST /api/v1/suites` body; [`suite_client`]: `ankle-daemon suite FILE`.

pub mod api;
pub mod cli;
pub mod client;
pub mod clock;
pub mod console;
pub mod emulate;
pub mod events;
pub mod lab;
pub mod link;
pub mod metrics;
pub mod observer;
pub mod record;
pub mod records;
pub mod rerun;
pub mod runs;
pub mod server;
pub mod store;
pub mod suite_client;
pub mod suite_file;
pub mod tracing_http;
pub mod twin;
pub mod viewer;
