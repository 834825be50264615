//! The whole analysis, stage after stage, with timings.

use super::{
    broad_phase::BroadPhase, chains, classify, regions, tri_tri, Analysis, GiaError, Timings,
};
use crate::mesh::{validate, Mesh, Topology};
use std::time::Instant;

/// Analyses one mesh state from scratch: validates, builds the topology, runs every stage.
pub fn analyze(mesh: &Mesh) -> Result<Analysis, GiaError> {
    validate(mesh)?;
    let topo = Topology::build(mesh)?;
    Ok(analyze_with_topology(mesh, &topo))
}

/// Analyses a validated mesh whose topology is already known.
pub fn analyze_with_topology(mesh: &Mesh, topo: &Topology) -> Analysis {
    Analyzer::default().run(mesh, topo)
}

/// Reusable analysis state: the BVH (refitted between frames of one mesh generation) and buffers.
#[derive(Default)]
pub struct Analyzer {
    broad: BroadPhase,
    candidates: Vec<[u32; 2]>,
}

impl Analyzer {
    /// Runs every stage on `mesh` (validated, with topology `topo`).
    pub fn run(&mut self, mesh: &Mesh, topo: &Topology) -> Analysis {
        let t0 = Instant::now();
        self.broad.candidates(mesh, topo, &mut self.candidates);
        let t1 = Instant::now();
        let segments = tri_tri::intersect_pairs(mesh, topo, &self.candidates);
        let t2 = Instant::now();
        let chains = chains::assemble(topo, &segments);
        let mut paths = classify::classify(mesh, topo, &segments, &chains);
        let t3 = Instant::now();
        regions::inside_regions(mesh, topo, &mut paths);
        let t4 = Instant::now();
        let mut intersecting_pairs: Vec<[u32; 2]> = segments.iter().map(|s| s.tris).collect();
        intersecting_pairs.sort_unstable();
        intersecting_pairs.dedup();
        let ms = |a: Instant, b: Instant| (b - a).as_secs_f64() * 1e3;
        Analysis {
            vertices: mesh.vertex_count(),
            triangles: mesh.triangle_count(),
            components: topo.component_count,
            segments,
            intersecting_pairs,
            paths,
            timings: Timings {
                broad: ms(t0, t1),
                narrow: ms(t1, t2),
                paths: ms(t2, t3),
                regions: ms(t3, t4),
                total: ms(t0, Instant::now()),
            },
        }
    }
}
