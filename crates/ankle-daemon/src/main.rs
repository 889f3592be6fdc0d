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
            // Without --rerun, runs stream to the daemon's own gRPC proxy,
            // which the console's web viewer reads.
            let proxy = match cli.serve.rerun {
                None => Some(ankle_daemon::viewer::LiveProxy::start()?),
                Some(_) => None,
            };
            let live_url = cli
                .serve
                .rerun
                .clone()
                .or_else(|| proxy.as_ref().map(|p| p.recorder_url()));
            let recorder = ankle_daemon::rerun::observer_factory(live_url.as_deref())?;
            ankle_daemon::server::serve_with_viewer(cli.serve, vec![recorder], proxy).await?;
            Ok(ExitCode::SUCCESS)
        }
    }
}
