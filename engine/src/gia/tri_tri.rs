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
use robust::{orient2d, Coord};

/// What the narrow phase needs of one mesh state.
pub(crate) struct NarrowContext<'a> {
    pub mesh: &'a Mesh,
    pub topo: &'a Topology,
    pub planes: &'a [PlaneFilter],
    /// Vertices whose fan cannot self-intersect (see `flat_fans`).
    pub flat: &'a [bool],
    /// For a mesh cut open into sheets (see [`crate::mesh::sheets`]), the input vertex of each
    /// vertex; empty otherwise. Copies of one input vertex are one vertex here: they are the same
    /// point, so they share one perturbation, and triangles that share an input vertex or edge
    /// across a seam are neighbours, not a crossing.
    pub weld: &'a [u32],
}

/// Planes of all triangles, for the fast certified side tests.
pub(crate) fn triangle_planes(mesh: &Mesh, out: &mut Vec<PlaneFilter>) {
    out.clear();
    out.par_extend((0..mesh.triangle_count()).into_par_iter().map(|t| {
        let [a, b, c] = mesh.triangle_points(t);
        PlaneFilter::new(a, b, c)
    }));
}

/// Recomputes the plane filters of the triangles flagged in `moved` (one flag a triangle); the
/// others keep last frame's, which are still exact for their unmoved vertices.
pub(crate) fn update_triangle_planes(mesh: &Mesh, moved: &[bool], out: &mut [PlaneFilter]) {
    out.par_iter_mut()
        .zip(moved.par_iter())
        .enumerate()
        .with_min_len(1024)
        .filter(|(_, (_, &m))| m)
        .for_each(|(t, (plane, _))| {
            let [a, b, c] = mesh.triangle_points(t);
            *plane = PlaneFilter::new(a, b, c);
        });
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
            id: self.welded(v),
        }
    }

    /// The input vertex of vertex `v` (itself unless the mesh is cut into sheets).
    #[inline]
    fn welded(&self, v: u32) -> u32 {
        self.weld.get(v as usize).copied().unwrap_or(v)
    }

    /// The plane filter of triangle `t`: precomputed, or made on the spot when the context has
    /// none (single-pair tests).
    #[inline]
    fn plane(&self, t: u32) -> PlaneFilter {
        match self.planes.get(t as usize) {
            Some(p) => *p,
            None => {
                let [a, b, c] = self.mesh.triangle_points(t as usize);
                PlaneFilter::new(a, b, c)
            }
        }
    }

    /// Side of vertex `v` relative to triangle `t` (+1 front, -1 back), exact and perturbed.
    #[inline]
    fn side(&self, t: u32, v: u32) -> i8 {
        let fast = self.plane(t).side_fast(self.mesh.positions[v as usize]);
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
        let (wa, wb) = (ta.map(|v| self.welded(v)), tb.map(|v| self.welded(v)));
        let mut shared = [(0usize, 0usize); 3];
        let mut nshared = 0;
        for (i, va) in wa.iter().enumerate() {
            for (j, vb) in wb.iter().enumerate() {
                if va == vb {
                    shared[nshared] = (i, j);
                    nshared += 1;
                }
            }
        }
        let ends = match nshared {
            0 => self.disjoint_pair(a, b, ta, tb)?,
            1 => {
                let (i, j) = shared[0];
                // A flat fan covers only the triangles of one sheet at the vertex.
                if ta[i] == tb[j] && self.flat.get(ta[i] as usize).copied().unwrap_or(false) {
                    return None;
                }
                self.vertex_pair(a, b, ta, tb, i, j)?
            }
            _ => return None,
        };
        let tris = if a < b { [a, b] } else { [b, a] };
        Some(Segment {
            tris,
            ends,
            points: [self.point(ends[0]), self.point(ends[1])],
        })
    }

    /// Two triangles without a shared vertex.
    fn disjoint_pair(&self, a: u32, b: u32, ta: [u32; 3], tb: [u32; 3]) -> Option<[Feature; 2]> {
        let pos = &self.mesh.positions;
        if separated_along_centroids(&ta.map(|v| pos[v as usize]), &tb.map(|v| pos[v as usize])) {
            return None;
        }
        let pa = self.plane(b);
        let fa = ta.map(|v| pa.side_fast(self.mesh.positions[v as usize]));
        if fa[0] != 0 && fa[0] == fa[1] && fa[1] == fa[2] {
            return None;
        }
        let pb = self.plane(a);
        let fb = tb.map(|v| pb.side_fast(self.mesh.positions[v as usize]));
        if fb[0] != 0 && fb[0] == fb[1] && fb[1] == fb[2] {
            return None;
        }
        if self.separated_in_projection(&ta, &tb) {
            // Closed triangles that do not touch cannot cross, whatever the perturbation.
            return None;
        }
        let sa = [0, 1, 2].map(|k| {
            if fa[k] != 0 {
                fa[k]
            } else {
                self.side(b, ta[k])
            }
        });
        if sa[0] == sa[1] && sa[1] == sa[2] {
            return None;
        }
        let sb = [0, 1, 2].map(|k| {
            if fb[k] != 0 {
                fb[k]
            } else {
                self.side(a, tb[k])
            }
        });
        if sb[0] == sb[1] && sb[1] == sb[2] {
            return None;
        }
        let mut found = [None; 2];
        let mut n = 0;
        for k in 0..3 {
            for (t, s, f) in [(a, sa, b), (b, sb, a)] {
                if let Some(x) = self.edge_crossing(t, k, s, f) {
                    if n < 2 {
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
        Some([found[0]?, found[1]?])
    }

    /// Two triangles sharing exactly the vertex at corner `i` of `a` and corner `j` of `b`.
    fn vertex_pair(
        &self,
        a: u32,
        b: u32,
        ta: [u32; 3],
        tb: [u32; 3],
        i: usize,
        j: usize,
    ) -> Option<[Feature; 2]> {
        // Two sheets meeting at a seam vertex have each their copy: the lower triangle's names it.
        let v = if a < b { ta[i] } else { tb[j] };
        // The edge opposite corner i is edge (i + 1) % 3, joining corners i + 1 and i + 2.
        let (ka, kb) = ((i + 1) % 3, (j + 1) % 3);
        let hit = self
            .opposite_edge_crossing(a, ta, i, ka, b, tb)
            .or_else(|| self.opposite_edge_crossing(b, tb, j, kb, a, ta))?;
        Some([Feature::Vertex(v), hit])
    }

    /// Whether edge `k` of triangle `t` (opposite its shared corner `skip`) crosses face `f`.
    fn opposite_edge_crossing(
        &self,
        t: u32,
        tt: [u32; 3],
        skip: usize,
        k: usize,
        f: u32,
        tf: [u32; 3],
    ) -> Option<Feature> {
        let (p, q) = (tt[k], tt[(k + 1) % 3]);
        let plane = self.plane(f);
        let (fp, fq) = (
            plane.side_fast(self.mesh.positions[p as usize]),
            plane.side_fast(self.mesh.positions[q as usize]),
        );
        if fp != 0 && fp == fq {
            return None;
        }
        // The edge can only cross if it touches the (closed) face: boxes first, then a certified
        // separating direction, then an exact projection test; all are cheaper than the
        // orientation tests they save.
        let pos = &self.mesh.positions;
        if !self.boxes_touch(&[p, q], &tf)
            || separated_along_centroids(
                &[pos[p as usize], pos[q as usize]],
                &tf.map(|v| pos[v as usize]),
            )
            || self.segment_separated_in_projection(p, q, &tf)
        {
            return None;
        }
        let mut sides = [0i8; 3];
        sides[k] = if fp != 0 { fp } else { self.side(f, p) };
        sides[(k + 1) % 3] = if fq != 0 { fq } else { self.side(f, q) };
        debug_assert!(skip != k && skip != (k + 1) % 3);
        self.edge_crossing(t, k, sides, f)
    }

    /// The coordinate plane that sees triangle `t` least edge-on (for exact projection tests;
    /// any choice is correct, this one is the most likely to separate).
    fn projection_axes(&self, t: &[u32; 3]) -> (usize, usize) {
        let p = t.map(|v| self.mesh.positions[v as usize]);
        let u = [p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]];
        let w = [p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]];
        let n = [
            (u[1] * w[2] - u[2] * w[1]).abs(),
            (u[2] * w[0] - u[0] * w[2]).abs(),
            (u[0] * w[1] - u[1] * w[0]).abs(),
        ];
        if n[2] >= n[0] && n[2] >= n[1] {
            (0, 1)
        } else if n[1] >= n[0] {
            (2, 0)
        } else {
            (1, 2)
        }
    }

    /// Exactly: are the projections of the closed triangles disjoint? (Then they do not touch
    /// in space, so no perturbation makes them cross.)
    fn separated_in_projection(&self, ta: &[u32; 3], tb: &[u32; 3]) -> bool {
        let axes = self.projection_axes(tb);
        let pa = ta.map(|v| self.project(v, axes));
        let pb = tb.map(|v| self.project(v, axes));
        separated_2d(&pa, &pb)
    }

    /// Exactly: is the projection of closed segment `p q` disjoint from that of triangle `t`?
    fn segment_separated_in_projection(&self, p: u32, q: u32, t: &[u32; 3]) -> bool {
        let axes = self.projection_axes(t);
        let s = [self.project(p, axes), self.project(q, axes)];
        let tt = t.map(|v| self.project(v, axes));
        separated_2d(&s, &tt)
    }

    /// Exactly: do the boxes of two vertex sets touch?
    #[inline]
    fn boxes_touch(&self, a: &[u32], b: &[u32]) -> bool {
        let pos = &self.mesh.positions;
        (0..3).all(|k| {
            let (mut alo, mut ahi) = (f64::INFINITY, f64::NEG_INFINITY);
            for &v in a {
                alo = alo.min(pos[v as usize][k]);
                ahi = ahi.max(pos[v as usize][k]);
            }
            let (mut blo, mut bhi) = (f64::INFINITY, f64::NEG_INFINITY);
            for &v in b {
                blo = blo.min(pos[v as usize][k]);
                bhi = bhi.max(pos[v as usize][k]);
            }
            alo <= bhi && blo <= ahi
        })
    }

    #[inline]
    fn project(&self, v: u32, (i, j): (usize, usize)) -> Coord<f64> {
        let p = self.mesh.positions[v as usize];
        Coord { x: p[i], y: p[j] }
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
                let plane = self.plane(face);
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

/// Separating-axis test for two closed convex polygons given by their vertices (a segment is a
/// two-vertex polygon), exact: true when some edge line has one polygon on its closed side and the
/// other strictly beyond. Degenerate projections never count as separated by their own edges.
fn separated_2d(a: &[Coord<f64>], b: &[Coord<f64>]) -> bool {
    fn by_edges_of(a: &[Coord<f64>], b: &[Coord<f64>]) -> bool {
        let n = a.len();
        for k in 0..n {
            let (p, q) = (a[k], a[(k + 1) % n]);
            // Side of the rest of `a` (all must agree, zero allowed) and of all of `b` (strict).
            let mut own = 0.0f64;
            for (m, &r) in a.iter().enumerate() {
                if m != k && m != (k + 1) % n {
                    own = orient2d(p, q, r);
                }
            }
            let mut sides = b.iter().map(|&r| orient2d(p, q, r));
            if n == 2 {
                // A segment: separated if all of b is strictly on one side of its line.
                let first = sides.next().unwrap_or(0.0);
                if first != 0.0 && sides.all(|x| x * first > 0.0) {
                    return true;
                }
                continue;
            }
            if own != 0.0 && sides.all(|x| x * own < 0.0) {
                return true;
            }
        }
        false
    }
    by_edges_of(a, b) || by_edges_of(b, a)
}

/// Certified in floating point: do the closed convex hulls of `a` and `b` project to disjoint
/// intervals on the direction between their centroids? Any direction gives a valid test; the
/// dot products carry the standard error bound (`|fl(d.p) - d.p| <= 3u sum |d_i p_i|`, taken
/// four times over here to cover the roundings of the bound itself), so `true` is exact. Tiny
/// magnitudes (where underflow would void the bound) give `false`.
#[inline]
fn separated_along_centroids<const A: usize, const B: usize>(
    a: &[[f64; 3]; A],
    b: &[[f64; 3]; B],
) -> bool {
    const ERR: f64 = 6.0 * f64::EPSILON; // 12 u
    let (ka, kb) = (1.0 / A as f64, 1.0 / B as f64);
    let mut d = [0.0f64; 3];
    for i in 0..3 {
        let sa: f64 = a.iter().map(|p| p[i]).sum();
        let sb: f64 = b.iter().map(|p| p[i]).sum();
        d[i] = sb * kb - sa * ka;
    }
    let proj = |p: &[f64; 3]| {
        let (x, y, z) = (d[0] * p[0], d[1] * p[1], d[2] * p[2]);
        (x + y + z, (x.abs() + y.abs() + z.abs()) * ERR)
    };
    let mut hi_a = f64::NEG_INFINITY;
    let mut lo_b = f64::INFINITY;
    let mut scale = 0.0f64;
    for p in a {
        let (v, e) = proj(p);
        hi_a = hi_a.max(v + e);
        scale = scale.max(e);
    }
    for p in b {
        let (v, e) = proj(p);
        lo_b = lo_b.min(v - e);
        scale = scale.max(e);
    }
    scale > 1e-280 && hi_a < lo_b
}
