//! Keeping the layers apart for a simulator without cloth-cloth collision
//! ([`super::SelfContact::Daemon`]): every vertex about to come closer than the gap to a
//! triangle of the cloth it is not part of gets a pull that keeps it on its side.
//!
//! - **The gap** is the simulator's thickness, or [`super::ResponseSettings::settle_gap`] mean
//!   edge lengths when it declared none.
//! - **Prediction.** Between consecutive frames each vertex's motion of the last step is known;
//!   the next positions are predicted as the current ones plus that motion (the cloth's own
//!   forces for one step are not known here). A vertex `p` over the interior of triangle `t`
//!   (its projection inside `t`, on the side `s` it is on now) whose predicted signed distance
//!   `s (p' - q') . n` falls below the gap gets a pull of `gap - s (p' - q') . n` along `s n`,
//!   solved with the other pulls (inverse masses, the step bound, momentum conserved; see
//!   [`super::correct`]). Without a known motion the current positions are the prediction.
//! - **Edges.** Two edges sharing no vertex whose closest points lie inside both are treated
//!   alike: predicted closer than the gap along the line between those points, they are pulled
//!   apart along it. This keeps a fold from closing through itself, where no vertex is over the
//!   other side's triangles.
//! - **One pull a vertex, one an edge**: the triangle (edge) it would come closest to (several
//!   would push it as many times).
//! - **Flags.** A pair with a flagged vertex (inside a path, in its band, settling, pushed) is
//!   left alone: there the cloth is on the wrong side, or about to cross back.
//! - **Search.** Vertices go into a grid of mean-edge-length cells by the box of their current
//!   and predicted positions; a triangle's box (current and predicted, grown by the gap) looks
//!   up its cells. A vertex or triangle moving more than [`MAX_CELLS`] cells in a step is too
//!   fast for any correction within the step bound and is not looked up (counted in
//!   [`Keeper::too_fast`]).

use super::correct::{Corners, Pull};
use super::geom;
use crate::mesh::{Mesh, Topology};
use crate::vec3::Vec3;
use rustc_hash::FxHashMap;

/// The largest number of grid cells one box may cover.
pub(crate) const MAX_CELLS: i64 = 64;

/// The keeper's state between frames: the last positions (for the motion of a step) and the
/// search grid.
#[derive(Default)]
pub(crate) struct Keeper {
    prev: Vec<[f64; 3]>,
    prev_known: bool,
    predicted: Vec<[f64; 3]>,
    grid: FxHashMap<(i64, i64, i64), Vec<u32>>,
    /// Per vertex: (need, triangle, barycentric weights, unit normal towards the vertex).
    best: FxHashMap<u32, (f64, u32, [f64; 3], [f64; 3])>,
    /// Per edge: (need, other edge, its parameter, the other's, unit direction).
    edge_best: FxHashMap<u32, (f64, u32, f64, f64, [f64; 3])>,
    /// Boxes not looked up last frame because they moved too far in a step.
    pub(crate) too_fast: u32,
}

/// A path id for the keeper's pulls (no path: not scaled by a path's gain).
pub(crate) const KEEP_PATH: u32 = u32::MAX - 1;

impl Keeper {
    /// Forgets the last positions: the next frame is not one step after them.
    pub(crate) fn forget_motion(&mut self) {
        self.prev_known = false;
    }

    /// Appends to `pulls` one pull for every vertex about to come closer than the gap to a
    /// triangle, skipping pairs with a flagged vertex (`flagged(v)`). Returns the vertices
    /// pulled.
    pub(crate) fn pulls(
        &mut self,
        mesh: &Mesh,
        topo: &Topology,
        thickness: f64,
        default_gap: f64,
        flagged: impl Fn(u32) -> bool,
        pulls: &mut Vec<Pull>,
    ) -> u32 {
        let nv = mesh.vertex_count();
        let x = &mesh.positions;
        let h = mean_edge(mesh, topo);
        self.too_fast = 0;
        self.best.clear();
        let known = self.prev_known && self.prev.len() == nv;
        self.predicted.clear();
        if known {
            self.predicted.extend(
                x.iter()
                    .zip(&self.prev)
                    .map(|(p, q)| [2.0 * p[0] - q[0], 2.0 * p[1] - q[1], 2.0 * p[2] - q[2]]),
            );
        } else {
            self.predicted.extend_from_slice(x);
        }
        self.prev.clear();
        self.prev.extend_from_slice(x);
        self.prev_known = true;
        let gap = if thickness > 0.0 {
            thickness
        } else {
            default_gap * h
        };
        if !(h > 0.0 && h.is_finite() && gap > 0.0 && gap.is_finite()) {
            return 0;
        }
        let all_finite = self
            .predicted
            .iter()
            .all(|p| p.iter().all(|c| c.is_finite()));
        if !all_finite {
            return 0;
        }
        let cell = h.max(gap);
        for g in self.grid.values_mut() {
            g.clear();
        }
        for v in 0..nv as u32 {
            if flagged(v) {
                continue;
            }
            let (lo, hi) = bounds(&[x[v as usize], self.predicted[v as usize]], 0.0);
            match cells(lo, hi, cell) {
                Some((a, b)) => {
                    for key in cell_range(a, b) {
                        self.grid.entry(key).or_default().push(v);
                    }
                }
                None => self.too_fast += 1,
            }
        }
        self.grid.retain(|_, g| !g.is_empty());
        for (t, tri) in mesh.triangles.iter().enumerate() {
            if tri.iter().any(|&v| flagged(v)) {
                continue;
            }
            let [a, b, c] = tri.map(|v| x[v as usize]);
            let [pa, pb, pc] = tri.map(|v| self.predicted[v as usize]);
            let n = Vec3::unit_normal(Vec3(a), Vec3(b), Vec3(c)).0;
            if n == [0.0; 3] {
                continue;
            }
            let pn = Vec3::unit_normal(Vec3(pa), Vec3(pb), Vec3(pc)).0;
            let (lo, hi) = bounds(&[a, b, c, pa, pb, pc], gap);
            let Some((ca, cb)) = cells(lo, hi, cell) else {
                self.too_fast += 1;
                continue;
            };
            for key in cell_range(ca, cb) {
                let Some(vs) = self.grid.get(&key) else {
                    continue;
                };
                for &v in vs {
                    if tri.contains(&v) {
                        continue;
                    }
                    let p = x[v as usize];
                    if !overlaps(p, self.predicted[v as usize], lo, hi) {
                        continue;
                    }
                    // Over the triangle now, or over it at the predicted positions.
                    let Some(bary) = interior(a, b, c, n, p)
                        .or_else(|| interior(pa, pb, pc, pn, self.predicted[v as usize]))
                    else {
                        continue;
                    };
                    let d = (Vec3(p) - Vec3(a)).dot(Vec3(n));
                    if d == 0.0 {
                        continue;
                    }
                    let s = d.signum();
                    let q = geom::blend3(&[pa, pb, pc], bary);
                    let dp = s * (Vec3(self.predicted[v as usize]) - Vec3(q)).dot(Vec3(n));
                    let need = gap - dp;
                    if need <= 0.0 {
                        continue;
                    }
                    let side = n.map(|c| s * c);
                    let e = self.best.entry(v).or_insert((0.0, u32::MAX, bary, side));
                    if need > e.0 {
                        *e = (need, t as u32, bary, side);
                    }
                }
            }
        }
        let mut out: Vec<_> = self.best.iter().map(|(&v, &e)| (v, e)).collect();
        out.sort_unstable_by_key(|&(v, _)| v);
        for &(v, (need, t, bary, side)) in &out {
            pulls.push(Pull {
                a: Corners::vertex(v),
                b: Corners::on_triangle(mesh, t, bary),
                goal: side.map(|c| c * need),
                path: KEEP_PATH,
                predicted: true,
            });
        }
        let mut kept: Vec<u32> = out.iter().map(|&(v, _)| v).collect();
        self.edge_pulls(
            mesh,
            topo,
            Spacing { gap, cell },
            &flagged,
            pulls,
            &mut kept,
        );
        kept.sort_unstable();
        kept.dedup();
        kept.len() as u32
    }

    /// Edge-edge: two edges sharing no vertex whose closest points (inside both) are predicted
    /// to come closer than the gap are pulled apart along the line between those points, one
    /// pull per edge (the pair it would come closest in). This is what keeps a fold from
    /// closing through itself, where no vertex is over the other side's triangles.
    fn edge_pulls(
        &mut self,
        mesh: &Mesh,
        topo: &Topology,
        Spacing { gap, cell }: Spacing,
        flagged: &impl Fn(u32) -> bool,
        pulls: &mut Vec<Pull>,
        kept: &mut Vec<u32>,
    ) {
        let x = &mesh.positions;
        for g in self.grid.values_mut() {
            g.clear();
        }
        let usable = |e: &[u32; 2]| !flagged(e[0]) && !flagged(e[1]);
        for (i, e) in topo.edges.iter().enumerate() {
            if !usable(e) {
                continue;
            }
            let pts = [
                x[e[0] as usize],
                x[e[1] as usize],
                self.predicted[e[0] as usize],
                self.predicted[e[1] as usize],
            ];
            let (lo, hi) = bounds(&pts, 0.0);
            match cells(lo, hi, cell) {
                Some((a, b)) => {
                    for key in cell_range(a, b) {
                        self.grid.entry(key).or_default().push(i as u32);
                    }
                }
                None => self.too_fast += 1,
            }
        }
        self.grid.retain(|_, g| !g.is_empty());
        let best = &mut self.edge_best;
        best.clear();
        for (i, e) in topo.edges.iter().enumerate() {
            if !usable(e) {
                continue;
            }
            let (p1, q1) = (x[e[0] as usize], x[e[1] as usize]);
            let (pp1, pq1) = (self.predicted[e[0] as usize], self.predicted[e[1] as usize]);
            let (lo, hi) = bounds(&[p1, q1, pp1, pq1], gap);
            let Some((a, b)) = cells(lo, hi, cell) else {
                continue;
            };
            for key in cell_range(a, b) {
                let Some(es) = self.grid.get(&key) else {
                    continue;
                };
                for &j in es {
                    if j <= i as u32 {
                        continue;
                    }
                    let f = topo.edges[j as usize];
                    if f.contains(&e[0]) || f.contains(&e[1]) {
                        continue;
                    }
                    let (p2, q2) = (x[f[0] as usize], x[f[1] as usize]);
                    let (pp2, pq2) = (self.predicted[f[0] as usize], self.predicted[f[1] as usize]);
                    if !overlaps(p2, pp2, lo, hi) && !overlaps(q2, pq2, lo, hi) {
                        let (flo, fhi) = bounds(&[p2, q2, pp2, pq2], 0.0);
                        if (0..3).any(|k| fhi[k] < lo[k] || flo[k] > hi[k]) {
                            continue;
                        }
                    }
                    let Some((s, t)) = closest_inner(p1, q1, p2, q2) else {
                        continue;
                    };
                    let c1 = Vec3(p1).lerp(Vec3(q1), s).0;
                    let c2 = Vec3(p2).lerp(Vec3(q2), t).0;
                    let d = (Vec3(c1) - Vec3(c2)).0;
                    let dist = Vec3(d).norm();
                    if dist.is_nan() || dist <= 0.0 {
                        continue;
                    }
                    let u = d.map(|c| c / dist);
                    let pc1 = Vec3(pp1).lerp(Vec3(pq1), s).0;
                    let pc2 = Vec3(self.predicted[f[0] as usize])
                        .lerp(Vec3(self.predicted[f[1] as usize]), t)
                        .0;
                    let dp = (Vec3(pc1) - Vec3(pc2)).dot(Vec3(u));
                    let need = gap - dp;
                    if need <= 0.0 {
                        continue;
                    }
                    let e = best.entry(i as u32).or_insert((0.0, u32::MAX, s, t, u));
                    if need > e.0 {
                        *e = (need, j, s, t, u);
                    }
                }
            }
        }
        let mut out: Vec<_> = best.drain().collect();
        out.sort_unstable_by_key(|&(i, _)| i);
        for (i, (need, j, s, t, u)) in out {
            let (e, f) = (topo.edges[i as usize], topo.edges[j as usize]);
            pulls.push(Pull {
                a: Corners::on_edge(e, s),
                b: Corners::on_edge(f, t),
                goal: u.map(|c| c * need),
                path: KEEP_PATH,
                predicted: true,
            });
            kept.extend_from_slice(&e);
            kept.extend_from_slice(&f);
        }
    }
}

fn mean_edge(mesh: &Mesh, topo: &Topology) -> f64 {
    if topo.edges.is_empty() {
        return 0.0;
    }
    let sum: f64 = topo
        .edges
        .iter()
        .map(|&[a, b]| (Vec3(mesh.positions[a as usize]) - Vec3(mesh.positions[b as usize])).norm())
        .sum();
    sum / topo.edges.len() as f64
}

/// The gap to keep and the grid's cell size, in world units.
#[derive(Clone, Copy, Debug)]
struct Spacing {
    gap: f64,
    cell: f64,
}

fn bounds(points: &[[f64; 3]], grow: f64) -> ([f64; 3], [f64; 3]) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (lo.map(|c| c - grow), hi.map(|c| c + grow))
}

/// The cells a box covers, or `None` when more than [`MAX_CELLS`] (or not finite).
fn cells(lo: [f64; 3], hi: [f64; 3], cell: f64) -> Option<([i64; 3], [i64; 3])> {
    let mut a = [0i64; 3];
    let mut b = [0i64; 3];
    let mut count: i64 = 1;
    for k in 0..3 {
        let (l, h) = ((lo[k] / cell).floor(), (hi[k] / cell).floor());
        // Beyond +-2^52 cells a box is not on any sane grid.
        if !(l.is_finite() && h.is_finite()) || l.abs() > 4.5e15 || h.abs() > 4.5e15 {
            return None;
        }
        a[k] = l as i64;
        b[k] = h as i64;
        count = count.saturating_mul(b[k] - a[k] + 1);
        if count > MAX_CELLS {
            return None;
        }
    }
    Some((a, b))
}

/// Whether the box of points `a` and `b` overlaps the box `lo..hi`.
fn overlaps(a: [f64; 3], b: [f64; 3], lo: [f64; 3], hi: [f64; 3]) -> bool {
    (0..3).all(|k| a[k].max(b[k]) >= lo[k] && a[k].min(b[k]) <= hi[k])
}

/// Every cell of the box from cell `a` to cell `b` (inclusive).
fn cell_range(a: [i64; 3], b: [i64; 3]) -> impl Iterator<Item = (i64, i64, i64)> {
    (a[0]..=b[0])
        .flat_map(move |i| (a[1]..=b[1]).flat_map(move |j| (a[2]..=b[2]).map(move |k| (i, j, k))))
}

/// The barycentric weights of `p`'s projection onto the plane of `a b c` (unit normal `n`),
/// when the projection lies in the closed triangle.
fn interior(a: [f64; 3], b: [f64; 3], c: [f64; 3], n: [f64; 3], p: [f64; 3]) -> Option<[f64; 3]> {
    let area = (Vec3(b) - Vec3(a)).cross(Vec3(c) - Vec3(a)).dot(Vec3(n));
    if area.is_nan() || area <= 0.0 {
        return None;
    }
    let wa = (Vec3(b) - Vec3(p)).cross(Vec3(c) - Vec3(p)).dot(Vec3(n)) / area;
    let wb = (Vec3(c) - Vec3(p)).cross(Vec3(a) - Vec3(p)).dot(Vec3(n)) / area;
    let wc = 1.0 - wa - wb;
    (wa >= 0.0 && wb >= 0.0 && wc >= 0.0).then_some([wa, wb, wc])
}

/// The parameters `(s, t)` of the closest points of segments `p1 q1` and `p2 q2`, when both
/// lie strictly inside their segments (the other cases are a vertex's, with its triangles) and
/// the segments are not parallel.
fn closest_inner(p1: [f64; 3], q1: [f64; 3], p2: [f64; 3], q2: [f64; 3]) -> Option<(f64, f64)> {
    let d1 = (Vec3(q1) - Vec3(p1)).0;
    let d2 = (Vec3(q2) - Vec3(p2)).0;
    let r = (Vec3(p1) - Vec3(p2)).0;
    let (a, e) = (Vec3(d1).dot(Vec3(d1)), Vec3(d2).dot(Vec3(d2)));
    let (b, c, f) = (
        Vec3(d1).dot(Vec3(d2)),
        Vec3(d1).dot(Vec3(r)),
        Vec3(d2).dot(Vec3(r)),
    );
    let denom = a * e - b * b;
    if denom.is_nan() || denom <= 1e-12 * a * e {
        return None;
    }
    let s = (b * f - c * e) / denom;
    let t = (a * f - b * c) / denom;
    (s > 0.0 && s < 1.0 && t > 0.0 && t < 1.0).then_some((s, t))
}

#[cfg(test)]
mod tests {
    use crate::mesh::{Mesh, Topology};
    use crate::response::test_meshes::push_sheet;
    use crate::response::{Masses, Physics, Responder, ResponseSettings, SelfContact};

    /// Sheet A (9 x 9, edge 0.25) at z = 0; sheet B a little above it, offset in x and y by
    /// half a cell so that B's vertices lie over A's triangle interiors.
    fn two_layers(gap: f64) -> Mesh {
        let mut m = Mesh::default();
        push_sheet(&mut m, 9, |_, _| 0.0);
        let nb = m.positions.len();
        push_sheet(&mut m, 9, |_, _| gap);
        for p in &mut m.positions[nb..] {
            p[0] += 0.1;
            p[1] += 0.07;
        }
        m
    }

    fn physics(self_contact: SelfContact) -> Physics {
        Physics {
            masses: Masses::Uniform(1e-3),
            dt: 1e-2,
            thickness: 0.0,
            self_contact,
        }
    }

    /// Runs one responder over the meshes `mesh_of(z)` for each `z` in turn (consecutive
    /// frames, none with a path): the last mesh and the last response.
    fn frames(
        mesh_of: impl Fn(f64) -> Mesh,
        zs: [f64; 2],
        p: &Physics,
    ) -> (Mesh, crate::response::Response) {
        let s = ResponseSettings::default();
        let mut r = Responder::default();
        let mut last = None;
        for z in zs {
            let mesh = mesh_of(z);
            let topo = Topology::build(&mesh).unwrap();
            let a = crate::gia::analyze_with_topology(&mesh, &topo).unwrap();
            assert!(a.paths.is_empty());
            let resp = r.run_with(&mesh, &topo, &a, &s, p).unwrap().clone();
            last = Some((mesh, resp));
        }
        last.unwrap()
    }

    /// Two frames of [`two_layers`]: B at `z0`, then at `z1` (the motion of a step).
    fn run(z0: f64, z1: f64, self_contact: SelfContact) -> (Mesh, crate::response::Response) {
        frames(two_layers, [z0, z1], &physics(self_contact))
    }

    fn dz(r: &crate::response::Response, vs: std::ops::Range<usize>) -> (f64, f64) {
        let d: Vec<f64> = r.displacements[vs].iter().map(|d| d[2] as f64).collect();
        (
            d.iter().cloned().fold(f64::INFINITY, f64::min),
            d.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
        )
    }

    #[test]
    fn a_layer_about_to_pass_through_is_pushed_back_and_momentum_is_kept() {
        // B falls from 0.1 to 0.04 over A (edge 0.25): the next step would take it through.
        let (mesh, r) = run(0.1, 0.04, SelfContact::Daemon);
        let nb = 81;
        assert!(r.coupling.kept_apart > 40, "{:?}", r.coupling);
        let (a_lo, a_hi) = dz(&r, 0..nb);
        assert!(
            a_lo < 0.0 && a_hi <= 0.0,
            "A is pushed down only: {a_lo} {a_hi}"
        );
        // B goes up, A down; with equal masses the moves cancel.
        let sum: f64 = r.displacements.iter().map(|d| d[2] as f64).sum();
        let gross: f64 = r.displacements.iter().map(|d| (d[2] as f64).abs()).sum();
        assert!(gross > 0.0 && sum.abs() <= 1e-5 * gross, "{sum} of {gross}");
        // Enough to stop the approach: B's vertices over A's interior gain at least the 0.06
        // a step would have taken them down, less A's share, up to the step bound.
        let inner: Vec<f64> = (nb..2 * nb)
            .filter(|&v| mesh.positions[v][0] < 1.9 && mesh.positions[v][1] < 1.9)
            .map(|v| r.displacements[v][2] as f64)
            .collect();
        assert!(inner.iter().all(|&d| d > 0.0), "{inner:?}");
        // (The step bound, with the longest edge, a diagonal, as the local edge length.)
        let bound = ResponseSettings::default().step_limit(1e-2) * 0.25 * 2f64.sqrt() * 1.0001;
        assert!(r.displacements.iter().all(|d| (d[2] as f64).abs() <= bound));
    }

    #[test]
    fn layers_apart_or_separating_are_left_alone() {
        // Far apart and at rest.
        let (_, r) = run(0.5, 0.5, SelfContact::Daemon);
        assert_eq!(r.coupling.kept_apart, 0);
        assert!(r.displacements.iter().all(|d| *d == [0.0; 3]));
        // Close, but moving apart faster than the gap.
        let (_, r) = run(0.01, 0.1, SelfContact::Daemon);
        assert_eq!(r.coupling.kept_apart, 0);
    }

    #[test]
    fn a_simulator_with_its_own_self_collision_gets_no_push() {
        let (_, r) = run(0.1, 0.04, SelfContact::Simulator);
        assert_eq!(r.coupling.kept_apart, 0);
        assert!(r.displacements.iter().all(|d| *d == [0.0; 3]));
    }

    #[test]
    fn a_pinned_layer_stays_and_the_other_takes_the_whole_push() {
        let mut masses = vec![1e-3; 162];
        masses[..81].iter_mut().for_each(|m| *m = 0.0);
        let p = Physics {
            masses: Masses::PerVertex(masses),
            ..physics(SelfContact::Daemon)
        };
        let (_, r) = frames(two_layers, [0.1, 0.04], &p);
        assert!(r.displacements[..81].iter().all(|d| *d == [0.0; 3]));
        assert!(r.displacements[81..].iter().any(|d| d[2] > 0.0));
    }

    /// Two strips crossing like an X, one falling onto the other: no vertex is over the other
    /// strip, only their edges would pass through each other.
    #[test]
    fn crossing_edges_are_kept_apart() {
        let strips = |z: f64| {
            let mut m = Mesh::default();
            push_sheet(&mut m, 2, |_, _| 0.0);
            push_sheet(&mut m, 2, |_, _| z);
            for p in &mut m.positions[..4] {
                *p = [p[0] / 2.0, 0.4 + 0.1 * p[1], p[2]];
            }
            for p in &mut m.positions[4..] {
                *p = [0.4 + 0.1 * p[0], p[1] / 2.0, p[2]];
            }
            m
        };
        let (_, r) = frames(strips, [0.1, 0.04], &physics(SelfContact::Daemon));
        assert!(r.coupling.kept_apart >= 4, "{:?}", r.coupling);
        let (a_lo, a_hi) = dz(&r, 0..4);
        let (b_lo, b_hi) = dz(&r, 4..8);
        assert!(a_lo < 0.0 && a_hi <= 0.0, "A down: {a_lo} {a_hi}");
        assert!(b_lo >= 0.0 && b_hi > 0.0, "B up: {b_lo} {b_hi}");
        let sum: f64 = r.displacements.iter().map(|d| d[2] as f64).sum();
        assert!(sum.abs() <= 1e-5 * (b_hi - a_lo), "momentum: {sum}");
    }
}
