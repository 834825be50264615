//! Per-stage timing of repeated full analyses of one mesh (a kept analyzer, every pair retested):
//!
//! ```sh
//! cargo run --release --example analyze_timing -- sheet.obj 20
//! ```
//!
//! Prints the median frame's total and its broad, narrow, paths and regions times in ms.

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
    let (mesh, topo) = match untangle::io::load_mesh(Path::new(&path)) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(2);
        }
    };
    let mut analyzer = untangle::gia::Analyzer::default();
    let mut frames = Vec::with_capacity(runs);
    for _ in 0..runs {
        match analyzer.run_full(&mesh, &topo) {
            Ok(a) => frames.push(a.timings),
            Err(e) => {
                eprintln!("error: {e}");
                std::process::exit(1);
            }
        }
    }
    frames.sort_by(|a, b| a.total.total_cmp(&b.total));
    let t = frames[frames.len() / 2];
    println!(
        "median of {runs}: total {:.2} ms (broad {:.2}, narrow {:.2}, paths {:.2}, regions {:.2})",
        t.total, t.broad, t.narrow, t.paths, t.regions
    );
}
