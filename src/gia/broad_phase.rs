//! Broad phase: candidate triangle pairs whose boxes overlap, from parry's BVH over clusters.
//!
//! Triangles are grouped into clusters of [`CLUSTER`] triangles that are close on the cloth (by a
//! Morton order of their uv centroids within each cloth piece, fixed per mesh generation). parry's
//! `Bvh` holds one leaf a cluster; its self-traversal gives overlapping cluster pairs, and within
//! those the triangle boxes are compared directly. Clustering keeps the tree and its traversal
//! small: a cloth triangle's box always overlaps its ~12 neighbours', and those pairs would
//! otherwise dominate the traversal.
//!
//! Boxes are single precision (parry3d is `f32`), rounded outward so that every pair whose exact
//! double-precision boxes touch is reported: the broad phase may add candidates, never lose one.
//! Pairs that cannot cross are dropped here: pairs sharing an edge (see `tri_tri`), and pairs
//! sharing only a vertex whose fan is flat (see `flat_fans`).
//! The tree is kept between frames of one mesh generation and refitted, not rebuilt.

use crate::mesh::{Mesh, Topology};
use parry3d::bounding_volume::Aabb;
use parry3d::math::Vector;
use parry3d::partitioning::{Bvh, BvhBuildStrategy, BvhWorkspace};
use rayon::prelude::*;
use wide::f32x8;

/// Triangles a BVH leaf.
pub(crate) const CLUSTER: usize = 8;

#[derive(Default)]
pub(crate) struct BroadPhase {
    /// Triangle ids in cluster order; cluster `c` is `order[c * CLUSTER..]`.
    order: Vec<u32>,
    /// Vertex ids of the triangles in cluster order (contiguous for the pair scan).
    tris: Vec<[u32; 3]>,
    /// Boxes of the triangles in cluster order: `[lo x, lo y, lo z, hi x, hi y, hi z]`.
    boxes: Vec<[f32; 6]>,
    /// The same boxes per cluster, coordinate-major, padded with empty boxes: the layout the
    /// eight-wide box test vectorizes over.
    soa: Vec<ClusterBoxes>,
    cluster_aabbs: Vec<Aabb>,
    /// Clusters holding a triangle that moved this frame.
    cluster_moved: Vec<bool>,
    bvh: Option<Bvh>,
    workspace: BvhWorkspace,
    /// The triangle count the clusters were made for.
    made_for: usize,
}

/// The f32 box of a triangle, rounded outward.
#[inline]
fn triangle_box(p: [[f64; 3]; 3]) -> [f32; 6] {
    let mut b = [0f32; 6];
    for k in 0..3 {
        let mn = p[0][k].min(p[1][k]).min(p[2][k]);
        let mx = p[0][k].max(p[1][k]).max(p[2][k]);
        b[k] = (mn as f32).next_down();
        b[k + 3] = (mx as f32).next_up();
    }
    b
}

/// The boxes of one cluster's triangles, one eight-lane vector a bound (`lo x, lo y, lo z, hi x,
/// hi y, hi z`), padded with empty boxes: the eight box tests of a triangle against a cluster
/// are six vector comparisons.
#[derive(Clone, Copy)]
struct ClusterBoxes {
    b: [f32x8; 6],
}

impl ClusterBoxes {
    fn new(boxes: &[[f32; 6]]) -> Self {
        let mut lanes = [[f32::INFINITY; CLUSTER]; 6];
        for hi in &mut lanes[3..] {
            *hi = [f32::NEG_INFINITY; CLUSTER];
        }
        for (k, b) in boxes.iter().enumerate() {
            for a in 0..6 {
                lanes[a][k] = b[a];
            }
        }
        ClusterBoxes {
            b: lanes.map(f32x8::from),
        }
    }

    /// Bit `k` set when box `q` overlaps this cluster's box `k`.
    #[inline]
    fn overlaps(&self, q: &[f32; 6]) -> u32 {
        let s = |i: usize| f32x8::splat(q[i]);
        let m = s(0).simd_le(self.b[3])
            & self.b[0].simd_le(s(3))
            & s(1).simd_le(self.b[4])
            & self.b[1].simd_le(s(4))
            & s(2).simd_le(self.b[5])
            & self.b[2].simd_le(s(5));
        m.to_bitmask()
    }
}

#[inline]
fn boxes_overlap(a: &[f32; 6], b: &[f32; 6]) -> bool {
    a[0] <= b[3] && b[0] <= a[3] && a[1] <= b[4] && b[1] <= a[4] && a[2] <= b[5] && b[2] <= a[5]
}

/// Interleaves the low 16 bits of `x` and `y`.
fn morton(x: u32, y: u32) -> u32 {
    fn spread(mut v: u32) -> u32 {
        v &= 0xffff;
        v = (v | (v << 8)) & 0x00ff_00ff;
        v = (v | (v << 4)) & 0x0f0f_0f0f;
        v = (v | (v << 2)) & 0x3333_3333;
        v = (v | (v << 1)) & 0x5555_5555;
        v
    }
    spread(x) | (spread(y) << 1)
}

impl BroadPhase {
    /// Forgets the clusters and the tree (for a new mesh generation).
    pub(crate) fn reset(&mut self) {
        *self = BroadPhase::default();
    }

    fn make_clusters(&mut self, mesh: &Mesh, topo: &Topology) {
        let n = mesh.triangle_count();
        let mut lo = vec![[f64::INFINITY; 2]; topo.component_count.max(1)];
        let mut hi = vec![[f64::NEG_INFINITY; 2]; topo.component_count.max(1)];
        let centroid = |t: usize| {
            let u = mesh.triangle_uvs(t);
            [
                (u[0][0] + u[1][0] + u[2][0]) / 3.0,
                (u[0][1] + u[1][1] + u[2][1]) / 3.0,
            ]
        };
        for t in 0..n {
            let c = topo.tri_component[t] as usize;
            let p = centroid(t);
            for k in 0..2 {
                lo[c][k] = lo[c][k].min(p[k]);
                hi[c][k] = hi[c][k].max(p[k]);
            }
        }
        let mut keyed: Vec<(u64, u32)> = (0..n)
            .into_par_iter()
            .map(|t| {
                let c = topo.tri_component[t] as usize;
                let p = centroid(t);
                let q = |k: usize| {
                    let span = hi[c][k] - lo[c][k];
                    let f = if span > 0.0 {
                        (p[k] - lo[c][k]) / span
                    } else {
                        0.0
                    };
                    (f.clamp(0.0, 1.0) * 65535.0) as u32
                };
                (((c as u64) << 32) | morton(q(0), q(1)) as u64, t as u32)
            })
            .collect();
        // Keys are unique per triangle (the id breaks ties), so the order is deterministic.
        keyed.par_sort_unstable();
        self.order = keyed.into_iter().map(|(_, t)| t).collect();
        self.tris = self
            .order
            .iter()
            .map(|&t| mesh.triangles[t as usize])
            .collect();
        self.bvh = None;
        self.made_for = n;
    }

    /// All triangle pairs `[a, b]`, `a < b`, whose boxes overlap and that may cross. With
    /// `moved` (one flag a triangle), only pairs with at least one moved triangle are reported,
    /// and only the boxes of clusters holding a moved triangle are recomputed.
    pub(crate) fn candidates(
        &mut self,
        mesh: &Mesh,
        topo: &Topology,
        flat: &[bool],
        moved: Option<&[bool]>,
        out: &mut Vec<[u32; 2]>,
    ) {
        out.clear();
        let n = mesh.triangle_count();
        let mut moved = moved;
        if self.made_for != n || self.order.len() != n || self.bvh.is_none() {
            self.make_clusters(mesh, topo);
            moved = None;
        }
        let nc = n.div_ceil(CLUSTER);
        let order = &self.order;
        let range = |c: usize| c * CLUSTER..((c + 1) * CLUSTER).min(n);
        let is_moved = |i: usize| moved.is_none_or(|m| m[order[i] as usize]);
        self.cluster_moved.clear();
        self.cluster_moved
            .par_extend((0..nc).into_par_iter().map(|c| range(c).any(is_moved)));
        let cluster_moved = &self.cluster_moved;
        self.boxes.resize(n, [0.0; 6]);
        self.soa.resize(nc, ClusterBoxes::new(&[]));
        self.cluster_aabbs
            .resize(nc, Aabb::new(Vector::ZERO, Vector::ZERO));
        self.boxes
            .par_chunks_mut(CLUSTER)
            .zip(self.soa.par_iter_mut())
            .zip(self.cluster_aabbs.par_iter_mut())
            .enumerate()
            .filter(|(c, _)| cluster_moved[*c])
            .for_each(|(c, ((bx, soa), aabb))| {
                for (k, b) in bx.iter_mut().enumerate() {
                    *b = triangle_box(mesh.triangle_points(order[c * CLUSTER + k] as usize));
                }
                *soa = ClusterBoxes::new(bx);
                let mut u = bx[0];
                for x in &bx[1..] {
                    for k in 0..3 {
                        u[k] = u[k].min(x[k]);
                        u[k + 3] = u[k + 3].max(x[k + 3]);
                    }
                }
                *aabb = Aabb::new(Vector::new(u[0], u[1], u[2]), Vector::new(u[3], u[4], u[5]));
            });
        match &mut self.bvh {
            Some(bvh) if bvh.leaf_count() as usize == nc => {
                for (c, aabb) in self.cluster_aabbs.iter().enumerate() {
                    if cluster_moved[c] {
                        bvh.insert_or_update_partially(*aabb, c as u32, 0.0);
                    }
                }
                bvh.refit(&mut self.workspace);
            }
            _ => {
                self.bvh = Some(Bvh::from_leaves(
                    BvhBuildStrategy::Binned,
                    &self.cluster_aabbs,
                ));
            }
        }
        let Some(bvh) = &self.bvh else { return };
        let boxes = &self.boxes;

        let pairs: Vec<(u32, u32)> = if moved.is_some() {
            // Only pairs with a moved cluster matter: query the tree with each moved cluster's
            // box instead of traversing it against itself. A pair of two moved clusters is
            // found from both; the lower id keeps it.
            let cboxes = &self.cluster_aabbs;
            (0..nc as u32)
                .into_par_iter()
                .filter(|&c| cluster_moved[c as usize])
                .flat_map_iter(|c| {
                    bvh.intersect_aabb(&cboxes[c as usize])
                        .filter(move |&d| d != c && (!cluster_moved[d as usize] || c < d))
                        .map(move |d| (c, d))
                        .chain(std::iter::once((c, c)))
                })
                .collect()
        } else {
            let mut all = bvh.traverse_bvtt_single_tree_parallel::<false>();
            all.extend((0..nc as u32).map(|c| (c, c)));
            all
        };
        let tris = &self.tris;
        // Whether a pair sharing vertices may still cross: not when it shares an edge, nor when
        // it shares a single vertex whose fan is flat.
        let keep = |ta: &[u32; 3], tb: &[u32; 3]| -> bool {
            let mut shared = 0;
            let mut v = 0;
            for x in ta {
                if tb.contains(x) {
                    shared += 1;
                    v = *x;
                }
            }
            match shared {
                0 => true,
                1 => !flat.get(v as usize).copied().unwrap_or(false),
                _ => false,
            }
        };
        let cboxes = &self.cluster_aabbs;
        let as6 = |a: &Aabb| [a.mins.x, a.mins.y, a.mins.z, a.maxs.x, a.maxs.y, a.maxs.z];
        let soa = &self.soa;
        let chunks: Vec<Vec<[u32; 2]>> = pairs
            .par_chunks(256)
            .map(|chunk| {
                let mut found = Vec::new();
                for &(ca, cb) in chunk {
                    let (ca, cb) = (ca as usize, cb as usize);
                    let ra = ca * CLUSTER..((ca + 1) * CLUSTER).min(n);
                    let boxb = as6(&cboxes[cb]);
                    for i in ra {
                        if ca != cb && !boxes_overlap(&boxes[i], &boxb) {
                            continue;
                        }
                        let mut mask = soa[cb].overlaps(&boxes[i]);
                        let a = order[i];
                        let ta = &tris[i];
                        if ca == cb {
                            // Within a cluster, each pair once.
                            let k = i - ca * CLUSTER;
                            mask &= !((2u32 << k) - 1);
                        }
                        let i_moved = is_moved(i);
                        while mask != 0 {
                            let k = mask.trailing_zeros() as usize;
                            mask &= mask - 1;
                            if !i_moved && !is_moved(cb * CLUSTER + k) {
                                continue;
                            }
                            let j = cb * CLUSTER + k;
                            if keep(ta, &tris[j]) {
                                let b = order[j];
                                found.push(if a < b { [a, b] } else { [b, a] });
                            }
                        }
                    }
                }
                found
            })
            .collect();
        out.reserve(chunks.iter().map(Vec::len).sum());
        for c in chunks {
            out.extend_from_slice(&c);
        }
    }
}
