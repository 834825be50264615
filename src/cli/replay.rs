//! `untangle replay FILE --session NAME`: plays a recording into a daemon;
//! `untangle replay FILE --rerun OUT.rrd`: turns it into a Rerun recording without a daemon.

use super::mock::{print_line, print_summary};
use super::{fail, EXIT_BAD_INPUT, EXIT_FAILURE};
use crate::mesh::{Mesh, Topology};
use crate::mock::{connect_with_retry, read_recording, FrameLine, Record, SummaryBuilder};
use crate::response::{Masses, Physics, SelfContact};
use crate::serve::GiaProcessor;
use crate::view::{Delivery, Viewer};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};
use untangle_client::{Client, ClientError, ClientOptions};

/// Play a recording (from `untangle demo --record` or `untangle mock --record`) into a daemon,
/// or, with `--rerun` and no `--session`, through the daemon's analysis and response in this
/// process into a Rerun recording.
#[derive(clap::Args, Debug, Clone)]
pub struct ReplayArgs {
    /// The recording.
    pub file: PathBuf,
    /// Session of the daemon to play into.
    #[arg(long, required_unless_present_any = ["rerun", "rerun_connect"], conflicts_with_all = ["rerun", "rerun_connect"])]
    pub session: Option<String>,
    /// Frames per second (0: as fast as answers come).
    #[arg(long, default_value_t = 0.0)]
    pub rate: f64,
    /// One JSON object per frame and a final summary object.
    #[arg(long)]
    pub json: bool,
    /// Seconds to wait for each answer.
    #[arg(long, default_value_t = 5.0)]
    pub timeout: f64,
    /// The view to play into instead of a daemon (the frames are analysed and answered here,
    /// as `untangle serve` would with its default settings).
    #[command(flatten)]
    pub view: crate::view::ViewArgs,
}

/// Replays the recording. Exit 0 when every frame was answered, 2 on an unreadable recording,
/// 1 when the daemon cannot be reached or stops answering.
pub fn run(args: &ReplayArgs) -> ExitCode {
    crate::serve::init_tracing("warn");
    let (scene, records) = match read_recording(&args.file) {
        Ok(r) => r,
        Err(e) => return fail(e, EXIT_BAD_INPUT),
    };
    let Some(session) = &args.session else {
        return match Viewer::open(&args.view) {
            Ok(Some(v)) => match to_view(&records, &v, args.json) {
                Ok(0) => ExitCode::SUCCESS,
                Ok(bad) => fail(
                    format!("{bad} frame(s) got an error status (see the lines above)"),
                    EXIT_FAILURE,
                ),
                Err(e) => fail(e, EXIT_BAD_INPUT),
            },
            Ok(None) => fail("give --session or --rerun", EXIT_BAD_INPUT),
            Err(e) => fail(e, EXIT_BAD_INPUT),
        };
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
        match connect_with_retry(session, options, timeout.max(Duration::from_secs(10))) {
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

/// Plays `records` through the daemon's processor, in this process, into the view `viewer`:
/// each frame answered as `untangle serve` answers it, one line each with `json` (an error
/// status always). Returns how many frames got an error status.
fn to_view(records: &[Record], viewer: &Viewer, json: bool) -> Result<u64, String> {
    let mut processor = viewer.wrap(GiaProcessor::default(), "replay", Delivery::Complete);
    let mut held: Option<(Mesh, Topology)> = None;
    let mut flat = Vec::new();
    let (mut frames, mut bad) = (0u64, 0u64);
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
                let mesh = Mesh {
                    positions: vec![[0.0; 3]; uvs.len()],
                    uvs: uvs.iter().map(|uv| uv.map(f64::from)).collect(),
                    triangles: triangles.clone(),
                    tri_uvs: triangles.clone(),
                };
                let topo = Topology::build(&mesh).map_err(|e| format!("the recorded mesh: {e}"))?;
                let physics = Physics {
                    masses: if *mass > 0.0 {
                        Masses::Uniform(f64::from(*mass))
                    } else {
                        Masses::Unknown
                    },
                    dt: f64::from(*dt),
                    thickness: f64::from(*thickness),
                    self_contact: if *self_contact == untangle_proto::self_contact::DAEMON {
                        SelfContact::Daemon
                    } else {
                        SelfContact::Simulator
                    },
                };
                // The daemon's checks of a mesh message's physics.
                physics
                    .check(mesh.vertex_count())
                    .map_err(|e| format!("the recorded mesh: {e}"))?;
                processor.set_mesh(&mesh, &topo);
                processor.set_physics(&physics);
                held = Some((mesh, topo));
            }
            Record::Frame { frame, positions } => {
                let Some((mesh, topo)) = held.as_mut() else {
                    return Err(format!("frame {frame} comes before any mesh"));
                };
                flat.clear();
                flat.extend(positions.iter().flatten());
                processor.set_frame_number(*frame);
                frames += 1;
                let line = match processor.process(&flat, mesh, topo) {
                    Ok(out) => serde_json::json!({
                        "frame": frame,
                        "status": "ok",
                        "intersecting_pairs": out.intersecting_pairs,
                        "flagged_vertices": out.flagged_vertices,
                    }),
                    Err(e) => {
                        bad += 1;
                        // As the daemon: the frame after a rejected one is not a step after
                        // the last one answered.
                        processor.motion_unknown();
                        let line = serde_json::json!({ "frame": frame, "status": e.status().name(), "error": e.to_string() });
                        if !json {
                            eprintln!("untangle replay: {line}");
                        }
                        line
                    }
                };
                if json {
                    let _ = super::write_stdout(&format!("{line}\n"));
                }
            }
        }
    }
    viewer.flush();
    if !json {
        println!("untangle replay: {frames} frames into the view, {bad} bad");
    }
    Ok(bad)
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
