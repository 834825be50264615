//! Benchmark of the whole analysis on the tangled benchmark sheets; prints a table (and, with
//! `--json`, one JSON object a line for `scripts/bench_gia.py`, which puts MeshLab and MeshLib
//! beside these figures in the same run).
//!
//! ```sh
//! cargo bench --bench gia_table            # the table
//! cargo bench --bench gia_table -- --json  # machine-readable
//! ```
//!
//! Rows: `cold` is a fresh [`Analyzer`] (clusters, tree and all, as `untangle analyze` runs);
//! `warm` is [`Analyzer::run_full`] on a kept analyzer (the tree refitted, every pair retested:
//! a simulator frame where everything moved); `incremental` moves a patch of the flap (about 5%
//! of the vertices) each frame and runs [`Analyzer::run`]; `drift` moves every vertex each frame
//! by about 1% of an edge along a slow wave ([`scenes::drift`]: a sheet in slow motion everywhere,
//! as a simulator sends it) and runs [`Analyzer::run`], median and mean over `DRIFT` frames (the
//! mean includes the frames where vertices leave their boxes). Medians of `REPS` runs.

use std::time::Instant;
use untangle::gia::Analyzer;
use untangle::mesh::{validate, Topology};
use untangle::scenes;

const REPS: usize = 15;
const DRIFT: usize = 40;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

fn main() {
    let json = std::env::args().any(|a| a == "--json");
    let quick = std::env::args().any(|a| a == "--quick");
    let sizes: &[usize] = if quick {
        &[36, 126]
    } else {
        &[36, 126, 224, 400]
    };
    let threads = rayon::current_num_threads();
    if !json {
        println!("GIA on tangled_sheet, {threads} threads, median of {REPS} runs (ms)");
        println!(
            "{:>9} {:>6} {:>8} {:>9} {:>9} {:>9} {:>12} {:>9} {:>9} {:>10}",
            "triangles",
            "paths",
            "segments",
            "cold",
            "warm",
            "broad",
            "incremental",
            "moved",
            "drift",
            "drift mean"
        );
    }
    for &n in sizes {
        let mesh = scenes::build("tangled_sheet", Some(n)).expect("scene");
        validate(&mesh).expect("valid scene");
        let topo = Topology::build(&mesh).expect("manifold scene");
        let mut cold = Vec::new();
        let mut first = None;
        for _ in 0..REPS.min(7) {
            let t = Instant::now();
            let a = Analyzer::default().run(&mesh, &topo).expect("analysis");
            cold.push(t.elapsed().as_secs_f64() * 1e3);
            first.get_or_insert(a);
        }
        let a = first.expect("one run");
        let mut an = Analyzer::default();
        an.run_full(&mesh, &topo).expect("analysis");
        let mut warm = Vec::new();
        let mut broad = Vec::new();
        for _ in 0..REPS {
            let t = Instant::now();
            let r = an.run_full(&mesh, &topo).expect("analysis");
            warm.push(t.elapsed().as_secs_f64() * 1e3);
            broad.push(r.timings.broad);
        }
        // Incremental: a patch of the flap (z > 0) around one bump breathes up and down.
        let mut moving = mesh.clone();
        let c = moving
            .positions
            .iter()
            .enumerate()
            .filter(|(_, p)| p[2] > 0.0)
            .map(|(i, _)| i)
            .collect::<Vec<_>>();
        let centre = moving.positions[c[c.len() / 2]];
        let mut dist: Vec<(f64, usize)> = c
            .iter()
            .map(|&i| {
                let p = moving.positions[i];
                ((p[0] - centre[0]).powi(2) + (p[1] - centre[1]).powi(2), i)
            })
            .collect();
        dist.sort_by(|a, b| a.0.total_cmp(&b.0));
        let patch: Vec<usize> = dist
            .iter()
            .take(mesh.vertex_count() / 20)
            .map(|&(_, i)| i)
            .collect();
        let mut inc = Analyzer::default();
        inc.run(&moving, &topo).expect("analysis");
        let mut incremental = Vec::new();
        let mut moved = 0;
        for f in 0..REPS {
            let dz = if f % 2 == 0 { 1e-4 } else { -1e-4 };
            for &i in &patch {
                moving.positions[i][2] += dz;
            }
            let t = Instant::now();
            inc.run(&moving, &topo).expect("analysis");
            incremental.push(t.elapsed().as_secs_f64() * 1e3);
            moved = inc.moved_triangles();
        }
        // Drift: every vertex moves a little every frame.
        let mut drifting = mesh.clone();
        let mut an = Analyzer::default();
        an.run(&drifting, &topo).expect("analysis");
        let mut drift = Vec::new();
        for f in 0..DRIFT {
            scenes::drift(&mut drifting, f);
            let t = Instant::now();
            an.run(&drifting, &topo).expect("analysis");
            drift.push(t.elapsed().as_secs_f64() * 1e3);
        }
        let drift_mean = drift.iter().sum::<f64>() / drift.len() as f64;
        let drift = median(drift);
        let (c, w, b, i) = (
            median(cold),
            median(warm),
            median(broad),
            median(incremental),
        );
        if json {
            println!(
                "{{\"size\": {n}, \"triangles\": {}, \"paths\": {}, \"segments\": {}, \"cold_ms\": {c:.3}, \"warm_ms\": {w:.3}, \"broad_ms\": {b:.3}, \"incremental_ms\": {i:.3}, \"moved_triangles\": {moved}, \"drift_ms\": {drift:.3}, \"drift_mean_ms\": {drift_mean:.3}, \"threads\": {threads}}}",
                mesh.triangle_count(), a.paths.len(), a.segments.len()
            );
        } else {
            println!(
                "{:>9} {:>6} {:>8} {:>9.2} {:>9.2} {:>9.2} {:>12.2} {:>9} {:>9.2} {:>10.2}",
                mesh.triangle_count(),
                a.paths.len(),
                a.segments.len(),
                c,
                w,
                b,
                i,
                moved,
                drift,
                drift_mean
            );
        }
    }
}
