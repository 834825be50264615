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
//!
//! **Incremental frames** keep the pair list. The broad phase itself only ever lists pairs of
//! triangles that share no vertex; a pair sharing one vertex always has touching boxes, so those
//! pairs come straight from the fans of the vertices that are not flat. Between frames each
//! vertex keeps a *fat box* (its position grown by a margin, see [`BoxMargins`]); a triangle's
//! box is the union of its vertices' fat boxes, so while every vertex stays inside its fat box
//! (checked exactly) the pair list made from those boxes still holds every pair whose exact boxes
//! overlap. Only the triangles at a vertex that left its box get new boxes, and only their pairs
//! are looked up again, by querying the tree with the boxes of their clusters. A slowly moving
//! sheet, where every vertex moves a little every frame, thus skips the tree almost entirely.
//! A full run uses boxes without margin.

use crate::mesh::{Mesh, Topology};
use parry3d::bounding_volume::Aabb;
use parry3d::math::Vector;
use parry3d::partitioning::{Bvh, BvhBuildStrategy, BvhWorkspace};
use rayon::prelude::*;
use wide::{f32x8, u32x8};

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
    /// The vertex ids of each cluster's triangles, the same way (padded with `u32::MAX`).
    soa_tris: Vec<ClusterTris>,
    cluster_aabbs: Vec<Aabb>,
    /// Clusters holding a triangle that moved this frame.
    cluster_moved: Vec<bool>,
    bvh: Option<Bvh>,
    workspace: BvhWorkspace,
    /// The triangle count the clusters were made for.
    made_for: usize,
    /// Per vertex, its fat box (`lo`, `hi`), in `f32` rounded outward.
    vlo: Vec<[f32; 3]>,
    vhi: Vec<[f32; 3]>,
    /// Vertices that left their fat box this frame, and the triangles at them.
    escaped: Vec<bool>,
    /// Vertices whose box has no margin (after a full run, or moving fast).
    fast: Vec<bool>,
    /// How many vertices left their box in the last [`Self::update_boxes`].
    escaped_count: usize,
    reboxed: Vec<bool>,
    /// The pairs without a shared vertex whose (fat) boxes overlap, `a < b`: those that may
    /// touch, and those whose boxes are separated along another direction (asleep).
    disjoint: Vec<[u32; 2]>,
    sleeping: Vec<[u32; 2]>,
    fresh: Vec<[u32; 2]>,
    /// The mesh's mean edge length (margins are fractions of it), found at the first
    /// incremental frame of a mesh generation.
    mean_edge: Option<f64>,
    pub(crate) margins: BoxMargins,
}

/// How much a vertex's fat box grows beyond the vertex, in incremental runs (performance only:
/// the pairs found do not depend on it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxMargins {
    /// The least margin, as a fraction of the mesh's mean edge length.
    pub edge_fraction: f64,
    /// The margin as frames of the vertex's last motion: a vertex moving by `d` a frame gets a
    /// box `frames_ahead * d` wide on each side (at least the least margin).
    pub frames_ahead: f64,
    /// When more than this fraction of the clusters have a vertex out of its box, the pairs are
    /// listed from scratch (a self-traversal of the tree) instead of by one query a cluster.
    pub rescan_fraction: f64,
    /// A vertex that moved so fast that its margin would exceed this fraction of the mean edge
    /// length gets no margin at all (it will leave any box at the next frame anyway, and a box
    /// that large would list too many pairs); pairs at such a vertex are not put to sleep.
    pub max_edge_fraction: f64,
}

impl Default for BoxMargins {
    fn default() -> Self {
        BoxMargins {
            edge_fraction: 0.1,
            frames_ahead: 8.0,
            rescan_fraction: 0.25,
            max_edge_fraction: 0.3,
        }
    }
}

/// The largest `f32` at or below `x`, and the smallest at or above it.
#[inline]
fn f32_down(x: f64) -> f32 {
    let f = x as f32;
    if f as f64 > x {
        f.next_down()
    } else {
        f
    }
}

#[inline]
fn f32_up(x: f64) -> f32 {
    let f = x as f32;
    if (f as f64) < x {
        f.next_up()
    } else {
        f
    }
}

/// The vertex ids of one cluster's triangles, one eight-lane vector a corner, padded with
/// `u32::MAX` (no vertex): which of them share a vertex with a triangle is three times three
/// lane comparisons.
#[derive(Clone, Copy)]
struct ClusterTris {
    v: [u32x8; 3],
}

impl ClusterTris {
    fn new(tris: &[[u32; 3]]) -> Self {
        let mut lanes = [[u32::MAX; CLUSTER]; 3];
        for (k, t) in tris.iter().enumerate() {
            for c in 0..3 {
                lanes[c][k] = t[c];
            }
        }
        ClusterTris {
            v: lanes.map(u32x8::from),
        }
    }

    /// Bit `k` set when triangle `k` shares a vertex with `t`.
    #[inline]
    fn sharing(&self, t: &[u32; 3]) -> u32 {
        let mut m = u32x8::splat(0);
        for &x in t {
            let x = u32x8::splat(x);
            m |= self.v[0].simd_eq(x) | self.v[1].simd_eq(x) | self.v[2].simd_eq(x);
        }
        m.to_bitmask()
    }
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

/// Bits a pass of [`radix_order`]: its count array (16 KiB) stays in the first-level cache, and
/// three passes cover a component and a 32-bit Morton code.
const RADIX_BITS: u32 = 11;

/// The indices of `keys` in the order of their keys, equal keys in index order: a stable
/// least-significant-digit radix sort, [`RADIX_BITS`] bits a pass, over the bits the largest
/// key uses.
fn radix_order(keys: &[u64]) -> Vec<u32> {
    const MASK: u64 = (1 << RADIX_BITS) - 1;
    let n = keys.len();
    let mut order: Vec<u32> = (0..n as u32).collect();
    let bits = 64 - keys.iter().copied().max().unwrap_or(0).leading_zeros();
    let mut tmp = vec![0u32; n];
    let mut count = vec![0usize; 1 << RADIX_BITS];
    let mut shift = 0;
    while shift < bits {
        let digit = |i: u32| ((keys[i as usize] >> shift) & MASK) as usize;
        count.fill(0);
        for &i in &order {
            count[digit(i)] += 1;
        }
        let mut sum = 0;
        for c in count.iter_mut() {
            let k = *c;
            *c = sum;
            sum += k;
        }
        for &i in &order {
            let d = digit(i);
            tmp[count[d]] = i;
            count[d] += 1;
        }
        std::mem::swap(&mut order, &mut tmp);
        shift += RADIX_BITS;
    }
    order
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
        let margins = self.margins;
        *self = BroadPhase::default();
        self.margins = margins;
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
        let keys: Vec<u64> = (0..n)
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
                ((c as u64) << 32) | morton(q(0), q(1)) as u64
            })
            .collect();
        // A stable sort: triangles with the same key stay in id order, so the order is
        // deterministic.
        self.order = radix_order(&keys);
        self.tris = self
            .order
            .iter()
            .map(|&t| mesh.triangles[t as usize])
            .collect();
        self.soa_tris = self.tris.chunks(CLUSTER).map(ClusterTris::new).collect();
        self.bvh = None;
        self.made_for = n;
        self.mean_edge = None;
    }

    /// Updates the vertices' boxes for a new frame: kept from the last frame where the vertex is
    /// still inside its fat box, given `previous` (the last frame's positions); exact point boxes
    /// for every vertex without it. Returns whether the last frame's state was kept (else the
    /// clusters were made anew and the next [`Self::candidates`] call must be a full one).
    pub(crate) fn update_boxes(
        &mut self,
        mesh: &Mesh,
        topo: &Topology,
        previous: Option<Previous<'_>>,
    ) -> bool {
        let (n, nv) = (mesh.triangle_count(), mesh.vertex_count());
        let mut previous = previous.filter(|p| p.len() == nv);
        if self.made_for != n
            || self.order.len() != n
            || self.bvh.is_none()
            || self.vlo.len() != nv
            || self.reboxed.len() != n
        {
            self.make_clusters(mesh, topo);
            previous = None;
        }
        self.update_vertex_boxes(mesh, previous);
        self.escaped_count = self.escaped.par_iter().filter(|&&e| e).count();
        previous.is_some()
    }

    /// Whether so many vertices left their boxes that the frame is best analysed as a full one
    /// (the boxes stay as they are).
    pub(crate) fn mostly_escaped(&self) -> bool {
        self.escaped_count as f64 > self.margins.rescan_fraction * self.escaped.len() as f64
    }

    /// All triangle pairs `[a, b]`, `a < b`, whose boxes overlap and that may cross, after
    /// [`Self::update_boxes`] for this frame.
    ///
    /// With `moved` (one flag a triangle: one of its vertices moved since the last frame), the
    /// pair list of the last frame is updated where vertices left their boxes, and only pairs
    /// with a moved triangle are reported. Without, everything is made from scratch.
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
        let moved = moved.filter(|m| m.len() == n && self.made_for == n);
        let reboxed_clusters = self.mark_reboxed(mesh);
        let nc = n.div_ceil(CLUSTER);
        let rescan =
            moved.is_none() || reboxed_clusters as f64 > self.margins.rescan_fraction * nc as f64;
        self.rebox_clusters(n);
        self.refit_tree(reboxed_clusters);
        if self.bvh.is_none() {
            return;
        }
        // Pairs without a shared vertex: all of them on a rescan, else those of the triangles
        // with a new box (the others keep theirs from the last call).
        if rescan || reboxed_clusters > 0 {
            self.update_disjoint(mesh, rescan, moved.is_none());
        }
        self.collect(mesh, topo, flat, moved, out);
    }

    /// Marks the triangles at a vertex that left its box (`reboxed`) and the clusters holding
    /// one (`cluster_moved`); returns how many clusters that is.
    fn mark_reboxed(&mut self, mesh: &Mesh) -> usize {
        let n = mesh.triangle_count();
        let escaped = &self.escaped;
        self.reboxed.clear();
        self.reboxed.par_extend(
            mesh.triangles
                .par_iter()
                .with_min_len(4096)
                .map(|t| t.iter().any(|&v| escaped[v as usize])),
        );
        let nc = n.div_ceil(CLUSTER);
        let (order, reboxed) = (&self.order, &self.reboxed);
        let range = |c: usize| c * CLUSTER..((c + 1) * CLUSTER).min(n);
        self.cluster_moved.clear();
        self.cluster_moved.par_extend(
            (0..nc)
                .into_par_iter()
                .with_min_len(1024)
                .map(|c| range(c).any(|i| reboxed[order[i] as usize])),
        );
        self.cluster_moved.iter().filter(|&&m| m).count()
    }

    /// New boxes for the clusters with a reboxed triangle (of `n`): each triangle's is the union
    /// of its vertices' boxes, the cluster's the union of its triangles'.
    fn rebox_clusters(&mut self, n: usize) {
        let nc = n.div_ceil(CLUSTER);
        self.boxes.resize(n, [0.0; 6]);
        self.soa.resize(nc, ClusterBoxes::new(&[]));
        self.cluster_aabbs
            .resize(nc, Aabb::new(Vector::ZERO, Vector::ZERO));
        let (vlo, vhi) = (&self.vlo, &self.vhi);
        let (tris, cluster_moved) = (&self.tris, &self.cluster_moved);
        self.boxes
            .par_chunks_mut(CLUSTER)
            .zip(self.soa.par_iter_mut())
            .zip(self.cluster_aabbs.par_iter_mut())
            .enumerate()
            .filter(|(c, _)| cluster_moved[*c])
            .for_each(|(c, ((bx, soa), aabb))| {
                for (k, b) in bx.iter_mut().enumerate() {
                    let t = tris[c * CLUSTER + k];
                    for a in 0..3 {
                        b[a] = t
                            .iter()
                            .map(|&v| vlo[v as usize][a])
                            .fold(f32::INFINITY, f32::min);
                        b[a + 3] = t
                            .iter()
                            .map(|&v| vhi[v as usize][a])
                            .fold(f32::NEG_INFINITY, f32::max);
                    }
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
    }

    /// Refits the tree to the clusters' new boxes, or builds it if it does not fit them.
    fn refit_tree(&mut self, reboxed_clusters: usize) {
        let nc = self.cluster_aabbs.len();
        match &mut self.bvh {
            Some(bvh) if bvh.leaf_count() as usize == nc => {
                if reboxed_clusters > 0 {
                    for (c, aabb) in self.cluster_aabbs.iter().enumerate() {
                        if self.cluster_moved[c] {
                            bvh.insert_or_update_partially(*aabb, c as u32, 0.0);
                        }
                    }
                    bvh.refit(&mut self.workspace);
                }
            }
            _ => {
                self.bvh = Some(Bvh::from_leaves(
                    BvhBuildStrategy::Binned,
                    &self.cluster_aabbs,
                ));
            }
        }
    }

    /// The pairs of clusters whose boxes overlap (each with itself included): all of them on a
    /// rescan, else those with a reboxed cluster, found by querying the tree with its box.
    fn cluster_pairs(&self, bvh: &Bvh, rescan: bool) -> Vec<(u32, u32)> {
        let nc = self.cluster_aabbs.len();
        if rescan {
            let mut all = bvh.traverse_bvtt_single_tree_parallel::<false>();
            all.extend((0..nc as u32).map(|c| (c, c)));
            return all;
        }
        // A pair of two reboxed clusters is found from both; the lower id keeps it.
        let (cboxes, cluster_moved) = (&self.cluster_aabbs, &self.cluster_moved);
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
    }

    /// Lists the pairs without a shared vertex whose boxes overlap anew (all of them on a
    /// `full` run, else those with a reboxed triangle, the others keeping theirs, awake or
    /// asleep), into `disjoint` (awake) and `sleeping`.
    fn update_disjoint(&mut self, mesh: &Mesh, rescan: bool, full: bool) {
        let Some(bvh) = &self.bvh else { return };
        let pairs = self.cluster_pairs(bvh, rescan);
        let (order, reboxed) = (&self.order, &self.reboxed);
        let view = ClusterView {
            order,
            tris: &self.tris,
            boxes: &self.boxes,
            soa: &self.soa,
            soa_tris: &self.soa_tris,
            cboxes: &self.cluster_aabbs,
        };
        self.fresh.clear();
        scan_cluster_pairs(
            &pairs,
            &view,
            |i, j| full || reboxed[order[i] as usize] || reboxed[order[j] as usize],
            &mut self.fresh,
        );
        // Pairs whose boxes are separated along some direction stay apart while their vertices
        // stay in their boxes: they sleep until one of them gets a new box. (Not at vertices
        // without a margin: they leave their box at the next frame.)
        let (vlo, vhi, fast) = (&self.vlo, &self.vhi, &self.fast);
        let slow = |t: u32| {
            mesh.triangles[t as usize]
                .iter()
                .all(|&v| !fast[v as usize])
        };
        if full && fast.iter().all(|&f| f) {
            // No vertex has a margin (a full run): every pair is awake, none asleep.
            std::mem::swap(&mut self.disjoint, &mut self.fresh);
            self.sleeping.clear();
            return;
        }
        let (asleep, awake): (Vec<[u32; 2]>, Vec<[u32; 2]>) =
            self.fresh.par_drain(..).partition(|&[a, b]| {
                if !slow(a) || !slow(b) {
                    return false;
                }
                let corners =
                    |t: u32| mesh.triangles[t as usize].map(|v| (vlo[v as usize], vhi[v as usize]));
                boxes_separated(&corners(a), &corners(b))
            });
        if full {
            self.disjoint = awake;
            self.sleeping = asleep;
        } else {
            let keep = |&[a, b]: &[u32; 2]| !reboxed[a as usize] && !reboxed[b as usize];
            self.disjoint.retain(keep);
            self.sleeping.retain(keep);
            self.disjoint.extend(awake);
            self.sleeping.extend(asleep);
        }
    }

    /// What may cross now, into `out`: the awake disjoint pairs, and the pairs sharing one
    /// vertex at a vertex whose fan is not flat; with `moved`, only those with a moved triangle.
    fn collect(
        &self,
        mesh: &Mesh,
        topo: &Topology,
        flat: &[bool],
        moved: Option<&[bool]>,
        out: &mut Vec<[u32; 2]>,
    ) {
        let is_moved = |t: u32| moved.is_none_or(|m| m[t as usize]);
        out.par_extend(
            self.disjoint
                .par_iter()
                .with_min_len(4096)
                .filter(|&&[a, b]| is_moved(a) || is_moved(b))
                .copied(),
        );
        out.par_extend(
            (0..mesh.vertex_count() as u32)
                .into_par_iter()
                .with_min_len(1024)
                .filter(|&v| {
                    !flat.get(v as usize).copied().unwrap_or(false)
                        && topo.vertex_tris(v).iter().any(|&t| is_moved(t))
                })
                .flat_map_iter(|v| fan_pairs(mesh, topo.vertex_tris(v), &is_moved)),
        );
    }

    /// Updates the vertices' fat boxes: exact point boxes without `previous` (every vertex then
    /// counts as escaped); else a vertex still inside its box keeps it, and one outside gets a
    /// new box around it, grown by its motion since `previous`.
    fn update_vertex_boxes(&mut self, mesh: &Mesh, previous: Option<Previous<'_>>) {
        let nv = mesh.vertex_count();
        self.vlo.resize(nv, [0.0; 3]);
        self.vhi.resize(nv, [0.0; 3]);
        self.escaped.resize(nv, true);
        self.fast.resize(nv, true);
        let Some(prev) = previous else {
            self.fast.fill(true);
            self.vlo
                .par_iter_mut()
                .zip(self.vhi.par_iter_mut())
                .zip(self.escaped.par_iter_mut())
                .zip(mesh.positions.par_iter())
                .with_min_len(4096)
                .for_each(|(((lo, hi), e), p)| {
                    *lo = p.map(f32_down);
                    *hi = p.map(f32_up);
                    *e = true;
                });
            return;
        };
        let edge = *self.mean_edge.get_or_insert_with(|| {
            let m = mesh.mean_edge_length();
            if m.is_finite() {
                m
            } else {
                0.0
            }
        });
        let least = self.margins.edge_fraction * edge;
        let cap = self.margins.max_edge_fraction * edge;
        let ahead = self.margins.frames_ahead;
        self.vlo
            .par_iter_mut()
            .zip(self.vhi.par_iter_mut())
            .zip(self.escaped.par_iter_mut().zip(self.fast.par_iter_mut()))
            .zip(mesh.positions.par_iter())
            .enumerate()
            .with_min_len(4096)
            .for_each(|(v, (((lo, hi), (e, fast)), p))| {
                let inside = (0..3).all(|k| lo[k] as f64 <= p[k] && p[k] <= hi[k] as f64);
                *e = !inside;
                if inside {
                    return;
                }
                let q = prev.get(v);
                let d = (0..3).map(|k| (p[k] - q[k]).abs()).fold(0.0, f64::max);
                // Each vertex's margin is scaled by its own factor in [1, 2), so that vertices
                // moving alike do not all leave their boxes in the same frame.
                let m = (ahead * d).max(least) * (1.0 + spread(v));
                let m = if m.is_finite() && m <= cap { m } else { 0.0 };
                *fast = m == 0.0;
                for k in 0..3 {
                    lo[k] = f32_down(p[k] - m).min(f32_down(p[k]));
                    hi[k] = f32_up(p[k] + m).max(f32_up(p[k]));
                }
            });
    }
}

/// The last analysed frame's positions: as f64, or as the f32 they arrived in (a frame loaded by
/// `Analyzer::load`; widening is exact, so both give the same numbers).
#[derive(Clone, Copy, Debug)]
pub(crate) enum Previous<'a> {
    F64(&'a [[f64; 3]]),
    /// x, y, z per vertex.
    F32(&'a [f32]),
}

impl Previous<'_> {
    /// Number of vertices.
    pub(crate) fn len(&self) -> usize {
        match self {
            Previous::F64(p) => p.len(),
            Previous::F32(p) => p.len() / 3,
        }
    }

    /// Vertices `range` only.
    pub(crate) fn slice(self, range: std::ops::Range<usize>) -> Self {
        match self {
            Previous::F64(p) => Previous::F64(&p[range]),
            Previous::F32(p) => Previous::F32(&p[3 * range.start..3 * range.end]),
        }
    }

    /// Vertex `v`'s position.
    #[inline]
    pub(crate) fn get(&self, v: usize) -> [f64; 3] {
        match self {
            Previous::F64(p) => p[v],
            Previous::F32(p) => [p[3 * v] as f64, p[3 * v + 1] as f64, p[3 * v + 2] as f64],
        }
    }
}

/// A fixed number in [0, 1) for vertex `v` (a hash).
#[inline]
fn spread(v: usize) -> f64 {
    let h = (v as u64 ^ 0x9e37_79b9_7f4a_7c15).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    (h >> 11) as f64 / (1u64 << 53) as f64
}

/// The pairs of the fan `tris` that share only its vertex (the others share an edge), with a
/// moved triangle.
fn fan_pairs<'a>(
    mesh: &'a Mesh,
    tris: &'a [u32],
    is_moved: &'a (impl Fn(u32) -> bool + Sync),
) -> impl Iterator<Item = [u32; 2]> + 'a {
    tris.iter().enumerate().flat_map(move |(i, &a)| {
        let ta = mesh.triangles[a as usize];
        tris[i + 1..].iter().filter_map(move |&b| {
            let tb = mesh.triangles[b as usize];
            let shared = ta.iter().filter(|x| tb.contains(x)).count();
            (shared == 1 && (is_moved(a) || is_moved(b))).then_some(if a < b {
                [a, b]
            } else {
                [b, a]
            })
        })
    })
}

/// The clusters as [`scan_cluster_pairs`] reads them (arrays in cluster order).
struct ClusterView<'a> {
    order: &'a [u32],
    tris: &'a [[u32; 3]],
    boxes: &'a [[f32; 6]],
    soa: &'a [ClusterBoxes],
    soa_tris: &'a [ClusterTris],
    cboxes: &'a [Aabb],
}

/// Scans the triangle pairs of overlapping cluster pairs with the eight-wide box test and lists
/// those that share no vertex and pass `want` (given positions in cluster order).
fn scan_cluster_pairs(
    pairs: &[(u32, u32)],
    view: &ClusterView<'_>,
    want: impl Fn(usize, usize) -> bool + Sync,
    out: &mut Vec<[u32; 2]>,
) {
    let ClusterView {
        order,
        tris,
        boxes,
        soa,
        soa_tris,
        cboxes,
    } = *view;
    let as6 = |a: &Aabb| [a.mins.x, a.mins.y, a.mins.z, a.maxs.x, a.maxs.y, a.maxs.z];
    let chunks: Vec<Vec<[u32; 2]>> = pairs
        .par_chunks(256)
        .map(|chunk| {
            let mut found = Vec::with_capacity(4 * chunk.len());
            for &(ca, cb) in chunk {
                let (ca, cb) = (ca as usize, cb as usize);
                // The triangles of `ca` whose boxes overlap `cb`'s (padding lanes never do).
                let mut rows = soa[ca].overlaps(&as6(&cboxes[cb]));
                while rows != 0 {
                    let k = rows.trailing_zeros() as usize;
                    rows &= rows - 1;
                    let i = ca * CLUSTER + k;
                    let ta = &tris[i];
                    // Box overlaps with no shared vertex (pairs sharing one come from the fans).
                    let mut mask = soa[cb].overlaps(&boxes[i]) & !soa_tris[cb].sharing(ta);
                    if ca == cb {
                        // Within a cluster, each pair once.
                        mask &= !((2u32 << k) - 1);
                    }
                    while mask != 0 {
                        let k = mask.trailing_zeros() as usize;
                        mask &= mask - 1;
                        let j = cb * CLUSTER + k;
                        if !want(i, j) {
                            continue;
                        }
                        let (a, b) = (order[i], order[j]);
                        found.push(if a < b { [a, b] } else { [b, a] });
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

/// Whether every placement of two triangles' vertices within their boxes (`(lo, hi)` a vertex)
/// is strictly separated along some direction. Tried: the line through the centroids, each
/// triangle's normal, and in each triangle's plane the normals of its edges (for neighbours in
/// one sheet); all taken from the boxes' centres. Any direction is a valid certificate.
fn boxes_separated(a: &[([f32; 3], [f32; 3]); 3], b: &[([f32; 3], [f32; 3]); 3]) -> bool {
    // Centres and radii, the radii grown to cover the rounding of both.
    let cr = |(lo, hi): &([f32; 3], [f32; 3])| {
        let c = [0, 1, 2].map(|k| 0.5 * (lo[k] as f64 + hi[k] as f64));
        let r = [0, 1, 2].map(|k| {
            (0.5 * (hi[k] as f64 - lo[k] as f64)) * (1.0 + 4.0 * f64::EPSILON)
                + 2.0 * f64::EPSILON * c[k].abs()
        });
        (c, r)
    };
    let (ba, bb) = (a.each_ref().map(cr), b.each_ref().map(cr));
    let ca = ba.map(|(c, _)| c);
    let cb = bb.map(|(c, _)| c);
    let sep = |d: &[f64; 3]| separated_along(d, &ba, &bb);
    let mean = |c: &[[f64; 3]; 3], k: usize| (c[0][k] + c[1][k] + c[2][k]) / 3.0;
    if sep(&[0, 1, 2].map(|k| mean(&cb, k) - mean(&ca, k))) {
        return true;
    }
    let cross = |u: [f64; 3], w: [f64; 3]| {
        [
            u[1] * w[2] - u[2] * w[1],
            u[2] * w[0] - u[0] * w[2],
            u[0] * w[1] - u[1] * w[0],
        ]
    };
    let edge = |c: &[[f64; 3]; 3], i: usize| [0, 1, 2].map(|k| c[(i + 1) % 3][k] - c[i][k]);
    for c in [&ca, &cb] {
        let n = cross(edge(c, 0), edge(c, 1));
        if sep(&n) || (0..3).any(|i| sep(&cross(n, edge(c, i)))) {
            return true;
        }
    }
    false
}

/// A vertex box as centre and radius.
type CentreRadius = ([f64; 3], [f64; 3]);

/// Whether the projections of `a`'s boxes onto `d` lie strictly on one side of `b`'s.
/// Certified: a box projects into `c.d +- r.|d|`, each bounded with its rounding error.
fn separated_along(d: &[f64; 3], a: &[CentreRadius; 3], b: &[CentreRadius; 3]) -> bool {
    if !d.iter().all(|x| x.is_finite()) {
        return false;
    }
    let interval = |(c, r): &CentreRadius| {
        let (x, y, z) = (c[0] * d[0], c[1] * d[1], c[2] * d[2]);
        let s = r[0] * d[0].abs() + r[1] * d[1].abs() + r[2] * d[2].abs();
        // Three products and two sums each side: within 3 u of the magnitudes; 16 u taken.
        let e = 8.0 * f64::EPSILON * (x.abs() + y.abs() + z.abs() + s);
        let m = x + y + z;
        (m - s - e, m + s + e, e)
    };
    let (mut lo_a, mut hi_a, mut lo_b, mut hi_b) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    let mut scale = 0.0f64;
    for v in a {
        let (l, h, e) = interval(v);
        (lo_a, hi_a, scale) = (lo_a.min(l), hi_a.max(h), scale.max(e));
    }
    for v in b {
        let (l, h, e) = interval(v);
        (lo_b, hi_b, scale) = (lo_b.min(l), hi_b.max(h), scale.max(e));
    }
    scale > 1e-280
        && [lo_a, hi_a, lo_b, hi_b].iter().all(|x| x.is_finite())
        && (hi_a < lo_b || hi_b < lo_a)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cluster order's radix sort equals sorting by (key, index).
    #[test]
    fn radix_order_is_a_stable_sort_by_key() {
        let mut rng = crate::test_rng::XorShift(0x2545_f491_4f6c_dd1d);
        for (n, mask) in [
            (0usize, 0u64),
            (1, 7),
            (1000, 0xff),
            (5000, (3 << 32) | 0xffff_ffff),
        ] {
            let keys: Vec<u64> = (0..n).map(|_| rng.next_u64() & mask).collect();
            let mut want: Vec<(u64, u32)> = keys.iter().zip(0u32..).map(|(&k, i)| (k, i)).collect();
            want.sort_unstable();
            let want: Vec<u32> = want.into_iter().map(|(_, i)| i).collect();
            assert_eq!(radix_order(&keys), want, "n {n}");
        }
    }

    /// The eight-lane shared-vertex mask agrees with comparing the corners one by one, padding
    /// lanes included (they share nothing).
    #[test]
    fn sharing_mask_matches_the_corners() {
        let tris: Vec<[u32; 3]> = (0..7u32).map(|k| [k, k + 1, 2 * k + 9]).collect();
        let lanes = ClusterTris::new(&tris);
        for t in [
            [0, 1, 2],
            [3, 30, 40],
            [9, 100, 101],
            [50, 60, 70],
            [6, 7, 21],
        ] {
            let want = tris
                .iter()
                .enumerate()
                .filter(|(_, u)| t.iter().any(|x| u.contains(x)))
                .fold(0u32, |m, (k, _)| m | 1 << k);
            assert_eq!(lanes.sharing(&t), want, "{t:?}");
        }
    }
}
