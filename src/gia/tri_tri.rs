//! Exact triangle/triangle intersection with end points labelled by feature.
//!
//! Under the symbolic perturbation of [`super::predicates`] every configuration is in general
//! position, which leaves three cases by the number of shared vertices:
//! - **none**: the triangles meet in a segment or not at all. Each end of the segment is a mesh
//!   edge of one triangle passing through the interior of the other ([`Feature::EdgeFace`]);
//!   there are exactly two such crossings or none.
//! - **one shared vertex `v`**: the planes meet in a line through `v`; the triangles overlap on it
//!   in a segment from `v` (a loop vertex, [`Feature::Vertex`]) to the point where the edge
//!   opposite `v` in one triangle passes through the other, or only in `v` itself (no segment).
//!   At most one of the two opposite edges can cross.
//! - **a shared edge** (or all three vertices): two triangles that share an edge and are otherwise
//!   in general position meet only along that edge; that is not a crossing, so the pair is skipped
//!   (the broad phase drops it). A sheet folded exactly flat onto itself along an edge is, after
//!   perturbation, a fold that does not cross.
//!
//! Coplanar pairs are not special: their orientations are exactly zero and the perturbation
//! decides, consistently with every other test, so coplanar neighbours that do not overlap never
//! intersect and overlapping coplanar layers cross along consistent curves.

use super::predicates::{orient3d_sos, side_sos, PlaneFilter, Vertex};
use super::{Feature, Segment};
use crate::mesh::{Mesh, Topology};
use rayon::prelude::*;

/// What the narrow phase needs of one mesh state.
pub(crate) struct NarrowContext<'a> {
    pub mesh: &'a Mesh,
    pub topo: &'a Topology,
    pub planes: &'a [PlaneFilter],
}

/// Planes of all triangles, for the fast certified side tests.
pub(crate) fn triangle_planes(mesh: &Mesh, out: &mut Vec<PlaneFilter>) {
    out.clear();
    out.par_extend((0..mesh.triangle_count()).into_par_iter().map(|t| {
        let [a, b, c] = mesh.triangle_points(t);
        PlaneFilter::new(a, b, c)
    }));
}

/// Intersects every candidate pair; the result is in candidate order.
pub(crate) fn intersect_pairs(ctx: &NarrowContext<'_>, pairs: &[[u32; 2]], out: &mut Vec<Segment>) {
    out.clear();
    out.par_extend(
        pairs
            .par_iter()
            .with_min_len(256)
            .filter_map(|&[a, b]| ctx.intersect(a, b)),
    );
}

impl NarrowContext<'_> {
    #[inline]
    fn vertex(&self, v: u32) -> Vertex {
        Vertex {
            p: self.mesh.positions[v as usize],
            id: v,
        }
    }

    /// Side of vertex `v` relative to triangle `t` (+1 front, -1 back), exact and perturbed.
    #[inline]
    fn side(&self, t: u32, v: u32) -> i8 {
        let fast = self.planes[t as usize].side_fast(self.mesh.positions[v as usize]);
        if fast != 0 {
            return fast;
        }
        let [a, b, c] = self.mesh.triangles[t as usize];
        side_sos(
            self.vertex(a),
            self.vertex(b),
            self.vertex(c),
            self.vertex(v),
        )
    }

    /// Whether the line through `p, q` (whose ends lie on opposite sides of `t`) passes through
    /// the interior of `t`: the three edges of `t` wind the same way around the line.
    #[inline]
    fn line_through(&self, p: u32, q: u32, t: u32) -> bool {
        let [a, b, c] = self.mesh.triangles[t as usize];
        let (p, q) = (self.vertex(p), self.vertex(q));
        let s1 = orient3d_sos(p, q, self.vertex(a), self.vertex(b));
        let s2 = orient3d_sos(p, q, self.vertex(b), self.vertex(c));
        if s1 != s2 {
            return false;
        }
        orient3d_sos(p, q, self.vertex(c), self.vertex(a)) == s1
    }

    /// Where mesh edge `k` of triangle `t` (corners `k`, `k+1`) meets face `f`, if it crosses.
    #[inline]
    fn edge_crossing(&self, t: u32, k: usize, sides: [i8; 3], f: u32) -> Option<Feature> {
        let k1 = (k + 1) % 3;
        if sides[k] == sides[k1] {
            return None;
        }
        let tri = self.mesh.triangles[t as usize];
        self.line_through(tri[k], tri[k1], f)
            .then(|| Feature::EdgeFace {
                edge: self.topo.tri_edges[t as usize][k],
                face: f,
            })
    }

    /// The exact intersection segment of triangles `a` and `b`, if any.
    pub(crate) fn intersect(&self, a: u32, b: u32) -> Option<Segment> {
        let ta = self.mesh.triangles[a as usize];
        let tb = self.mesh.triangles[b as usize];
        let shared: Vec<(usize, usize)> = (0..3)
            .flat_map(|i| (0..3).map(move |j| (i, j)))
            .filter(|&(i, j)| ta[i] == tb[j])
            .collect();
        let ends = match shared.as_slice() {
            [] => {
                let sa = [
                    self.side(b, ta[0]),
                    self.side(b, ta[1]),
                    self.side(b, ta[2]),
                ];
                if sa[0] == sa[1] && sa[1] == sa[2] {
                    return None;
                }
                let sb = [
                    self.side(a, tb[0]),
                    self.side(a, tb[1]),
                    self.side(a, tb[2]),
                ];
                if sb[0] == sb[1] && sb[1] == sb[2] {
                    return None;
                }
                let mut found = [None; 4];
                let mut n = 0;
                for k in 0..3 {
                    for (t, s, f) in [(a, sa, b), (b, sb, a)] {
                        if let Some(x) = self.edge_crossing(t, k, s, f) {
                            if n < 4 {
                                found[n] = Some(x);
                            }
                            n += 1;
                        }
                    }
                }
                debug_assert!(
                    n == 0 || n == 2,
                    "inconsistent crossing count {n} for {a},{b}"
                );
                if n != 2 {
                    return None;
                }
                [found[0]?, found[1]?]
            }
            [(i, j)] => {
                let v = ta[*i];
                // Edge opposite corner i of a is edge (i + 1) % 3; its corners are i+1, i+2.
                let (ka, kb) = ((i + 1) % 3, (j + 1) % 3);
                let sa = [
                    self.side_or_zero(b, ta, *i, 0),
                    self.side_or_zero(b, ta, *i, 1),
                    self.side_or_zero(b, ta, *i, 2),
                ];
                let sb = [
                    self.side_or_zero(a, tb, *j, 0),
                    self.side_or_zero(a, tb, *j, 1),
                    self.side_or_zero(a, tb, *j, 2),
                ];
                let hit = self
                    .edge_crossing(a, ka, sa, b)
                    .or_else(|| self.edge_crossing(b, kb, sb, a))?;
                [Feature::Vertex(v), hit]
            }
            _ => return None,
        };
        let (tris, ends) = if a < b {
            ([a, b], ends)
        } else {
            ([b, a], ends)
        };
        Some(Segment {
            tris,
            ends,
            points: [self.point(ends[0]), self.point(ends[1])],
        })
    }

    /// Side of corner `k` of `tri` relative to `t`, except the shared corner `skip` (0 there).
    #[inline]
    fn side_or_zero(&self, t: u32, tri: [u32; 3], skip: usize, k: usize) -> i8 {
        if k == skip {
            0
        } else {
            self.side(t, tri[k])
        }
    }

    /// World position of an end point (floating point, for output only).
    pub(crate) fn point(&self, f: Feature) -> [f64; 3] {
        match f {
            Feature::Vertex(v) => self.mesh.positions[v as usize],
            Feature::EdgeFace { edge, face } => {
                let [p, q] = self.topo.edges[edge as usize];
                let (p, q) = (
                    self.mesh.positions[p as usize],
                    self.mesh.positions[q as usize],
                );
                let plane = &self.planes[face as usize];
                let (dp, dq) = (plane.value(p), plane.value(q));
                let mut t = dp / (dp - dq);
                if !t.is_finite() {
                    t = 0.5;
                }
                let t = t.clamp(0.0, 1.0);
                [
                    p[0] + t * (q[0] - p[0]),
                    p[1] + t * (q[1] - p[1]),
                    p[2] + t * (q[2] - p[2]),
                ]
            }
        }
    }
}
