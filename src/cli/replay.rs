//! `untangle replay FILE --session NAME`: plays a recording into a daemon.

use super::mock::{print_line, print_summary};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use untangle::mock::{connect_with_retry, read_recording, FrameLine, Record, SummaryBuilder};
use untangle_client::ClientOptions;

/// Play a recording (from `untangle demo --record` or `untangle mock --record`) into a daemon.
#[derive(clap::Args, Debug, Clone)]
pub struct ReplayArgs {
    /// The recording.
    pub file: PathBuf,
    /// Session of the daemon to play into.
    #[arg(long)]
    pub session: String,
    /// Frames per second (0: as fast as answers come).
    #[arg(long, default_value_t = 0.0)]
    pub rate: f64,
    /// One JSON object per frame and a final summary object.
    #[arg(long)]
    pub json: bool,
    /// Seconds to wait for each answer.
    #[arg(long, default_value_t = 5.0)]
    pub timeout: f64,
}

/// Replays the recording.
pub fn run(args: ReplayArgs) -> Result<(), Box<dyn std::error::Error>> {
    untangle::serve::init_tracing("warn");
    let (scene, records) = read_recording(&args.file)?;
    let timeout = Duration::from_secs_f64(args.timeout.max(0.001));
    let vertices = records.iter().find_map(|r| match r {
        Record::Frame { positions, .. } => Some(positions.len()),
        _ => None,
    });
    let mut client = connect_with_retry(
        &args.session,
        ClientOptions {
            timeout,
            expected_vertices: vertices.unwrap_or(1024),
        },
        timeout.max(Duration::from_secs(10)),
    )?;
    let live = !args.json && std::io::stdout().is_terminal();
    let mut summary = SummaryBuilder::new(&scene, vertices.unwrap_or(0), false);
    let period = (args.rate > 0.0).then(|| Duration::from_secs_f64(1.0 / args.rate));
    let start = Instant::now();
    let mut played = 0u32;
    for record in &records {
        match record {
            Record::Header { .. } => {}
            Record::Mesh { triangles, uvs } => client.set_mesh(triangles, uvs)?,
            Record::Frame { frame, positions } => {
                let t0 = Instant::now();
                let answer = client.step(*frame, positions)?;
                let line = FrameLine {
                    frame: *frame,
                    status: answer.status().map_or("unknown", |s| s.name()).to_string(),
                    intersecting_pairs: answer.intersecting_pairs(),
                    flagged_vertices: answer.header().flagged_vertices,
                    round_trip_ms: (answer.received_at() - t0).as_secs_f64() * 1e3,
                    analysis_ms: answer.header().timings_ms[6],
                };
                summary.add(&line, answer.header().frames_skipped);
                drop(answer);
                print_line(&line, args.json, live);
                played += 1;
                if let Some(p) = period {
                    let due = start + p * played;
                    let now = Instant::now();
                    if due > now {
                        std::thread::sleep(due - now);
                    }
                }
            }
        }
    }
    print_summary(&summary.finish(), args.json, live);
    Ok(())
}
