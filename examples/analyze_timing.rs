//! Per-stage timing of repeated full analyses of one mesh (a kept analyzer, every pair retested):
//!
//! ```sh
//! cargo run --release --example analyze_timing -- sheet.obj 20
//! cargo run --release --example analyze_timing -- sheet.obj 20 --incremental
//! cargo run --release --example analyze_timing -- sheet.obj 20 --drift
//! ```
//!
//! Prints the median frame's total and its broad, narrow, paths and regions times in ms. With
//! `--incremental`, each run first moves a patch of about 5% of the vertices (those nearest the
//! middle vertex of the upper half, as `benches/gia_table.rs` does) and runs the incremental
//! [`untangle::gia::Analyzer::run`]. With `--drift`, every vertex moves each frame, by about 1% of
//! the mean edge length along a slow wave (a sheet in slow motion everywhere), before the
//! incremental run. `--motion-only` (with `--incremental` or `--drift`) only moves the vertices,
//! so that `scripts/count_instructions.sh` can subtract the motion's cost.
//!
//! `--wire` (with `--incremental` or `--drift`) sends each frame as the daemon gets it: f32
//! positions loaded by [`untangle::gia::Analyzer::load`] (widened, checked, compared with the
//! last frame) into one kept mesh, then analysed by `run_loaded`; `--wire-old` does what the daemon did
//! before: widen every position into the mesh, [`untangle::mesh::validate`] the whole mesh, then
//! analyse (comparing positions in the analyzer). Both print the median load time too.

use std::path::Path;

fn main() {
    let mut args = std::env::args().skip(1);
    let Some(path) = args.next() else {
        eprintln!("usage: analyze_timing MESH.obj [RUNS]");
        std::process::exit(2);
    };
    let runs: usize = args
        .next()
        .and_then(|s| s.parse().ok())
        .unwrap_or(20)
        .max(1);
    let drift = std::env::args().any(|a| a == "--drift");
    // The motion alone, without the analyses (to subtract its cost from instruction counts).
    let motion_only = std::env::args().any(|a| a == "--motion-only");
    let incremental = drift || std::env::args().any(|a| a == "--incremental");
    let wire_new = std::env::args().any(|a| a == "--wire");
    let wire_old = std::env::args().any(|a| a == "--wire-old");
    let (mut mesh, topo) = match untangle::io::load_mesh(Path::new(&path)) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(2);
        }
    };
    let mut analyzer = untangle::gia::Analyzer::default();
    let patch = patch(&mesh.positions);
    if incremental {
        if let Err(e) = analyzer.run(&mesh, &topo) {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
    let mut frames = Vec::with_capacity(runs);
    let mut loads = Vec::with_capacity(runs);
    // The mesh the daemon would hold, loaded from the wire.
    let mut held = mesh.clone();
    let mut flat: Vec<f32> = Vec::new();
    for f in 0..runs {
        let result = if incremental {
            if drift {
                untangle::scenes::drift(&mut mesh, f);
            } else {
                let dz = if f % 2 == 0 { 1e-4 } else { -1e-4 };
                for &i in &patch {
                    mesh.positions[i][2] += dz;
                }
            }
            if wire_new || wire_old {
                flat.clear();
                flat.extend(mesh.positions.iter().flat_map(|p| p.map(|x| x as f32)));
            }
            if motion_only {
                continue;
            }
            if wire_new {
                let t = std::time::Instant::now();
                let loaded = analyzer.load(&flat, &mut held, false);
                loads.push(t.elapsed().as_secs_f64() * 1e3);
                let loaded = loaded.unwrap_or_else(|e| {
                    eprintln!("error: {e}");
                    std::process::exit(1);
                });
                analyzer.run_loaded(loaded, &held, &topo).map(|a| a.timings)
            } else if wire_old {
                let t = std::time::Instant::now();
                for (p, q) in held.positions.iter_mut().zip(flat.chunks_exact(3)) {
                    *p = [q[0] as f64, q[1] as f64, q[2] as f64];
                }
                let checked = untangle::mesh::validate(&held);
                loads.push(t.elapsed().as_secs_f64() * 1e3);
                if let Err(e) = checked {
                    eprintln!("error: {e}");
                    std::process::exit(1);
                }
                analyzer.run(&held, &topo).map(|a| a.timings)
            } else {
                analyzer.run(&mesh, &topo).map(|a| a.timings)
            }
        } else {
            analyzer.run_full(&mesh, &topo).map(|a| a.timings)
        };
        match result {
            Ok(t) => frames.push(t),
            Err(e) => {
                eprintln!("error: {e}");
                std::process::exit(1);
            }
        }
    }
    if motion_only {
        return;
    }
    frames.sort_by(|a, b| a.total.total_cmp(&b.total));
    let t = frames[frames.len() / 2];
    if incremental {
        println!("moved triangles a frame: {}", analyzer.moved_triangles());
    }
    if !loads.is_empty() {
        loads.sort_by(f64::total_cmp);
        println!(
            "median load ({}): {:.3} ms",
            if wire_new { "load" } else { "widen + validate" },
            loads[loads.len() / 2]
        );
    }
    println!(
        "median of {runs}: total {:.2} ms (broad {:.2}, narrow {:.2}, paths {:.2}, regions {:.2})",
        t.total, t.broad, t.narrow, t.paths, t.regions
    );
}

/// The twentieth of the vertices above z = 0 nearest (in x, y) that half's middle vertex.
fn patch(positions: &[[f64; 3]]) -> Vec<usize> {
    let upper: Vec<usize> = (0..positions.len())
        .filter(|&i| positions[i][2] > 0.0)
        .collect();
    let Some(&mid) = upper.get(upper.len() / 2) else {
        return Vec::new();
    };
    let c = positions[mid];
    let mut by_distance: Vec<(f64, usize)> = upper
        .iter()
        .map(|&i| {
            let p = positions[i];
            ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2), i)
        })
        .collect();
    by_distance.sort_by(|a, b| a.0.total_cmp(&b.0));
    by_distance
        .iter()
        .take(positions.len() / 20)
        .map(|&(_, i)| i)
        .collect()
}
