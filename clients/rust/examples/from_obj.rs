//! A cloth read from an OBJ file, kept untangled by the `untangle` sidecar.
//!
//! The OBJ (`v`, `vt`, `f v/vt[/vn]`, polygons split into triangles) is read with the engine's
//! reader (`untangle_engine::io::read_mesh`, a dev-dependency of this crate; the client itself
//! does not need it), which keeps each face corner's uv, so the mesh goes out with per-corner
//! uvs and its uv seams are kept. The mesh declares a mass for every vertex and the time step,
//! so the answers are in physical units.
//!
//! The simulator is a toy: gravity with air drag, no springs and no contact, so only the
//! corrections change the cloth's shape. Every step it adds the answer's `displacement` (the
//! position-based form of the correction; the velocities take gravity only, so a correction
//! does not keep moving a vertex after its step). It stands in for continuous collision
//! detection by limiting how far a vertex may move in one step, and switches that limit off for
//! every vertex the daemon flags, as a simulator switches CCD off there.
//!
//! ```sh
//! # Terminal 1
//! untangle serve --session demo
//! # Terminal 2
//! untangle scene default -o /tmp/default.obj     # or any OBJ with uvs
//! cargo run --release -p untangle-client --example from_obj -- /tmp/default.obj demo 300
//! ```
//!
//! Arguments: the OBJ file, the session (default `demo`), the number of frames (default 300).
//! It prints `frame F status S units U pairs P flagged K max_step X` every 20 frames (and every
//! frame whose status is not ok), and last `summary first_pairs P0 last_pairs P1 frames N`.
//! Exit code 0 when every frame was answered, 1 on an error (the message names it).

use std::process::ExitCode;
use std::time::Duration;
use untangle_client::{Client, ClientOptions, Mass, Physics};
use untangle_proto::{flags, units};

/// Time step, seconds.
const DT: f32 = 1.0 / 120.0;
/// The mass of every vertex, kilograms.
const MASS: f32 = 0.001;
/// Gravity, m/s^2, along -z.
const GRAVITY: f32 = -9.81;
/// Air drag, 1/s: the fall's terminal speed is `GRAVITY / DRAG`.
const DRAG: f32 = 8.0;

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("from_obj: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> Result<(), String> {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .ok_or("usage: from_obj FILE.obj [SESSION] [FRAMES]")?;
    let session = args.next().unwrap_or_else(|| "demo".to_string());
    let frames: u64 = match args.next() {
        Some(s) => s
            .parse()
            .map_err(|_| format!("frames `{s}` is not a whole number"))?,
        None => 300,
    };

    // Positions, triangles and the uv of each triangle corner, from the file.
    let mesh = untangle_engine::io::read_mesh(&path).map_err(|e| e.to_string())?;
    let mut positions: Vec<[f32; 3]> = mesh.positions.iter().map(|p| p.map(|c| c as f32)).collect();
    let uvs: Vec<[f32; 2]> = mesh.uvs.iter().map(|uv| uv.map(|c| c as f32)).collect();
    let n = positions.len();
    println!(
        "{path}: {n} vertices, {} triangles, {} uvs",
        mesh.triangles.len(),
        uvs.len()
    );

    // iceoryx2 warns on stderr that it found no config file and uses its defaults (as the
    // daemon does): keep its log to errors unless IOX2_LOG_LEVEL says otherwise.
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error);
    let options = ClientOptions {
        timeout: Duration::from_secs(5),
        expected_vertices: n,
    };
    let mut client = Client::connect(&session, options).map_err(|e| e.to_string())?;
    let physics = Physics {
        mass: Mass::Uniform(MASS),
        dt: DT,
        ..Physics::default()
    };
    client
        .set_mesh_per_corner_with(n, &mesh.triangles, &mesh.tri_uvs, &uvs, &physics)
        .map_err(|e| format!("set_mesh: {e}"))?;

    // The toy's stand-in for CCD: no vertex moves more than half the mean edge length a step.
    let max_move = 0.5 * mesh.mean_edge_length() as f32;
    let mut velocity = vec![[0.0f32; 3]; n];
    let mut displacement = vec![[0.0f32; 3]; n];
    let mut vertex_flags = vec![0u32; n];
    let (mut first_pairs, mut last_pairs) = (0, 0);
    for frame in 0..frames {
        let answer = client
            .step(frame, &positions)
            .map_err(|e| format!("frame {frame}: {e}"))?;
        let h = answer.header();
        let status = answer.status().map_or("unknown", |s| s.name());
        if answer.is_ok() {
            for ((d, f), c) in displacement
                .iter_mut()
                .zip(&mut vertex_flags)
                .zip(answer.corrections())
            {
                *d = c.displacement;
                *f = c.flags;
            }
        } else {
            // A rejected frame carries no corrections: step without them.
            displacement.fill([0.0; 3]);
            vertex_flags.fill(0);
            eprintln!("frame {frame} answered {status}: {}", answer.reason());
        }
        if frame == 0 {
            first_pairs = h.intersecting_pairs;
        }
        last_pairs = h.intersecting_pairs;
        if frame % 20 == 0 || !answer.is_ok() {
            let unit = if h.units == units::PHYSICAL {
                "physical"
            } else {
                "response"
            };
            println!(
                "frame {frame} status {status} units {unit} pairs {} flagged {} max_step {:.3}",
                h.intersecting_pairs, h.flagged_vertices, h.max_step
            );
        }
        drop(answer);

        for (((x, vel), d), f) in positions
            .iter_mut()
            .zip(&mut velocity)
            .zip(&displacement)
            .zip(&vertex_flags)
        {
            vel[2] += GRAVITY * DT;
            *vel = vel.map(|c| c * (1.0 - DRAG * DT));
            let mut step = [0, 1, 2].map(|k| vel[k] * DT + d[k]);
            if !flags::ccd_off(*f) {
                let len = step.iter().map(|c| c * c).sum::<f32>().sqrt();
                if len > max_move {
                    step = step.map(|c| c * max_move / len);
                }
            }
            *x = [0, 1, 2].map(|k| x[k] + step[k]);
        }
    }
    println!("summary first_pairs {first_pairs} last_pairs {last_pairs} frames {frames}");
    Ok(())
}
