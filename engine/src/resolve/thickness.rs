//! `--thickness H`: once the mesh is intersection-free, push apart what is closer than `H`, so
//! that a solver which cannot start from touching or intersecting cloth (the IPC family) can
//! start from it. The distances are those such a solver measures: every vertex against every
//! triangle not holding it, every edge against every edge sharing no vertex with it. So every
//! two triangles sharing no vertex end at least `H` apart, and so do the parts of neighbouring
//! triangles that do not meet (a fold closed flat is opened).
//!
//! Each round finds the triangle pairs closer than `1.1 H` (a uniform grid over the triangles'
//! boxes), takes each pair's closest non-incident points and moves the two triangles apart along
//! the line between them, half the shortfall each, spread over a triangle's corners by the
//! closest point's barycentric weights (the least move that carries that point the half-way);
//! a vertex in several pairs takes the mean of its moves. The whole round's move is tried, and
//! halved up to five times, until the exact analysis finds the moved mesh still
//! intersection-free; a round that cannot be taken that way ends the separation. Distances are
//! floating point; whether anything intersects is decided only by the exact analysis.
//!
//! Some distances no move can make: a vertex is never farther from the triangle across the edge
//! it faces than from that edge, which the triangle between them fixes. When a triangle is lower
//! than `H` over an inner edge, `H` cannot be met without stretching it; that is said before any
//! move.

use super::distance::{pairs_within, triangle_pair};
use super::relax::edge_error;
use super::ResolveError;
use crate::gia::Analyzer;
use crate::mesh::{validate, Mesh, Topology};
use crate::vec3::Vec3;
use serde::Serialize;

/// Most push rounds.
pub const THICKNESS_ROUNDS: usize = 400;

/// Rounds in a row without a larger smallest distance after which the separation stops.
pub const THICKNESS_STALL: usize = 40;

/// Pairs closer than this many `H` are pushed, to this distance (a margin over `H`, so that the
/// pairs that reach it are not at `H` to the last bit).
const AIM: f64 = 1.1;

/// What the separation did, in the summary (`thickness` in `--json`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ThicknessReport {
    /// The distance asked for (world units).
    pub target: f64,
    /// Whether every vertex is at least `target` from every triangle not holding it and every
    /// edge from every edge sharing no vertex with it (so every two triangles sharing no vertex
    /// are at least `target` apart).
    pub met: bool,
    /// The smallest of those distances; `None` when none is within twice the target.
    pub min_distance: Option<f64>,
    /// The two triangles at that distance (0-based triangle indices of the analysed mesh).
    pub closest_pair: Option<[u32; 2]>,
    /// Pairs of triangles still closer than the target (by those distances).
    pub pairs_below: usize,
    /// Push rounds taken.
    pub rounds: usize,
    /// Vertices the separation moved.
    pub moved_vertices: usize,
    /// Largest vertex move of the separation (world units).
    pub max_move: f64,
    /// RMS relative edge-length change of the separation alone (against the intersection-free
    /// mesh it started from).
    pub rms_edge_change: f64,
    /// Why the target was not met, when it was not.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stopped: Option<String>,
    /// When the mesh's own triangles do not allow the target (see the module's comment): the
    /// vertex closest to the inner edge it faces, and the triangle beyond that edge.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tight_fold: Option<TightFold>,
}

/// A vertex closer than the target to the inner edge it faces across one of its triangles
/// (0-based vertex and triangle of the analysed mesh).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TightFold {
    pub vertex: u32,
    /// The triangle beyond the edge.
    pub triangle: u32,
    /// The vertex's distance to that edge: the most it can be from `triangle`.
    pub distance: f64,
}

/// The closest non-incident points of triangles `s` and `t` of `mesh` (see [`triangle_pair`]).
fn pair(mesh: &Mesh, s: u32, t: u32) -> Option<super::distance::Closest> {
    let (s, t) = (s as usize, t as usize);
    triangle_pair(
        mesh.triangles[s],
        mesh.triangles[t],
        mesh.triangle_points(s),
        mesh.triangle_points(t),
    )
}

/// The smallest distance between triangles within `radius` (by [`triangle_pair`]), the pair at
/// it, and how many pairs are closer than `below`.
pub fn closest(mesh: &Mesh, radius: f64, below: f64) -> (Option<(f64, [u32; 2])>, usize) {
    let mut best: Option<(f64, [u32; 2])> = None;
    let mut count = 0;
    for [s, t] in pairs_within(mesh, radius) {
        let Some(c) = pair(mesh, s, t) else { continue };
        let d = c.distance;
        if d < below {
            count += 1;
        }
        if d < radius && best.is_none_or(|(b, _)| d < b) {
            best = Some((d, [s, t]));
        }
    }
    (best, count)
}

/// The tightest distance the mesh's own triangles allow (see the module's comment): the
/// smallest distance from a vertex to an inner edge it faces across one of its triangles; with
/// the vertex and the triangle across.
fn tightest_fold(mesh: &Mesh, topo: &Topology) -> Option<(f64, u32, u32)> {
    let mut best: Option<(f64, u32, u32)> = None;
    for (t, tri) in mesh.triangles.iter().enumerate() {
        for k in 0..3 {
            let (v, e0, e1) = (tri[k], tri[(k + 1) % 3], tri[(k + 2) % 3]);
            let p = mesh.positions[v as usize];
            let (a, b) = (mesh.positions[e0 as usize], mesh.positions[e1 as usize]);
            let ab = Vec3(b) - Vec3(a);
            let u = ((Vec3(p) - Vec3(a)).dot(ab) / ab.norm2()).clamp(0.0, 1.0);
            let q = Vec3(a).lerp(Vec3(b), if u.is_finite() { u } else { 0.0 });
            let d = Vec3(p).dist(q);
            if best.is_some_and(|(bd, _, _)| d >= bd) {
                continue;
            }
            for &f in topo.vertex_tris(e0) {
                let ft = mesh.triangles[f as usize];
                if f as usize != t && ft.contains(&e1) && !ft.contains(&v) {
                    best = Some((d, v, f));
                    break;
                }
            }
        }
    }
    best
}

/// Pushes apart the triangles of the intersection-free `cur` closer than `target` (see the
/// module's comment); `cur` stays intersection-free by the exact analysis.
pub(super) fn separate(
    cur: &mut Mesh,
    topo: &Topology,
    target: f64,
    analyzer: &mut Analyzer,
) -> Result<ThicknessReport, ResolveError> {
    let start = cur.positions.clone();
    let rest: Vec<f64> = topo
        .edges
        .iter()
        .map(|&[a, b]| Vec3(start[a as usize]).dist(Vec3(start[b as usize])))
        .collect();
    let mut rounds = 0;
    let mut stopped = None;
    let tight_fold = tightest_fold(cur, topo)
        .filter(|&(d, _, _)| d < target)
        .map(|(distance, vertex, triangle)| TightFold {
            vertex,
            triangle,
            distance,
        });
    let limit = tight_fold.map(|f| {
        format!(
            "it cannot be met without stretching the cloth: a vertex is {:.6} from the inner edge it faces across one of its triangles, so at most that far from the triangle beyond that edge; separated to 0.9 of that instead",
            f.distance
        )
    });
    // What the rounds push to: the target, or short of the mesh's own limit.
    let goal = tight_fold.map_or(target, |f| (0.9 * f.distance).min(target));
    let aim = AIM * goal;
    let mut trial = cur.clone();
    let mut best_min = f64::NEG_INFINITY;
    let mut since_better = 0;
    let nv = cur.vertex_count();
    let mut sum = vec![Vec3([0.0; 3]); nv];
    let mut count = vec![0u32; nv];
    while stopped.is_none() {
        let pairs = pairs_within(cur, aim);
        sum.iter_mut().for_each(|s| *s = Vec3([0.0; 3]));
        count.iter_mut().for_each(|c| *c = 0);
        let mut min = f64::INFINITY;
        for &[s, t] in &pairs {
            let (ta, tb) = (cur.triangles[s as usize], cur.triangles[t as usize]);
            let (pa, pb) = (
                cur.triangle_points(s as usize),
                cur.triangle_points(t as usize),
            );
            let Some(c) = triangle_pair(ta, tb, pa, pb) else {
                continue;
            };
            min = min.min(c.distance);
            if c.distance >= aim {
                continue;
            }
            let at = |w: [f64; 3], p: [[f64; 3]; 3]| {
                Vec3(p[0]) * w[0] + Vec3(p[1]) * w[1] + Vec3(p[2]) * w[2]
            };
            let (a, b) = (at(c.weights_a, pa), at(c.weights_b, pb));
            let n = match (a - b).unit() {
                Some(n) if c.distance > 1e-9 * goal => n,
                _ => touching_direction(pa, pb),
            };
            let half = 0.5 * (aim - c.distance);
            for (tri, w, sign) in [(ta, c.weights_a, 1.0), (tb, c.weights_b, -1.0)] {
                let w2: f64 = w.iter().map(|x| x * x).sum();
                for k in 0..3 {
                    if w[k] > 0.0 {
                        let v = tri[k] as usize;
                        sum[v] += n * (sign * half * w[k] / w2);
                        count[v] += 1;
                    }
                }
            }
        }
        if min >= goal {
            break;
        }
        if min > best_min {
            best_min = min;
            since_better = 0;
        } else {
            since_better += 1;
            if since_better >= THICKNESS_STALL {
                stopped = Some(format!(
                    "the smallest distance did not grow for {THICKNESS_STALL} rounds"
                ));
                break;
            }
        }
        if rounds >= THICKNESS_ROUNDS {
            stopped = Some(format!("{THICKNESS_ROUNDS} push rounds ran out"));
            break;
        }
        rounds += 1;
        let mut step = 1.0;
        let mut taken = false;
        for _ in 0..6 {
            for (v, p) in trial.positions.iter_mut().enumerate() {
                *p = cur.positions[v];
                if count[v] > 0 {
                    let d = sum[v] * (step / count[v] as f64);
                    for k in 0..3 {
                        p[k] += d[k];
                    }
                }
            }
            if validate(&trial).is_ok() && analyzer.run(&trial, topo)?.is_clean() {
                std::mem::swap(&mut cur.positions, &mut trial.positions);
                taken = true;
                break;
            }
            step *= 0.5;
        }
        if !taken {
            stopped = Some(
                "every push of the last round, down to 1/32 of it, would make triangles intersect"
                    .to_string(),
            );
        }
    }
    // The analyzer's last run may have been a rejected trial: leave it on the mesh returned.
    analyzer.run(cur, topo)?;
    let (found, below) = closest(cur, 2.0 * target, target);
    let met = below == 0 && stopped.is_none() && limit.is_none();
    let (mut moved, mut max_move) = (0, 0.0f64);
    for (p, q) in cur.positions.iter().zip(&start) {
        if p != q {
            moved += 1;
            max_move = max_move.max(Vec3(*p).dist(Vec3(*q)));
        }
    }
    let n_edges = rest.iter().filter(|&&r| r > 0.0).count().max(1);
    Ok(ThicknessReport {
        target,
        met,
        min_distance: found.map(|(d, _)| d),
        closest_pair: found.map(|(_, p)| p),
        pairs_below: below,
        rounds,
        moved_vertices: moved,
        max_move,
        rms_edge_change: (edge_error(&cur.positions, topo, &rest) / n_edges as f64).sqrt(),
        stopped: if met { None } else { limit.or(stopped) },
        tight_fold,
    })
}

/// A direction to push two touching triangles apart: `b`'s normal, turned toward `a`'s centroid
/// (toward `a`'s normal's side if the centroid lies in `b`'s plane).
fn touching_direction(a: [[f64; 3]; 3], b: [[f64; 3]; 3]) -> Vec3 {
    let nb = Vec3::unit_normal(Vec3(b[0]), Vec3(b[1]), Vec3(b[2]));
    let ca = (Vec3(a[0]) + Vec3(a[1]) + Vec3(a[2])) * (1.0 / 3.0);
    let side = (ca - Vec3(b[0])).dot(nb);
    if side < 0.0 {
        -nb
    } else if side > 0.0 {
        nb
    } else {
        let na = Vec3::unit_normal(Vec3(a[0]), Vec3(a[1]), Vec3(a[2]));
        if na.dot(nb) < 0.0 {
            -nb
        } else {
            nb
        }
    }
}
