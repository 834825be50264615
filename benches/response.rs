//! Response benchmark: correspondence (RBF fits + target location), forces and masks for one
//! frame of the `tangled_sheet` scene at the paper's sizes and at 100k triangles (target: 2 ms
//! median at 100k). The analysis is made once outside the timed loop; the `Responder` is warm
//! (its uv BVH built), as in the daemon's steady state. At 100k triangles also in physical
//! units (masses and a time step declared), with the simulator keeping its own layers apart
//! (`self_contact = simulator`) and with the daemon keeping them apart (`daemon`: the keeper's
//! vertex-triangle and edge-edge search over the whole cloth every frame).
//!
//! Run: `cargo bench --bench response`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use untangle::gia::analyze_with_topology;
use untangle::mesh::Topology;
use untangle::response::{Masses, Physics, Responder, ResponseSettings, SelfContact};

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
        if n != 224 {
            continue;
        }
        let unspread = ResponseSettings {
            spread_rings: 0,
            ..settings.clone()
        };
        for (name, self_contact, settings) in [
            ("physical_simulator", SelfContact::Simulator, &settings),
            (
                "physical_simulator_unspread",
                SelfContact::Simulator,
                &unspread,
            ),
            ("physical_daemon", SelfContact::Daemon, &settings),
        ] {
            let physics = Physics {
                masses: Masses::Uniform(1e-3),
                dt: 1.0 / 120.0,
                thickness: 0.0,
                self_contact,
            };
            let mut r = Responder::default();
            let resp = r
                .run_with(&mesh, &topo, &analysis, settings, &physics)
                .expect("response");
            eprintln!(
                "{name}: {} vertices kept apart, {} settling",
                resp.coupling.kept_apart, resp.coupling.settling_vertices
            );
            g.bench_with_input(
                BenchmarkId::new(name, mesh.triangle_count()),
                &(),
                |b, _| {
                    b.iter(|| {
                        r.run_with(&mesh, &topo, &analysis, settings, &physics)
                            .expect("response")
                            .coupling
                            .kept_apart
                    })
                },
            );
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
