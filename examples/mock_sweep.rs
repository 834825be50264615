//! Sweeps of the bundled mock against the daemon's frame processor in one process
//! (`untangle::mock::run_in_process`: the same frames as `untangle serve` + `untangle mock
//! --json`, checked by `tests/it/mock_convergence.rs`), without the IPC, so the response's settings
//! can be swept fast (the 8 tested cells in ~2 s).
//!
//! ```text
//! cargo run --release --example mock_sweep -- [--frames 600] [--tail 100] [--no-untangle]
//!     [--trace] [--response 'toml text'] [--cloth 'field=value,...'] CELL...
//! ```
//!
//! A `CELL` is `scene:size` (`drape:24`) or `tested` (the cells `tests/it/mock_convergence.rs`
//! asserts, with the daemon or, with `--no-untangle`, without). One line per cell: final and max
//! pairs, last tangled frame, how many of the last `tail` frames are tangled, and `HOLDS` when the final frame and every one of the
//! last `tail` frames are clean (with `--no-untangle`: when every one of them is tangled).
//! `--cloth` overrides fields of the mock's `ClothSettings` (damping, repulsion_radius,
//! iterations, substeps, dt, vertex_mass, thickness, self_collision 0/1, collision_after;
//! force_gain and max_external_accel only act on response-unit runs, which this does not make).
//! `--trace` also prints the pairs of every 10th frame and the last 40 tangled frames.

use untangle::response::ResponseSettings;

/// The cells `tests/it/mock_convergence.rs` runs with the daemon.
const TESTED: &[(&str, usize)] = &[
    ("drape", 8),
    ("drape", 12),
    ("drape", 16),
    ("drape", 24),
    ("offset", 6),
    ("offset", 12),
    ("offset", 16),
];

/// The cells `tests/it/mock_convergence.rs` runs with `--no-untangle`.
const TESTED_NO_UNTANGLE: &[(&str, usize)] =
    &[("drape", 8), ("drape", 24), ("drape", 32), ("offset", 12)];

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
            "dt" => c.dt = *v,
            "vertex_mass" => c.vertex_mass = *v,
            "thickness" => c.thickness = *v,
            "self_collision" => c.self_collision = *v != 0.0,
            "collision_after" => c.collision_after = *v,
            _ => fail(&format!("--cloth: unknown field `{k}`")),
        }
    }
    untangle::mock::run_in_process(&mut sc, frames, untangle, s)
        .unwrap_or_else(|e| fail(&format!("{scene} {size}: {e}")))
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
            "tested" => cells.push((String::new(), 0)),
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
    // `tested` names the daemon's or the baseline's cells, whichever this run is.
    let tested = if untangle { TESTED } else { TESTED_NO_UNTANGLE };
    let cells: Vec<(String, usize)> = cells
        .into_iter()
        .flat_map(|c| match c.0.is_empty() {
            true => tested.iter().map(|&(s, n)| (s.to_string(), n)).collect(),
            false => vec![c],
        })
        .collect();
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
