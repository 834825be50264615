//! `untangle serve --session NAME [--config FILE]`: the sidecar daemon.

use super::{fail, EXIT_BAD_INPUT, EXIT_FAILURE};
use crate::serve::{
    self, FrameProcessor, GiaProcessor, NullProcessor, ServeError, ServeSettings, Shutdown,
};
use crate::view::{Delivery, Viewer};
use std::path::PathBuf;
use std::process::ExitCode;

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
    #[arg(long, conflicts_with_all = ["rerun", "rerun_connect"])]
    pub no_analysis: bool,
    #[command(flatten)]
    pub view: crate::view::ViewArgs,
}

/// Runs the daemon until SIGINT/SIGTERM. Exit 0 after a clean shutdown, 2 on a bad session name
/// or settings file, 1 when the services cannot be created (another daemon serves the session)
/// or iceoryx2 fails. With a view (`--rerun`), a recording that cannot be written is bad input.
pub fn run(args: &ServeArgs) -> ExitCode {
    serve::init_tracing("info");
    let settings = match &args.config {
        Some(path) => match ServeSettings::from_toml_file(path) {
            Ok(s) => s,
            Err(e) => return fail(e, EXIT_BAD_INPUT),
        },
        None => ServeSettings::default(),
    };
    let viewer = match Viewer::open(&args.view) {
        Ok(v) => v,
        Err(e) => return fail(e, EXIT_BAD_INPUT),
    };
    let shutdown = Shutdown::new();
    let result = if args.no_analysis {
        serve::serve(
            &args.session,
            &settings,
            &mut NullProcessor::default(),
            &shutdown,
        )
    } else {
        let gia = GiaProcessor::with_settings(settings.response.clone())
            .with_parallel_load(settings.parallel_load);
        let mut model: Box<dyn FrameProcessor> = match &viewer {
            Some(v) => v.wrap(gia, "client", Delivery::DropWhenBehind),
            None => Box::new(gia),
        };
        serve::serve(&args.session, &settings, model.as_mut(), &shutdown)
    };
    // (The view, if any, is closed as `viewer` goes: what it was given is written.)
    match result {
        Ok(c) => {
            eprintln!(
                "untangle serve: {} frames in, {} answered, {} skipped, {} bad",
                c.frames_in, c.answered, c.skipped, c.bad
            );
            ExitCode::SUCCESS
        }
        Err(e @ (ServeError::BadSession(_) | ServeError::Settings(_))) => fail(e, EXIT_BAD_INPUT),
        Err(e) => fail(e, EXIT_FAILURE),
    }
}
