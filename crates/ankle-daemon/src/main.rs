//! `ankle-daemon`: serve the bench (default), `run` a trajectory or submit a
//! `suite` to a daemon.

use std::process::ExitCode;

use ankle_daemon::cli::{Cli, Command};
use clap::Parser;

#[tokio::main]
async fn main() -> anyhow::Result<ExitCode> {
    let cli = Cli::parse();
    ankle_daemon::tracing_http::init_logging(cli.log_format);
    match cli.command {
        Some(Command::Run(args)) => ankle_daemon::client::run(args).await,
        Some(Command::Suite(args)) => Ok(ankle_daemon::suite_client::run(args).await),
        None => {
            let recorder = ankle_daemon::rerun::observer_factory(cli.serve.rerun.as_deref())?;
            ankle_daemon::server::serve(cli.serve, vec![recorder]).await?;
            Ok(ExitCode::SUCCESS)
        }
    }
}
