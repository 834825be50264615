//! Inside regions: the part of the cloth on the wrong side of each path.
//!
//! - **CLOSED, LL, BB** partition their cloth piece. The mesh edges the path crosses an odd
//!   number of times are cut, the loop vertices on the path are removed, and a parallel flood fill
//!   runs from both sides of the path, one vertex a step each; the side that runs out first is
//!   the smaller one and is *inside*. If the two fills meet, the path does not partition the piece
//!   (it can happen on a closed garment, e.g. a loop around a sleeve) and there is no region.
//!   The fills start from every vertex next to the path, each on its side (a two-colouring over
//!   the triangles the path runs through, where crossing a cut edge changes the side), so vertices
//!   the path pockets (reachable from the rest of their side only through triangle interiors) are
//!   found too, and paths that cross themselves in the parameter domain are handled.
//!   **Tie** (both sides the same number of vertices): the side without the lowest-numbered
//!   vertex is inside, so the choice is deterministic.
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

/// Last frame's regions by path signature, for an incremental analysis of one mesh generation.
///
/// A region depends only on the path's combinatorial course (the features and triangles of its
/// points, its loop vertices) and the topology, and for BLI paths also on the uvs of its ends and
/// loop vertex (the disc): [`signature`] records exactly these. A path whose signature equals one
/// of last frame's gets that path's region without a new fill; the result is the same as a fresh
/// computation.
#[derive(Default)]
pub(crate) struct RegionCache {
    regions: FxHashMap<Vec<u64>, Vec<u32>>,
    /// Paths of the last call whose region came from the cache.
    pub(crate) reused: usize,
}

impl RegionCache {
    pub(crate) fn clear(&mut self) {
        self.regions.clear();
        self.reused = 0;
    }
}

/// Everything [`partition`] and [`bli_region`] read from a path, as words.
fn signature(p: &Path) -> Vec<u64> {
    let mut key = Vec::with_capacity(3 * p.points.len() + p.segment_tris.len() + 4);
    key.push(p.kind as u64);
    key.push(u64::from(p.closed));
    key.push(p.points.len() as u64);
    let bli = matches!(p.kind, PathKind::BLI | PathKind::BLB);
    for (i, pt) in p.points.iter().enumerate() {
        match pt.feature {
            Feature::EdgeFace { edge, face } => {
                key.push(u64::from(edge) << 32 | u64::from(face));
            }
            Feature::Vertex(v) => key.push(1 << 63 | u64::from(v)),
        }
        key.push(u64::from(pt.tri));
        let end = i == 0 || i + 1 == p.points.len();
        if bli && (end || matches!(pt.feature, Feature::Vertex(_))) {
            key.push(pt.uv[0].to_bits());
            key.push(pt.uv[1].to_bits());
        }
    }
    key.extend(p.segment_tris.iter().map(|&t| u64::from(t)));
    key.push(u64::MAX);
    key.extend(p.loop_vertices.iter().map(|&v| u64::from(v)));
    key
}

/// Fills `inside_vertices` of every path, taking the regions of paths unchanged since the last
/// call from `cache` when `reuse` is set; the cache is refilled with this call's regions.
pub(crate) fn inside_regions_reusing(
    mesh: &Mesh,
    topo: &Topology,
    paths: &mut [Path],
    cache: &mut RegionCache,
    reuse: bool,
) {
    let need_uv = paths.iter().any(|p| p.kind == PathKind::BLI);
    let vuv = if need_uv {
        mesh.vertex_uvs()
    } else {
        Vec::new()
    };
    let old = &cache.regions;
    let regions: Vec<(Vec<u64>, Vec<u32>, bool)> = paths
        .par_iter()
        .map(|p| {
            let key = signature(p);
            if reuse {
                if let Some(r) = old.get(&key) {
                    return (key, r.clone(), true);
                }
            }
            let r = match p.kind {
                PathKind::Closed | PathKind::LL | PathKind::BB => partition(mesh, topo, p, None),
                PathKind::BLI | PathKind::BLB => bli_region(mesh, topo, p, &vuv),
                _ => Vec::new(),
            };
            (key, r, false)
        })
        .collect();
    cache.regions.clear();
    cache.reused = 0;
    for (p, (key, r, reused)) in paths.iter_mut().zip(regions) {
        cache.reused += usize::from(reused);
        cache.regions.insert(key, r.clone());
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

/// The mesh edges the path crosses an odd number of times (on its side of the cloth).
fn cut_edges(p: &Path) -> FxHashSet<u32> {
    let mut cut = FxHashSet::default();
    for pt in &p.points {
        if let Feature::EdgeFace { edge, face } = pt.feature {
            if pt.tri != face && !cut.remove(&edge) {
                cut.insert(edge);
            }
        }
    }
    cut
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

/// The vertices next to the path, two-coloured by side: over the triangles the path runs through
/// (and the fans of its loop vertices), crossing a cut edge changes the side. Topology alone, so
/// a path that crosses itself in the parameter domain is handled as well as a simple one.
/// `None` when the colouring contradicts itself (the path does not partition) or the strip falls
/// apart (then the caller seeds from one edge).
fn sides_along_path(
    mesh: &Mesh,
    topo: &Topology,
    p: &Path,
    cut: &FxHashSet<u32>,
    blocked: &FxHashSet<u32>,
) -> Result<[Vec<u32>; 2], bool> {
    let mut tris: Vec<u32> = p.segment_tris.clone();
    // An open path's inside end (a BLI's) stops in the middle of a face: around it the sides
    // join, so that face is left out of the colouring (the BLI disc closes the gap instead).
    if !p.closed {
        let inside_end = |pt: Option<&super::PathPoint>| match pt {
            Some(q) if matches!(q.feature, Feature::EdgeFace { face, .. } if face == q.tri) => {
                Some(q.tri)
            }
            _ => None,
        };
        if let Some(t) = inside_end(p.points.last()) {
            while tris.last() == Some(&t) {
                tris.pop();
            }
        }
        if let Some(t) = inside_end(p.points.first()) {
            let skip = tris.iter().take_while(|&&x| x == t).count();
            tris.drain(..skip);
        }
    }
    for &v in blocked {
        tris.extend_from_slice(topo.vertex_tris(v));
    }
    tris.sort_unstable();
    tris.dedup();
    let mut adj: FxHashMap<u32, Vec<(u32, u8)>> = FxHashMap::default();
    for &t in &tris {
        let tri = mesh.triangles[t as usize];
        for k in 0..3 {
            let (u, w) = (tri[k], tri[(k + 1) % 3]);
            if blocked.contains(&u) || blocked.contains(&w) {
                continue;
            }
            let flip = u8::from(cut.contains(&topo.tri_edges[t as usize][k]));
            adj.entry(u).or_default().push((w, flip));
            adj.entry(w).or_default().push((u, flip));
        }
    }
    let Some(&start) = adj.keys().min() else {
        return Err(false);
    };
    let mut colour: FxHashMap<u32, u8> = FxHashMap::default();
    colour.insert(start, 0);
    let mut queue = VecDeque::from([start]);
    while let Some(v) = queue.pop_front() {
        let c = colour[&v];
        for &(w, flip) in &adj[&v] {
            let want = c ^ flip;
            match colour.get(&w) {
                None => {
                    colour.insert(w, want);
                    queue.push_back(w);
                }
                Some(&x) if x != want => return Err(true),
                _ => {}
            }
        }
    }
    if colour.len() != adj.len() {
        return Err(false);
    }
    let mut sides: [Vec<u32>; 2] = [Vec::new(), Vec::new()];
    for (v, c) in colour {
        sides[c as usize].push(v);
    }
    for s in &mut sides {
        s.sort_unstable();
    }
    Ok(sides)
}

/// The smaller side of the path, restricted to vertices accepted by `within` if given.
fn partition(
    mesh: &Mesh,
    topo: &Topology,
    p: &Path,
    within: Option<&dyn Fn(u32) -> bool>,
) -> Vec<u32> {
    let cut = cut_edges(p);
    let blocked = loop_vertices_on(p);
    let ok = |v: u32| !blocked.contains(&v) && within.is_none_or(|f| f(v));
    let seeds = match sides_along_path(mesh, topo, p, &cut, &blocked) {
        Ok(s) => s.map(|side| side.into_iter().filter(|&v| ok(v)).collect::<Vec<u32>>()),
        Err(true) => return Vec::new(), // contradictory sides: no partition
        Err(false) => {
            // The strip along the path falls apart: seed from the ends of one cut edge.
            let mut cuts: Vec<u32> = cut.iter().copied().collect();
            cuts.sort_unstable();
            let Some([a, b]) = cuts
                .iter()
                .map(|&e| topo.edges[e as usize])
                .find(|&[a, b]| ok(a) && ok(b))
            else {
                return Vec::new();
            };
            [vec![a], vec![b]]
        }
    };
    if seeds[0].is_empty() || seeds[1].is_empty() {
        return Vec::new();
    }
    match parallel_fill(topo, seeds, &cut, &ok) {
        Some(mut r) => {
            r.sort_unstable();
            r
        }
        None => Vec::new(),
    }
}

/// Parallel flood fill from the two seed sets, one vertex a side a step; the smaller side, or
/// `None` if the sides meet. A tie goes inside to the side without the lowest-numbered vertex.
fn parallel_fill(
    topo: &Topology,
    seeds: [Vec<u32>; 2],
    cut: &FxHashSet<u32>,
    ok: &dyn Fn(u32) -> bool,
) -> Option<Vec<u32>> {
    let mut mark: FxHashMap<u32, u8> = FxHashMap::default();
    for (s, set) in seeds.iter().enumerate() {
        for &v in set {
            mark.insert(v, s as u8);
        }
    }
    let mut queues = [
        VecDeque::from(seeds[0].clone()),
        VecDeque::from(seeds[1].clone()),
    ];
    let mut members = seeds;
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
        // A side that has run out while the other is larger is the smaller one.
        let (n0, n1) = (members[0].len(), members[1].len());
        match (done[0], done[1]) {
            (true, true) => {
                let inside = match n0.cmp(&n1) {
                    std::cmp::Ordering::Less => 0,
                    std::cmp::Ordering::Greater => 1,
                    std::cmp::Ordering::Equal => {
                        let min = |m: &Vec<u32>| m.iter().copied().min().unwrap_or(u32::MAX);
                        usize::from(min(&members[0]) < min(&members[1]))
                    }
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
fn bli_region(mesh: &Mesh, topo: &Topology, p: &Path, vuv: &[[f64; 2]]) -> Vec<u32> {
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
        let r = partition(mesh, topo, p, Some(&within));
        if !r.is_empty() {
            return r;
        }
    }
    Vec::new()
}
