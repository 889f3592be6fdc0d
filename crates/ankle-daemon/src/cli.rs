//! Command line of `ankle-daemon` (clap).

use std::net::SocketAddr;
use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

/// Host daemon of the ankle-hil bench: serial link, run manager, HTTP API, records.
///
/// Without a subcommand it serves; `ankle-daemon run …` is the operator's client.
#[derive(Debug, Parser)]
#[command(name = "ankle-daemon", version, args_conflicts_with_subcommands = true)]
pub struct Cli {
    /// Client subcommands.
    #[command(subcommand)]
    pub command: Option<Command>,
    /// Daemon options.
    #[command(flatten)]
    pub serve: ServeArgs,
    /// Log format on stderr: text, or json (one object per line, for log shippers).
    #[arg(long, value_enum, default_value_t = crate::tracing_http::LogFormat::Text, global = true)]
    pub log_format: crate::tracing_http::LogFormat,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Submit a run to a daemon, optionally wait for it with a progress bar;
    /// exits non-zero when the run does not pass.
    Run(RunArgs),
    /// Submit a suite file (bench-configs/suites/*.toml) to a daemon of the
    /// lab, optionally wait for it and print its table of results; exits 0
    /// when it passed, 1 when it failed, 2 on usage or I/O errors.
    Suite(SuiteArgs),
}

/// How fast the emulated bench runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum EmulateSpeed {
    /// Bench time follows the wall clock.
    Realtime,
    /// As fast as the link carries the telemetry (flow-controlled, lossless).
    Max,
}

impl EmulateSpeed {
    /// The emulator's `--speed` value.
    pub fn as_arg(self) -> &'static str {
        match self {
            Self::Realtime => "realtime",
            Self::Max => "max",
        }
    }
}

/// Options of the daemon.
#[derive(Debug, Clone, Args)]
pub struct ServeArgs {
    /// Serial device of the bench MCU (e.g. /dev/ttyUSB0, or a PTY path / symlink).
    #[arg(long, value_name = "PATH", conflicts_with_all = ["tcp", "emulate", "emulate_pil"])]
    pub serial: Option<String>,
    /// Baud rate of `--serial` (8N1).
    #[arg(long, default_value_t = 921_600)]
    pub baud: u32,
    /// TCP address of a bench (`ankle-emulator serve --tcp ADDR`).
    #[arg(long, value_name = "ADDR", conflicts_with_all = ["emulate", "emulate_pil"])]
    pub tcp: Option<String>,
    /// Start `ankle-emulator serve` as a child process on a pseudo-terminal
    /// and use it as the bench.
    #[arg(long)]
    pub emulate: bool,
    /// Start the processor-in-the-loop bench as a child process instead
    /// (`ankle-emulator plant`: the compiled Cortex-M3 firmware under QEMU
    /// and the plant; build the firmware with scripts/cross-build.sh).
    #[arg(long, conflicts_with = "emulate")]
    pub emulate_pil: bool,
    /// The PIL firmware ELF for `--emulate-pil` (default: this checkout's
    /// firmware/target/thumbv7m-none-eabi/release/ankle-pil).
    #[arg(long, value_name = "ELF", requires = "emulate_pil")]
    pub pil_firmware: Option<PathBuf>,
    /// Speed of the emulated bench.
    #[arg(long, value_enum, default_value_t = EmulateSpeed::Realtime)]
    pub emulate_speed: EmulateSpeed,
    /// The emulated bench's true plant (`ankle-emulator serve --plant`): a
    /// TOML of profile keys over the profile, read by the emulator only; to
    /// the daemon the bench is a real one with unknown physics.
    #[arg(long, value_name = "FILE.toml", requires = "emulate")]
    pub emulate_plant: Option<PathBuf>,
    /// The `ankle-emulator` binary (default: next to this executable, then $PATH).
    #[arg(long, value_name = "PATH")]
    pub emulator_bin: Option<PathBuf>,
    /// Extra argument for `ankle-emulator serve` (repeatable), e.g. `--emulator-arg=--baud=921600`.
    #[arg(long = "emulator-arg", value_name = "ARG", allow_hyphen_values = true)]
    pub emulator_args: Vec<String>,
    /// HTTP listen address.
    #[arg(long, default_value = "127.0.0.1:8080")]
    pub listen: SocketAddr,
    /// Bearer token required by every mutating endpoint (mandatory when
    /// listening beyond loopback).
    #[arg(long, env = "ANKLE_DAEMON_TOKEN", hide_env_values = true)]
    pub token: Option<String>,
    /// Bearer token also for reads (every endpoint but `GET /api/v1/health`);
    /// default: on when listening beyond loopback, off on loopback.
    #[arg(long, value_name = "BOOL", num_args = 0..=1, default_missing_value = "true")]
    pub protect_reads: Option<bool>,
    /// A host name (as in the `Host` header, without port) that names this
    /// daemon besides `localhost` and its addresses (repeatable); other
    /// names get 421 (DNS-rebinding protection).
    #[arg(long = "allow-host", value_name = "NAME")]
    pub allow_hosts: Vec<String>,
    /// An origin (`scheme://host[:port]`) whose web pages may call the API
    /// (repeatable): CORS headers for it; other origins get 403.
    #[arg(long = "allow-origin", value_name = "ORIGIN")]
    pub allow_origins: Vec<String>,
    /// Retention: keep the records (rows, CSV, `.rrd`) of the newest N
    /// finished runs, delete older ones (checked at start and every 10 s);
    /// 0 keeps everything.
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub keep_runs: u64,
    /// Retention: remove the files (samples, `.rrd`) of runs finished more
    /// than D days ago; their rows stay and say the files are gone. Runs of
    /// an unfinished suite are kept.
    #[arg(long, value_name = "D", value_parser = positive_f64)]
    pub keep_days: Option<f64>,
    /// Retention: while the runs' files take more than G GB (10^9 bytes),
    /// remove the oldest finished runs' files (as `--keep-days`).
    #[arg(long, value_name = "G", value_parser = positive_f64)]
    pub keep_gb: Option<f64>,
    /// Free space the data directory must have, MB: a run is refused (507)
    /// below it, and a running run fails "disk full".
    #[arg(long, value_name = "MB", default_value_t = 256)]
    pub min_free_mb: u64,
    /// Directory of the run records (SQLite database, samples CSV per run).
    /// Each run's file locations are recorded, so it may be a path several
    /// daemons share.
    #[arg(long, default_value = "ankle-data")]
    pub data_dir: PathBuf,
    /// The records' database: `sqlite://PATH` (default
    /// `<data-dir>/ankle.sqlite3`: one bench) or
    /// `postgres://user@host:port/db` (a lab: benches share the records,
    /// the queue and leases).
    #[arg(
        long,
        value_name = "URL",
        env = "ANKLE_DAEMON_DB",
        hide_env_values = true
    )]
    pub db: Option<String>,
    /// This bench's id in the records and the lab (default
    /// `<hostname>:<serial path>`, `<hostname>:emulated` with --emulate,
    /// `<hostname>:pil` with --emulate-pil, `<hostname>:<tcp addr>`).
    #[arg(long, value_name = "ID")]
    pub bench_id: Option<String>,
    /// How other daemons and clients reach this daemon's API (default
    /// `http://<listen addr>`); kept in the bench's row of the lab.
    #[arg(long, value_name = "URL")]
    pub advertise_url: Option<String>,
    /// A profile this bench serves (repeatable): runs for any bench of it
    /// are taken here. Default: every profile of --profiles.
    #[arg(long = "bench-profile", value_name = "NAME")]
    pub bench_profiles: Vec<String>,
    /// Directory of the bench profiles (default: ./bench-configs, else the
    /// source tree's bench-configs).
    #[arg(long, value_name = "DIR")]
    pub profiles: Option<PathBuf>,
    /// MCU heartbeat watchdog the daemon configures, ms (the daemon sends a
    /// heartbeat every 10 ms): a dead daemon leaves the bench safe within
    /// 100 ms of bench time; 0 keeps the profile's value.
    #[arg(long, default_value_t = 90)]
    pub heartbeat_timeout_ms: u32,
    /// Also stream every run live to a rerun viewer at this gRPC address,
    /// e.g. `rerun+http://127.0.0.1:9876/proxy` (start one with `rerun`).
    /// Every run's `.rrd` is written under `--data-dir` regardless.
    #[arg(long, value_name = "URL")]
    pub rerun: Option<String>,
}

/// Options of `ankle-daemon run`.
#[derive(Debug, Clone, Args)]
pub struct RunArgs {
    /// Daemon URL.
    #[arg(
        long,
        env = "ANKLE_DAEMON_URL",
        default_value = "http://127.0.0.1:8080"
    )]
    pub url: String,
    /// Bearer token.
    #[arg(long, env = "ANKLE_DAEMON_TOKEN", hide_env_values = true)]
    pub token: Option<String>,
    /// Bench profile.
    #[arg(long)]
    pub profile: String,
    /// Trajectory: `sine:AMPLITUDE_DEG:OMEGA_RAD_S[:OFFSET_DEG]`,
    /// `step:FROM_DEG:TO_DEG:AT_S`, `ramp:FROM_DEG:TO_DEG:RATE_DEG_S`,
    /// `chirp:AMPLITUDE_DEG:F0_HZ:F1_HZ`.
    #[arg(long)]
    pub trajectory: String,
    /// Run length, seconds.
    #[arg(long)]
    pub duration: f64,
    /// Load mass, kg (default: the profile's).
    #[arg(long)]
    pub load_kg: Option<f64>,
    /// Plant noise seed (emulator).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Gain set: `experiment` or `simulation` (default: the profile's).
    #[arg(long)]
    pub gains: Option<String>,
    /// Control law: `paper` or `model` (default: the profile's).
    #[arg(long)]
    pub controller: Option<String>,
    /// Wait for the run to end, with a progress bar.
    #[arg(long)]
    pub wait: bool,
}

/// Options of `ankle-daemon suite`.
#[derive(Debug, Clone, Args)]
pub struct SuiteArgs {
    /// The suite file (TOML), e.g. bench-configs/suites/paper.toml.
    pub file: PathBuf,
    /// Daemon URL (any daemon of the lab).
    #[arg(
        long,
        env = "ANKLE_DAEMON_URL",
        default_value = "http://127.0.0.1:8080"
    )]
    pub url: String,
    /// Bearer token.
    #[arg(long, env = "ANKLE_DAEMON_TOKEN", hide_env_values = true)]
    pub token: Option<String>,
    /// Wait until every run has ended and print the table of results.
    #[arg(long)]
    pub wait: bool,
}

/// A finite number above zero.
fn positive_f64(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("{s:?} is not a number above 0")),
    }
}
