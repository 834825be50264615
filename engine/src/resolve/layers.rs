//! The layer flip: the correction for hard tangles (a garment fallen flat through itself, with
//! hundreds of paths), where the two layers of cloth lie a small fraction of an edge length apart
//! and cross each other in many places.
//!
//! Each iteration puts vertices on the side of the other layer the analysis says they belong on,
//! moving them along that layer's normal only, by distances measured against the local gap and
//! the local edge lengths (not the mesh's mean edge), so near-coincident layers are separated
//! by what separates them, without shearing the cloth along them:
//! - **Inside vertices** (a path's inside region: cloth on the wrong side of the other layer)
//!   go through to the other side of the nearest vertex of the other layer (the nearest vertex
//!   more than [`OWN_RINGS`] edge rings away), along that vertex's normal: `share` of the way
//!   through plus a gap.
//! - **Intersecting triangle pairs**: for each pair and each of its two triangles, every corner
//!   is put (`pair_share` of the way) a gap beyond the other triangle's plane on the side it
//!   belongs: a corner inside a region belongs on the side away from the corners that are not;
//!   when no corner is inside, the corners on the minority side of the plane join the majority
//!   (a region holding no vertex sits between the corners, and the smaller move takes it out);
//!   when all are inside, all go through.
//!
//! A vertex asked to move by several of these takes the mean. A few Jacobi passes then pull the
//! edges toward their input lengths (the moved vertices held more firmly than the rest). Which
//! triangles intersect, and which vertices are inside, come from the exact analysis; only the
//! sizes of the moves are floating point.

use super::ResolveSettings;
use crate::gia::Analysis;
use crate::mesh::{Mesh, Topology};
use crate::vec3::Vec3;
use std::collections::HashMap;

/// Vertices within this many edge rings of an inside vertex are its own layer, never the other
/// layer it is flipped through.
pub(super) const OWN_RINGS: u32 = 3;

/// Farthest the search for the other layer's nearest vertex looks, in mean edge lengths.
const SEARCH_CELLS: i64 = 8;

/// Scratch of the flip, kept across iterations.
#[derive(Default)]
pub(super) struct FlipScratch {
    /// Which vertices the last flip moved.
    pub moved: Vec<bool>,
    normals: Vec<[f64; 3]>,
    inside: Vec<bool>,
    sum: Vec<[f64; 3]>,
    count: Vec<u32>,
    stamp: Vec<u32>,
    epoch: u32,
    ring: Vec<u32>,
    next: Vec<u32>,
    grid: HashMap<[i64; 3], Vec<u32>>,
}

/// What one flip did.
pub(super) struct FlipReport {
    /// Vertices moved.
    pub moved: usize,
    /// Inside vertices given a side of the other layer.
    pub targets: usize,
    /// Largest move (world units).
    pub max_move: f64,
}

/// Moves the vertices of `mesh` as the module docs say; `local` is each vertex's mean input
/// edge length; [`FlipScratch::moved`] then says which vertices moved.
pub(super) fn flip(
    mesh: &mut Mesh,
    topo: &Topology,
    analysis: &Analysis,
    local: &[f64],
    mean_edge: f64,
    s: &ResolveSettings,
    r: &mut FlipScratch,
) -> FlipReport {
    let nv = mesh.vertex_count();
    vertex_normals(mesh, &mut r.normals);
    r.inside.clear();
    r.inside.resize(nv, false);
    for p in &analysis.paths {
        for &v in &p.inside_vertices {
            r.inside[v as usize] = true;
        }
    }
    r.sum.clear();
    r.sum.resize(nv, [0.0; 3]);
    r.count.clear();
    r.count.resize(nv, 0);
    let x = &mesh.positions;
    let mut targets = 0;
    // Inside vertices through the other layer.
    let cell = mean_edge.max(f64::MIN_POSITIVE);
    r.grid.clear();
    for (v, p) in x.iter().enumerate() {
        r.grid.entry(cell_of(p, cell)).or_default().push(v as u32);
    }
    if r.stamp.len() != nv {
        r.stamp = vec![0; nv];
        r.epoch = 0;
    }
    for v in 0..nv {
        if !r.inside[v] {
            continue;
        }
        mark_rings(topo, v as u32, r);
        let Some(w) = nearest_other(x, v, cell, r) else {
            continue;
        };
        let n = Vec3(r.normals[w]);
        if n == Vec3::ZERO {
            continue;
        }
        let sd = (Vec3(x[v]) - Vec3(x[w])).dot(n);
        let g = s.flip_gap * local[v];
        let t = -s.flip_share * (sd + sd.signum() * g);
        if sd == 0.0 || !t.is_finite() {
            continue;
        }
        add(&mut r.sum[v], n, t);
        r.count[v] += 1;
        targets += 1;
    }
    // Intersecting triangle pairs apart.
    for &[t1, t2] in &analysis.intersecting_pairs {
        for (ta, tb) in [(t1, t2), (t2, t1)] {
            let [a, b, c] = mesh.triangle_points(tb as usize).map(Vec3);
            let Some(n) = (b - a).cross(c - a).unit() else {
                continue;
            };
            let corners = mesh.triangles[ta as usize];
            let sd = corners.map(|v| (Vec3(x[v as usize]) - a).dot(n));
            let ins = corners.map(|v| r.inside[v as usize]);
            let side = |f: &dyn Fn(usize) -> bool| -> f64 {
                let (mut votes, mut total) = (0.0, 0.0);
                for k in (0..3).filter(|&k| f(k)) {
                    votes += sd[k].signum();
                    total += sd[k];
                }
                if votes != 0.0 {
                    votes.signum()
                } else {
                    total.signum()
                }
            };
            let want = if ins.iter().all(|&i| i) {
                -side(&|_| true)
            } else if ins.iter().any(|&i| i) {
                side(&|k| !ins[k])
            } else {
                side(&|_| true)
            };
            if want == 0.0 {
                continue;
            }
            for (k, &v) in corners.iter().enumerate() {
                let g = s.flip_gap * local[v as usize];
                if sd[k] * want < g {
                    add(
                        &mut r.sum[v as usize],
                        n,
                        s.flip_pair_share * (want * g - sd[k]),
                    );
                    r.count[v as usize] += 1;
                }
            }
        }
    }
    let mut report = FlipReport {
        moved: 0,
        targets,
        max_move: 0.0,
    };
    r.moved.clear();
    r.moved.resize(nv, false);
    for (((p, moved), sum), &count) in mesh
        .positions
        .iter_mut()
        .zip(r.moved.iter_mut())
        .zip(&r.sum)
        .zip(&r.count)
    {
        if count == 0 {
            continue;
        }
        let d = Vec3(sum.map(|k| k / count as f64));
        let m = d.norm();
        if !(m > 0.0 && m.is_finite()) {
            continue;
        }
        add(p, d, 1.0);
        *moved = true;
        report.moved += 1;
        report.max_move = report.max_move.max(m);
    }
    report
}

/// `passes` Jacobi passes pulling every edge toward its `rest` length, each vertex moving half
/// the mean of its edges' corrections, weighted by `mobility`.
pub(super) fn relax_jacobi(
    x: &mut [[f64; 3]],
    topo: &Topology,
    rest: &[f64],
    mobility: &[f64],
    passes: u32,
    r: &mut FlipScratch,
) {
    let nv = x.len();
    for _ in 0..passes {
        r.sum.clear();
        r.sum.resize(nv, [0.0; 3]);
        r.count.clear();
        r.count.resize(nv, 0);
        for (e, &[a, b]) in topo.edges.iter().enumerate() {
            let (a, b) = (a as usize, b as usize);
            r.count[a] += 1;
            r.count[b] += 1;
            let (wa, wb) = (mobility[a], mobility[b]);
            let w = wa + wb;
            let d = Vec3(x[b]) - Vec3(x[a]);
            let len = d.norm();
            if w <= 0.0 || !(len > 0.0 && len.is_finite()) {
                continue;
            }
            let c = (len - rest[e]) / len;
            add(&mut r.sum[a], d, wa / w * c);
            add(&mut r.sum[b], d, -wb / w * c);
        }
        for ((p, sum), &count) in x.iter_mut().zip(&r.sum).zip(&r.count) {
            if count > 0 {
                add(p, Vec3(*sum), 0.5 / count as f64);
            }
        }
    }
}

/// Stamps `v` and the vertices within [`OWN_RINGS`] rings of it with a fresh epoch.
fn mark_rings(topo: &Topology, v: u32, r: &mut FlipScratch) {
    r.epoch = r.epoch.wrapping_add(1);
    if r.epoch == 0 {
        r.stamp.iter_mut().for_each(|s| *s = 0);
        r.epoch = 1;
    }
    r.stamp[v as usize] = r.epoch;
    r.ring.clear();
    r.ring.push(v);
    for _ in 0..OWN_RINGS {
        r.next.clear();
        for &u in &r.ring {
            for &e in topo.vertex_edges(u) {
                let w = topo.other_vertex(e, u);
                if r.stamp[w as usize] != r.epoch {
                    r.stamp[w as usize] = r.epoch;
                    r.next.push(w);
                }
            }
        }
        std::mem::swap(&mut r.ring, &mut r.next);
    }
}

/// The nearest vertex to `v` not stamped by [`mark_rings`], within [`SEARCH_CELLS`] cells.
fn nearest_other(x: &[[f64; 3]], v: usize, cell: f64, r: &FlipScratch) -> Option<usize> {
    let c = cell_of(&x[v], cell);
    let mut best: Option<(f64, usize)> = None;
    for k in 1..=SEARCH_CELLS {
        best = None;
        for i in -k..=k {
            for j in -k..=k {
                for l in -k..=k {
                    let Some(list) = r.grid.get(&[c[0] + i, c[1] + j, c[2] + l]) else {
                        continue;
                    };
                    for &w in list {
                        if r.stamp[w as usize] == r.epoch {
                            continue;
                        }
                        let d2 = (Vec3(x[w as usize]) - Vec3(x[v])).norm2();
                        if best.is_none_or(|(b, bw)| d2 < b || (d2 == b && (w as usize) < bw)) {
                            best = Some((d2, w as usize));
                        }
                    }
                }
            }
        }
        // Everything within `k` cells of v's cell has been seen, so a vertex closer than
        // `k` cell sizes is the nearest.
        if let Some((d2, w)) = best {
            if d2.sqrt() <= k as f64 * cell {
                return Some(w);
            }
        }
    }
    best.map(|(_, w)| w)
}

fn cell_of(p: &[f64; 3], cell: f64) -> [i64; 3] {
    p.map(|c| {
        let q = (c / cell).floor();
        if q.is_finite() {
            q.clamp(-1e15, 1e15) as i64
        } else {
            0
        }
    })
}

/// Area-weighted unit vertex normals (zero where the triangles have no area).
fn vertex_normals(mesh: &Mesh, out: &mut Vec<[f64; 3]>) {
    let nv = mesh.vertex_count();
    out.clear();
    out.resize(nv, [0.0; 3]);
    for t in 0..mesh.triangles.len() {
        let [a, b, c] = mesh.triangle_points(t).map(Vec3);
        let n = (b - a).cross(c - a);
        for &v in &mesh.triangles[t] {
            add(&mut out[v as usize], n, 1.0);
        }
    }
    for n in out.iter_mut() {
        *n = Vec3(*n).unit().unwrap_or(Vec3::ZERO).0;
    }
}

/// `acc += t d`, on a position or an accumulator kept as `[f64; 3]`.
fn add(acc: &mut [f64; 3], d: Vec3, t: f64) {
    *acc = (Vec3(*acc) + d * t).0;
}

#[cfg(test)]
mod tests {
    use super::super::{resolve, ResolveOptions};
    use crate::gia::analyze;
    use crate::response::test_meshes::two_sheets;

    #[test]
    fn a_bump_just_through_a_sheet_is_flipped_back_clean() {
        // The bump goes a third of an edge length through the sheet above it: layers a small
        // part of an edge apart, which the flip is made for (forced here with flip_paths 1).
        let mesh = two_sheets(17, 1.0 + 1.0 / 48.0);
        let mut opts = ResolveOptions::default();
        opts.settings.flip_paths = 1;
        opts.settings.flip_stall = 0;
        let out = resolve(&mesh, &opts, |_| {}).unwrap();
        let s = &out.summary;
        assert!(s.initial_pairs > 0);
        assert!(s.clean, "{s:?}");
        assert!(analyze(&out.mesh).unwrap().is_clean());
        assert!(s.rms_edge_change < 0.05, "{s:?}");
        // The sheets' corners, far from the bump, stay within 1% of the diagonal.
        for v in [0, 16, 17 * 17 - 1, 17 * 17, 2 * 17 * 17 - 1] {
            let (p, q) = (out.mesh.positions[v], mesh.positions[v]);
            let d = ((0..3).map(|k| (p[k] - q[k]).powi(2)).sum::<f64>()).sqrt();
            assert!(d < 0.015, "vertex {v} moved {d}");
        }
    }
}
