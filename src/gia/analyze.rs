//! The whole analysis, stage after stage, with timings.

use super::broad_phase::BroadPhase;
use super::predicates::PlaneFilter;
use super::tri_tri::{self, NarrowContext};
use super::{chains, classify, regions, Analysis, GiaError, Segment, Timings};
use crate::mesh::{validate, Mesh, Topology};
use std::time::Instant;

/// Analyses one mesh state from scratch: validates, builds the topology, runs every stage.
pub fn analyze(mesh: &Mesh) -> Result<Analysis, GiaError> {
    validate(mesh)?;
    let topo = Topology::build(mesh)?;
    analyze_with_topology(mesh, &topo)
}

/// Analyses a validated mesh whose topology is already known.
pub fn analyze_with_topology(mesh: &Mesh, topo: &Topology) -> Result<Analysis, GiaError> {
    Analyzer::default().run(mesh, topo)
}

/// The exact intersection segment of triangles `a` and `b` of a validated mesh (`None` when they
/// do not cross, or share an edge). Symmetric in `a` and `b`.
pub fn intersect_triangles(mesh: &Mesh, topo: &Topology, a: u32, b: u32) -> Option<Segment> {
    let planes: Vec<PlaneFilter> = [a, b]
        .iter()
        .map(|&t| {
            let [p, q, r] = mesh.triangle_points(t as usize);
            PlaneFilter::new(p, q, r)
        })
        .collect();
    // The context indexes planes by triangle id: give it a sparse view through a full table.
    let mut table = vec![planes[0]; mesh.triangle_count()];
    table[a as usize] = planes[0];
    table[b as usize] = planes[1];
    NarrowContext {
        mesh,
        topo,
        planes: &table,
    }
    .intersect(a, b)
}

/// Reusable analysis state: the BVH (refitted between frames of one mesh generation) and buffers.
#[derive(Default)]
pub struct Analyzer {
    broad: BroadPhase,
    candidates: Vec<[u32; 2]>,
    planes: Vec<PlaneFilter>,
}

impl Analyzer {
    /// Runs every stage on `mesh` (validated, with topology `topo`).
    pub fn run(&mut self, mesh: &Mesh, topo: &Topology) -> Result<Analysis, GiaError> {
        let t0 = Instant::now();
        self.broad.candidates(mesh, topo, &mut self.candidates);
        let t1 = Instant::now();
        tri_tri::triangle_planes(mesh, &mut self.planes);
        let ctx = NarrowContext {
            mesh,
            topo,
            planes: &self.planes,
        };
        let mut segments = Vec::new();
        tri_tri::intersect_pairs(&ctx, &self.candidates, &mut segments);
        let t2 = Instant::now();
        let chains = chains::assemble(topo, &segments)?;
        let mut paths = classify::classify(mesh, topo, &segments, &chains);
        let t3 = Instant::now();
        regions::inside_regions(mesh, topo, &mut paths);
        let t4 = Instant::now();
        let mut intersecting_pairs: Vec<[u32; 2]> = segments.iter().map(|s| s.tris).collect();
        intersecting_pairs.sort_unstable();
        intersecting_pairs.dedup();
        let ms = |a: Instant, b: Instant| (b - a).as_secs_f64() * 1e3;
        Ok(Analysis {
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
        })
    }
}
