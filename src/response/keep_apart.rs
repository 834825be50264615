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
//! - **One pull a vertex**: the triangle it would come closest to (several would push it as
//!   many times).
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
                    for i in a[0]..=b[0] {
                        for j in a[1]..=b[1] {
                            for k in a[2]..=b[2] {
                                self.grid.entry((i, j, k)).or_default().push(v);
                            }
                        }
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
            let n = normal(a, b, c);
            if n == [0.0; 3] {
                continue;
            }
            let (lo, hi) = bounds(&[a, b, c, pa, pb, pc], gap);
            let Some((ca, cb)) = cells(lo, hi, cell) else {
                self.too_fast += 1;
                continue;
            };
            for i in ca[0]..=cb[0] {
                for j in ca[1]..=cb[1] {
                    for k in ca[2]..=cb[2] {
                        let Some(vs) = self.grid.get(&(i, j, k)) else {
                            continue;
                        };
                        for &v in vs {
                            if tri.contains(&v) {
                                continue;
                            }
                            let p = x[v as usize];
                            // Over the triangle now, or over it at the predicted positions.
                            let Some(bary) = interior(a, b, c, n, p).or_else(|| {
                                let pn = normal(pa, pb, pc);
                                interior(pa, pb, pc, pn, self.predicted[v as usize])
                            }) else {
                                continue;
                            };
                            let d = geom::dot3(geom::sub3(p, a), n);
                            if d == 0.0 {
                                continue;
                            }
                            let s = d.signum();
                            let q = geom::blend3(&[pa, pb, pc], bary);
                            let dp = s * geom::dot3(geom::sub3(self.predicted[v as usize], q), n);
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
        out.len() as u32
    }
}

fn mean_edge(mesh: &Mesh, topo: &Topology) -> f64 {
    if topo.edges.is_empty() {
        return 0.0;
    }
    let sum: f64 = topo
        .edges
        .iter()
        .map(|&[a, b]| {
            geom::norm3(geom::sub3(
                mesh.positions[a as usize],
                mesh.positions[b as usize],
            ))
        })
        .sum();
    sum / topo.edges.len() as f64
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

fn normal(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> [f64; 3] {
    let n = geom::cross3(geom::sub3(b, a), geom::sub3(c, a));
    let l = geom::norm3(n);
    if l > 0.0 && l.is_finite() {
        n.map(|x| x / l)
    } else {
        [0.0; 3]
    }
}

/// The barycentric weights of `p`'s projection onto the plane of `a b c` (unit normal `n`),
/// when the projection lies in the closed triangle.
fn interior(a: [f64; 3], b: [f64; 3], c: [f64; 3], n: [f64; 3], p: [f64; 3]) -> Option<[f64; 3]> {
    let area = geom::dot3(geom::cross3(geom::sub3(b, a), geom::sub3(c, a)), n);
    if !(area > 0.0) {
        return None;
    }
    let wa = geom::dot3(geom::cross3(geom::sub3(b, p), geom::sub3(c, p)), n) / area;
    let wb = geom::dot3(geom::cross3(geom::sub3(c, p), geom::sub3(a, p)), n) / area;
    let wc = 1.0 - wa - wb;
    (wa >= 0.0 && wb >= 0.0 && wc >= 0.0).then_some([wa, wb, wc])
}
