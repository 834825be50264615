//! `untangle serve --session NAME [--config FILE]`: the sidecar daemon.

use std::path::PathBuf;
use untangle::serve::{self, GiaProcessor, NullProcessor, ServeSettings, Shutdown};

/// Serve one session over iceoryx2 until SIGINT or SIGTERM.
#[derive(clap::Args, Debug, Clone)]
pub struct ServeArgs {
    /// Session name: the services are `untangle/<NAME>/...`.
    #[arg(long)]
    pub session: String,
    /// Settings file (TOML; see `untangle::serve::ServeSettings`).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Skip the analysis and answer zero corrections (measures the daemon's own overhead).
    #[arg(long)]
    pub no_analysis: bool,
}

/// Runs the daemon.
pub fn run(args: ServeArgs) -> Result<(), Box<dyn std::error::Error>> {
    serve::init_tracing("info");
    let settings = match &args.config {
        Some(path) => ServeSettings::from_toml_file(path)?,
        None => ServeSettings::default(),
    };
    let shutdown = Shutdown::new();
    let counters = if args.no_analysis {
        serve::serve(
            &args.session,
            &settings,
            &mut NullProcessor::default(),
            &shutdown,
        )?
    } else {
        serve::serve(
            &args.session,
            &settings,
            &mut GiaProcessor::default(),
            &shutdown,
        )?
    };
    eprintln!(
        "untangle serve: {} frames in, {} answered, {} skipped, {} bad",
        counters.frames_in, counters.answered, counters.skipped, counters.bad
    );
    Ok(())
}
