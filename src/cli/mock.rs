//! `untangle mock`: the bundled cloth simulator, coupled to a daemon like an external simulator.

use super::{fail, EXIT_BAD_INPUT, EXIT_FAILURE};
use crate::mock::{run_mock, FrameLine, MockError, MockOptions, Summary};
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

/// Run the bundled mock simulator against `untangle serve --session NAME`.
#[derive(clap::Args, Debug, Clone)]
pub struct MockArgs {
    /// Session of the daemon to couple to.
    #[arg(long)]
    pub session: String,
    /// Scene: drape (a sheet onto a sphere) or offset (the sphere under one corner).
    #[arg(long, default_value = "drape")]
    pub scene: String,
    /// Vertices along a side of the sheet.
    #[arg(long, default_value_t = 24)]
    pub size: usize,
    /// Frames to simulate.
    #[arg(long, default_value_t = 600)]
    pub frames: u64,
    /// Frames per second to aim for (0: as fast as answers come).
    #[arg(long, default_value_t = 0.0)]
    pub rate: f64,
    /// Ignore the daemon's corrections (the baseline that stays tangled).
    #[arg(long)]
    pub no_untangle: bool,
    /// One JSON object per frame and a final summary object, on stdout.
    #[arg(long)]
    pub json: bool,
    /// Record the stream (mesh and frames, bincode 2) to this file.
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Draw the first tangled frame (paths, inside regions) to this PNG.
    #[arg(long)]
    pub picture: Option<PathBuf>,
    /// Seconds to wait for each answer (and for the daemon at start).
    #[arg(long, default_value_t = 5.0)]
    pub timeout: f64,
}

/// Prints a frame line: JSON, a live line on a terminal, or nothing.
pub(crate) fn print_line(line: &FrameLine, json: bool, live: bool) {
    let mut out = std::io::stdout().lock();
    if json {
        let _ = writeln!(out, "{}", serde_json::to_string(line).unwrap_or_default());
    } else if live {
        let _ = write!(
            out,
            "\rframe {:>6}  intersecting pairs {:>6}  flagged {:>6}  round trip {:>7.3} ms  {:<12}",
            line.frame,
            line.intersecting_pairs,
            line.flagged_vertices,
            line.round_trip_ms,
            line.status
        );
        let _ = out.flush();
    }
}

/// Prints the summary: a JSON object or a short table.
pub(crate) fn print_summary(s: &Summary, json: bool, live: bool) {
    let mut out = std::io::stdout().lock();
    if json {
        let _ = writeln!(out, "{}", serde_json::to_string(s).unwrap_or_default());
        return;
    }
    if live {
        let _ = writeln!(out);
    }
    let _ = writeln!(
        out,
        "{} frames of `{}` ({} vertices, untangling {}): intersecting pairs final {}, max {}; skipped {}, bad {}; round trip p50 {:.3} ms, p99 {:.3} ms",
        s.frames,
        s.scene,
        s.vertices,
        if s.untangle { "on" } else { "off" },
        s.final_intersecting_pairs,
        s.max_intersecting_pairs,
        s.skipped,
        s.bad,
        s.round_trip_ms_p50,
        s.round_trip_ms_p99
    );
}

/// Runs the mock. Exit 0 when every frame was answered, 2 on a bad scene or size, 1 when the
/// daemon cannot be reached or stops answering (a timeout, never a hang).
pub fn run(args: &MockArgs) -> ExitCode {
    crate::serve::init_tracing("warn");
    let timeout = Duration::from_secs_f64(args.timeout.max(0.001));
    let opts = MockOptions {
        session: args.session.clone(),
        scene: args.scene.clone(),
        size: args.size,
        frames: args.frames,
        rate_hz: args.rate,
        untangle: !args.no_untangle,
        record: args.record.clone(),
        picture: args.picture.clone(),
        connect_timeout: timeout.max(Duration::from_secs(10)),
        answer_timeout: timeout,
    };
    let live = !args.json && std::io::stdout().is_terminal();
    match run_mock(&opts, |line| print_line(line, args.json, live)) {
        Ok(summary) => {
            print_summary(&summary, args.json, live);
            ExitCode::SUCCESS
        }
        Err(e @ MockError::Scene(_)) => fail(e, EXIT_BAD_INPUT),
        Err(e) => {
            if live {
                println!();
            }
            fail(e, EXIT_FAILURE)
        }
    }
}
