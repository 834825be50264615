//! The bundled mock cloth and the daemon's frame processor (`GiaProcessor`) in one process: the
//! same frames as `untangle serve` + `untangle mock --json` (the daemon's forces are f32, the
//! mock applies them the same way), without the IPC, so response settings can be swept fast.
//!
//! ```text
//! cargo run --release --example mock_sweep -- [--frames 600] [--tail 100] [--no-untangle]
//!     [--trace] [--response 'toml text'] [--cloth 'field=value,...'] CELL...
//! ```
//!
//! A `CELL` is `scene:size` (`drape:24`) or `tested` (the cells `tests/mock_convergence.rs`
//! asserts with the daemon). One line per cell: final and max pairs, last tangled frame, how many
//! of the last `tail` frames are tangled, and `HOLDS` when the final frame and every one of the
//! last `tail` frames are clean (with `--no-untangle`: when every one of them is tangled).
//! `--cloth` overrides fields of the mock's `ClothSettings` (damping, force_gain,
//! repulsion_radius, max_external_accel, iterations, substeps).
//! `--trace` also prints the pairs of every 10th frame and the last 40 tangled frames;
//! `MOCK_SWEEP_MOTION=1` prints the cloth's internal motion every 50 frames (stderr).

use untangle::mesh::{Mesh, Topology};
use untangle::response::ResponseSettings;
use untangle::serve::{FrameProcessor, GiaProcessor};

/// The cells `tests/mock_convergence.rs` runs with the daemon.
const TESTED: &[(&str, usize)] = &[
    ("drape", 8),
    ("drape", 16),
    ("drape", 24),
    ("offset", 6),
    ("offset", 12),
    ("offset", 16),
];

fn fail(msg: &str) -> ! {
    eprintln!("mock_sweep: {msg}");
    std::process::exit(2)
}

/// Per-frame intersecting pairs of one run.
fn run(
    scene: &str,
    size: usize,
    frames: u64,
    untangle: bool,
    s: &ResponseSettings,
    cloth: &[(String, f32)],
) -> Vec<u32> {
    let mut sc = untangle::mock::build_scene(scene, size).unwrap_or_else(|e| fail(&e.to_string()));
    let c = &mut sc.cloth.settings;
    for (k, v) in cloth {
        match k.as_str() {
            "damping" => c.damping = *v,
            "force_gain" => c.force_gain = *v,
            "repulsion_radius" => c.repulsion_radius = *v,
            "max_external_accel" => c.max_external_accel = *v,
            "iterations" => c.iterations = *v as u32,
            "substeps" => c.substeps = *v as u32,
            _ => fail(&format!("--cloth: unknown field `{k}`")),
        }
    }
    let nv = sc.cloth.positions.len();
    let mut mesh = Mesh {
        positions: vec![[0.0; 3]; nv],
        uvs: sc.uvs.iter().map(|u| [u[0] as f64, u[1] as f64]).collect(),
        triangles: sc.triangles.clone(),
        tri_uvs: sc.triangles.clone(),
    };
    let topo = Topology::build(&mesh).unwrap_or_else(|e| fail(&e.to_string()));
    let mut p = GiaProcessor::with_settings(s.clone());
    p.set_mesh(&mesh, &topo);
    let (mut forces, mut flags) = (vec![[0.0f32; 3]; nv], vec![0u32; nv]);
    let mut pairs = Vec::with_capacity(frames as usize);
    for frame in 0..frames {
        for (m, c) in mesh.positions.iter_mut().zip(&sc.cloth.positions) {
            *m = c.map(f64::from);
        }
        let out = p
            .process(&mesh, &topo)
            .unwrap_or_else(|e| fail(&format!("{scene} {size} frame {frame}: {e}")));
        pairs.push(out.intersecting_pairs);
        if untangle {
            forces.copy_from_slice(&out.forces);
            flags.copy_from_slice(&out.flags);
        }
        let before = sc.cloth.positions.clone();
        sc.cloth.step(untangle.then_some((&forces[..], &flags[..])));
        if std::env::var_os("MOCK_SWEEP_MOTION").is_some() && frame % 50 == 0 {
            // RMS speed of the vertices relative to the cloth's mean velocity, and the mean z.
            let n = nv as f64;
            let d: Vec<[f64; 3]> = before
                .iter()
                .zip(&sc.cloth.positions)
                .map(|(a, b)| [0, 1, 2].map(|k| (b[k] - a[k]) as f64 * 60.0))
                .collect();
            let m = [0, 1, 2].map(|k| d.iter().map(|v| v[k]).sum::<f64>() / n);
            let rms = (d
                .iter()
                .map(|v| (0..3).map(|k| (v[k] - m[k]).powi(2)).sum::<f64>())
                .sum::<f64>()
                / n)
                .sqrt();
            let z = sc.cloth.positions.iter().map(|p| p[2] as f64).sum::<f64>() / n;
            eprintln!(
                "  frame {frame:4} pairs {:4} relative rms speed {rms:.4} mean z {z:.2}",
                pairs[frame as usize]
            );
        }
    }
    pairs
}

fn main() {
    let mut args = std::env::args().skip(1);
    let (mut frames, mut tail, mut untangle, mut trace) = (600u64, 100usize, true, false);
    let mut toml = String::new();
    let mut cells = Vec::new();
    let mut cloth = Vec::new();
    while let Some(a) = args.next() {
        let mut value = |name: &str| {
            args.next()
                .unwrap_or_else(|| fail(&format!("{name} needs a value")))
        };
        match a.as_str() {
            "--frames" => {
                frames = value("--frames")
                    .parse()
                    .unwrap_or_else(|_| fail("bad --frames"))
            }
            "--tail" => {
                tail = value("--tail")
                    .parse()
                    .unwrap_or_else(|_| fail("bad --tail"))
            }
            "--no-untangle" => untangle = false,
            "--trace" => trace = true,
            "--response" => toml = value("--response"),
            "--cloth" => {
                for kv in value("--cloth").split(',').filter(|s| !s.is_empty()) {
                    let (k, v) = kv
                        .split_once('=')
                        .unwrap_or_else(|| fail("--cloth: write field=value,..."));
                    let v = v.parse().unwrap_or_else(|_| fail("--cloth: bad value"));
                    cloth.push((k.to_string(), v));
                }
            }
            "tested" => cells.extend(TESTED.iter().map(|&(s, n)| (s.to_string(), n))),
            cell => {
                let (s, n) = cell
                    .split_once(':')
                    .unwrap_or_else(|| fail(&format!("cell `{cell}`: write scene:size")));
                let n = n
                    .parse()
                    .unwrap_or_else(|_| fail(&format!("cell `{cell}`: bad size")));
                cells.push((s.to_string(), n));
            }
        }
    }
    if cells.is_empty() {
        fail("name at least one cell (drape:24, or `tested`)");
    }
    let settings = ResponseSettings::from_toml_str(&toml).unwrap_or_else(|e| fail(&e.to_string()));
    let tail = tail.min(frames as usize).max(1);
    let mut holding = 0;
    for (scene, size) in &cells {
        let t0 = std::time::Instant::now();
        let pairs = run(scene, *size, frames, untangle, &settings, &cloth);
        let last = &pairs[pairs.len() - tail..];
        let tangled = last.iter().filter(|&&p| p > 0).count();
        let holds = if untangle {
            tangled == 0 && pairs.iter().any(|&p| p > 0)
        } else {
            tangled == tail
        };
        holding += holds as usize;
        println!(
            "{scene:7} {size:4}  final {:5}  max {:5}  last tangled {:5}  tail tangled {tangled:3}/{tail}  tail max {:4}  {}  ({:.1} s)",
            pairs.last().unwrap(),
            pairs.iter().max().unwrap(),
            pairs.iter().rposition(|&p| p > 0).map_or(-1, |i| i as i64),
            last.iter().max().unwrap(),
            if holds { "HOLDS" } else { "-" },
            t0.elapsed().as_secs_f64()
        );
        if trace {
            println!(
                "  every 10th frame: {:?}",
                pairs.iter().step_by(10).collect::<Vec<_>>()
            );
            let tangled: Vec<usize> = (0..pairs.len()).filter(|&i| pairs[i] > 0).collect();
            let from = tangled.len().saturating_sub(40);
            println!("  last tangled frames: {:?}", &tangled[from..]);
        }
    }
    println!("{holding} of {} cells hold", cells.len());
}
