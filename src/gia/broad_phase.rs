//! Broad phase: candidate triangle pairs whose boxes overlap, from parry's BVH.
//!
//! Boxes are single precision (parry3d is `f32`), rounded outward so that every pair whose exact
//! double-precision boxes touch is reported: the broad phase may only add candidates, never lose
//! one. Pairs sharing an edge are dropped here (see `tri_tri` for why they cannot cross).
//! The tree is kept between calls: a mesh with the same triangle count is refitted, not rebuilt.

use crate::mesh::{Mesh, Topology};
use parry3d::bounding_volume::Aabb;
use parry3d::math::Vector;
use parry3d::partitioning::{Bvh, BvhBuildStrategy, BvhWorkspace};

#[derive(Default)]
pub(crate) struct BroadPhase {
    bvh: Option<Bvh>,
    workspace: BvhWorkspace,
    aabbs: Vec<Aabb>,
}

/// The f32 box of a triangle, rounded outward.
fn triangle_aabb(p: [[f64; 3]; 3]) -> Aabb {
    let mut lo = [0f32; 3];
    let mut hi = [0f32; 3];
    for k in 0..3 {
        let mn = p[0][k].min(p[1][k]).min(p[2][k]);
        let mx = p[0][k].max(p[1][k]).max(p[2][k]);
        lo[k] = (mn as f32).next_down();
        hi[k] = (mx as f32).next_up();
    }
    Aabb::new(
        Vector::new(lo[0], lo[1], lo[2]),
        Vector::new(hi[0], hi[1], hi[2]),
    )
}

impl BroadPhase {
    /// All triangle pairs `[a, b]`, `a < b`, whose boxes overlap and that share no edge.
    pub(crate) fn candidates(&mut self, mesh: &Mesh, _topo: &Topology, out: &mut Vec<[u32; 2]>) {
        use rayon::prelude::*;
        out.clear();
        let n = mesh.triangle_count();
        self.aabbs.clear();
        self.aabbs.par_extend(
            (0..n)
                .into_par_iter()
                .map(|t| triangle_aabb(mesh.triangle_points(t))),
        );
        match &mut self.bvh {
            Some(bvh) if bvh.leaf_count() as usize == n => {
                for (i, aabb) in self.aabbs.iter().enumerate() {
                    bvh.insert_or_update_partially(*aabb, i as u32, 0.0);
                }
                bvh.refit(&mut self.workspace);
            }
            _ => {
                self.bvh = Some(Bvh::from_leaves(BvhBuildStrategy::Binned, &self.aabbs));
            }
        }
        let Some(bvh) = &self.bvh else { return };
        let pairs = bvh.traverse_bvtt_single_tree_parallel::<false>();
        let tris = &mesh.triangles;
        out.par_extend(pairs.into_par_iter().filter_map(|(a, b)| {
            let (ta, tb) = (&tris[a as usize], &tris[b as usize]);
            let shared = ta.iter().filter(|v| tb.contains(v)).count();
            (shared < 2).then_some(if a < b { [a, b] } else { [b, a] })
        }));
    }
}
