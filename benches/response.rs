//! Response benchmark: correspondence (RBF fits + target location), forces and masks for one
//! frame of the `tangled_sheet` scene at the paper's sizes and at 100k triangles (target: 2 ms
//! median at 100k). The analysis is made once outside the timed loop; the `Responder` is warm
//! (its uv BVH built), as in the daemon's steady state.
//!
//! Run: `cargo bench --bench response`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use untangle::gia::analyze_with_topology;
use untangle::mesh::Topology;
use untangle::response::{Responder, ResponseSettings};

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("response");
    g.sample_size(30);
    for n in [36usize, 126, 224] {
        let mesh = match untangle::scenes::build("tangled_sheet", Some(n)) {
            Ok(m) => m,
            Err(e) => {
                eprintln!("skipping tangled_sheet {n}: {e}");
                continue;
            }
        };
        let topo = Topology::build(&mesh).expect("scene topology");
        let analysis = analyze_with_topology(&mesh, &topo).expect("scene analysis");
        let settings = ResponseSettings::default();
        let mut r = Responder::default();
        let resp = r.run(&mesh, &topo, &analysis, &settings).expect("response");
        eprintln!(
            "tangled_sheet {n}: {} triangles, {} paths, {} targets, {} samples, {} issues",
            mesh.triangle_count(),
            analysis.paths.len(),
            resp.targets,
            resp.samples,
            resp.issues.len()
        );
        g.bench_with_input(
            BenchmarkId::new("tangled_sheet", mesh.triangle_count()),
            &(),
            |b, _| {
                b.iter(|| {
                    r.run(&mesh, &topo, &analysis, &settings)
                        .expect("response")
                        .targets
                })
            },
        );
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
