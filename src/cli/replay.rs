//! `untangle replay FILE --session NAME`: plays a recording into a daemon.

use super::mock::{print_line, print_summary};
use super::{fail, EXIT_BAD_INPUT, EXIT_FAILURE};
use crate::mock::{connect_with_retry, read_recording, FrameLine, Record, SummaryBuilder};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};
use untangle_client::{Client, ClientError, ClientOptions};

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

/// Replays the recording. Exit 0 when every frame was answered, 2 on an unreadable recording,
/// 1 when the daemon cannot be reached or stops answering.
pub fn run(args: &ReplayArgs) -> ExitCode {
    crate::serve::init_tracing("warn");
    let (scene, records) = match read_recording(&args.file) {
        Ok(r) => r,
        Err(e) => return fail(e, EXIT_BAD_INPUT),
    };
    let timeout = Duration::from_secs_f64(args.timeout.max(0.001));
    let vertices = records.iter().find_map(|r| match r {
        Record::Frame { positions, .. } => Some(positions.len()),
        _ => None,
    });
    let options = ClientOptions {
        timeout,
        expected_vertices: vertices.unwrap_or(1024),
    };
    let mut client =
        match connect_with_retry(&args.session, options, timeout.max(Duration::from_secs(10))) {
            Ok(c) => c,
            Err(e) => return fail(e, EXIT_FAILURE),
        };
    let live = !args.json && std::io::stdout().is_terminal();
    let mut summary = SummaryBuilder::new(&scene, vertices.unwrap_or(0), false);
    if let Err(e) = play(&mut client, &records, args, live, &mut summary) {
        if live {
            println!();
        }
        return fail(e, EXIT_FAILURE);
    }
    print_summary(&summary.finish(), args.json, live);
    ExitCode::SUCCESS
}

fn play(
    client: &mut Client,
    records: &[Record],
    args: &ReplayArgs,
    live: bool,
    summary: &mut SummaryBuilder,
) -> Result<(), ClientError> {
    let period = (args.rate > 0.0).then(|| Duration::from_secs_f64(1.0 / args.rate));
    let start = Instant::now();
    let mut played = 0u32;
    for record in records {
        match record {
            Record::Header { .. } => {}
            Record::Mesh {
                triangles,
                uvs,
                mass,
                dt,
                thickness,
                self_contact,
            } => {
                // The physics the recorded simulator declared, declared again.
                let physics = untangle_client::Physics {
                    mass: if *mass > 0.0 {
                        untangle_client::Mass::Uniform(*mass)
                    } else {
                        untangle_client::Mass::Unknown
                    },
                    dt: *dt,
                    thickness: *thickness,
                    // (`read_recording` refuses an unknown value.)
                    self_contact: untangle_client::SelfContact::from_code(*self_contact)
                        .unwrap_or_default(),
                };
                client.set_mesh_with(triangles, uvs, &physics)?;
                client.set_dt(*dt);
            }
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
                    max_force: answer
                        .corrections()
                        .iter()
                        .map(|c| c.force.iter().map(|x| x * x).sum::<f32>().sqrt())
                        .fold(0.0f32, f32::max),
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
    Ok(())
}
