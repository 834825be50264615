//! Inside regions: the part of the cloth on the wrong side of each path.
//!
//! - **CLOSED, LL, BB** partition their cloth piece. The mesh edges the path crosses an odd
//!   number of times are cut, the loop vertices on the path are removed, and a parallel flood fill
//!   runs from both ends of one cut edge, one vertex a step each; the side that runs out first is
//!   the smaller one and is *inside*. If the two fills meet, the path does not partition the piece
//!   (it can happen on a closed garment, e.g. a loop around a sleeve) and there is no region.
//!   **Tie** (both sides the same number of vertices): the side holding the higher-numbered end of
//!   the seed edge is inside, so the choice is deterministic.
//!   The cost is proportional to the smaller side, not to the mesh.
//! - **BLI**: the paper's disc around the loop vertex in parameter space, just large enough to hold
//!   the nearer of the path's two end points; the fill is restricted to vertices inside the disc.
//!   Where the disc does not separate (the inside end of the path stops short of the disc's rim,
//!   so the fill leaks around it) the radius is shrunk (0.9, 0.75, 0.5 of it) until it does;
//!   if none does, the path has no region.
//! - **II**: the region of its partner BB path. **BI**: none (the response pushes it to the
//!   boundary instead).

use super::{Feature, Path, PathKind};
use crate::mesh::{Mesh, Topology};
use rayon::prelude::*;
use rustc_hash::{FxHashMap, FxHashSet};
use std::collections::VecDeque;

/// Fills `inside_vertices` of every path.
pub(crate) fn inside_regions(mesh: &Mesh, topo: &Topology, paths: &mut [Path]) {
    let need_uv = paths.iter().any(|p| p.kind == PathKind::BLI);
    let vuv = if need_uv {
        mesh.vertex_uvs()
    } else {
        Vec::new()
    };
    let regions: Vec<Vec<u32>> = paths
        .par_iter()
        .map(|p| match p.kind {
            PathKind::Closed | PathKind::LL | PathKind::BB => partition(topo, p, None),
            PathKind::BLI | PathKind::BLB => bli_region(topo, p, &vuv),
            _ => Vec::new(),
        })
        .collect();
    for (p, r) in paths.iter_mut().zip(regions) {
        p.inside_vertices = r;
    }
    for i in 0..paths.len() {
        if paths[i].kind == PathKind::II {
            let partner = paths[i].partner;
            if partner != i && paths[partner].kind == PathKind::BB {
                paths[i].inside_vertices = paths[partner].inside_vertices.clone();
            }
        }
    }
}

/// Edges the path crosses an odd number of times, in path order (first crossing first).
fn cut_edges(p: &Path) -> Vec<u32> {
    let mut count: FxHashMap<u32, u32> = FxHashMap::default();
    let mut order = Vec::new();
    for pt in &p.points {
        if let Feature::EdgeFace { edge, face } = pt.feature {
            if pt.tri != face {
                let c = count.entry(edge).or_insert(0);
                if *c == 0 {
                    order.push(edge);
                }
                *c += 1;
            }
        }
    }
    order.retain(|e| count[e] % 2 == 1);
    order
}

fn loop_vertices_on(p: &Path) -> FxHashSet<u32> {
    p.points
        .iter()
        .filter_map(|pt| match pt.feature {
            Feature::Vertex(v) => Some(v),
            _ => None,
        })
        .collect()
}

/// The smaller side of the path, restricted to vertices accepted by `within` if given.
fn partition(topo: &Topology, p: &Path, within: Option<&dyn Fn(u32) -> bool>) -> Vec<u32> {
    let cuts = cut_edges(p);
    let cut_set: FxHashSet<u32> = cuts.iter().copied().collect();
    let blocked = loop_vertices_on(p);
    let ok = |v: u32| !blocked.contains(&v) && within.is_none_or(|f| f(v));
    for &e in &cuts {
        let [a, b] = topo.edges[e as usize];
        if !ok(a) || !ok(b) {
            continue;
        }
        return match parallel_fill(topo, a, b, &cut_set, &ok) {
            Some(mut r) => {
                r.sort_unstable();
                r
            }
            None => Vec::new(),
        };
    }
    Vec::new()
}

/// Parallel flood fill from `a` and `b`; the smaller side, or `None` if they meet.
fn parallel_fill(
    topo: &Topology,
    a: u32,
    b: u32,
    cut: &FxHashSet<u32>,
    ok: &dyn Fn(u32) -> bool,
) -> Option<Vec<u32>> {
    let mut mark: FxHashMap<u32, u8> = FxHashMap::default();
    let mut queues = [VecDeque::from([a]), VecDeque::from([b])];
    let mut members: [Vec<u32>; 2] = [vec![a], vec![b]];
    mark.insert(a, 0);
    mark.insert(b, 1);
    let mut done = [false, false];
    loop {
        for s in 0..2 {
            if done[s] {
                continue;
            }
            let Some(v) = queues[s].pop_front() else {
                done[s] = true;
                continue;
            };
            for &e in topo.vertex_edges(v) {
                if cut.contains(&e) {
                    continue;
                }
                let w = topo.other_vertex(e, v);
                if !ok(w) {
                    continue;
                }
                match mark.get(&w) {
                    Some(&m) if m as usize == s => {}
                    Some(_) => return None, // the sides meet: no partition
                    None => {
                        mark.insert(w, s as u8);
                        members[s].push(w);
                        queues[s].push_back(w);
                    }
                }
            }
            if queues[s].is_empty() {
                done[s] = true;
            }
        }
        // A side that has run out while the other still grows (or is larger) is the smaller.
        let (n0, n1) = (members[0].len(), members[1].len());
        match (done[0], done[1]) {
            (true, true) => {
                let inside = match n0.cmp(&n1) {
                    std::cmp::Ordering::Less => 0,
                    std::cmp::Ordering::Greater => 1,
                    std::cmp::Ordering::Equal => usize::from(a < b),
                };
                return Some(std::mem::take(&mut members[inside]));
            }
            (true, false) if n1 > n0 => return Some(std::mem::take(&mut members[0])),
            (false, true) if n0 > n1 => return Some(std::mem::take(&mut members[1])),
            _ => {}
        }
    }
}

/// The BLI region: a flood fill restricted to a disc around the loop vertex.
fn bli_region(topo: &Topology, p: &Path, vuv: &[[f64; 2]]) -> Vec<u32> {
    let Some(&v) = p.loop_vertices.first() else {
        return Vec::new();
    };
    let Some(apex) = p.points.iter().find(|pt| pt.feature == Feature::Vertex(v)) else {
        return Vec::new();
    };
    let c = apex.uv;
    let d2 = |q: [f64; 2]| (q[0] - c[0]).powi(2) + (q[1] - c[1]).powi(2);
    let (Some(first), Some(last)) = (p.points.first(), p.points.last()) else {
        return Vec::new();
    };
    let r2 = d2(first.uv).min(d2(last.uv));
    for f in [1.0, 0.81, 0.5625, 0.25] {
        let lim = r2 * f;
        let within = |w: u32| vuv.get(w as usize).is_some_and(|&q| d2(q) < lim);
        let r = partition(topo, p, Some(&within));
        if !r.is_empty() {
            return r;
        }
    }
    Vec::new()
}
