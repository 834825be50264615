//! Inside regions hold every vertex on the inside side of their path.
//!
//! On a cloth piece, a CLOSED, LL or BB path cuts the mesh edges it crosses an odd number of
//! times. Walking along mesh edges (never through the path's loop vertices), each cut edge
//! crossed changes the side, so every vertex of the piece has a side, and the inside region is
//! the smaller side, all of it: also vertices that the inside region reaches only through
//! triangle interiors (where the path makes a pocket around a vertex), which a flood fill over
//! vertices from one cut edge does not reach. Checked on random tangles; ties (equal sides) and
//! paths that do not partition are skipped.

use crate::tangles;

use std::collections::{BTreeSet, VecDeque};
use tangles::random_mesh;
use untangle::gia::{analyze, Feature, Path, PathKind};
use untangle::mesh::Topology;

/// Edges the path crosses an odd number of times.
fn cut_edges(p: &Path) -> BTreeSet<u32> {
    let mut cut = BTreeSet::new();
    for q in &p.points {
        if let Feature::EdgeFace { edge, face } = q.feature {
            // The point is an edge crossing on this side when the side's triangle is not the
            // crossed face (it is then one of the edge's triangles).
            if q.tri != face && !cut.remove(&edge) {
                cut.insert(edge);
            }
        }
    }
    cut
}

/// The smaller parity side, or `None` on a tie or when the path does not partition.
fn parity_inside(topo: &Topology, p: &Path) -> Option<BTreeSet<u32>> {
    let cut = cut_edges(p);
    let blocked: BTreeSet<u32> = p.loop_vertices.iter().copied().collect();
    let mut side: Vec<Option<u8>> = vec![None; topo.vertex_tris_start.len() - 1];
    for &e in &cut {
        let s0 = topo.edges[e as usize][0];
        if blocked.contains(&s0) || side[s0 as usize].is_some() {
            continue;
        }
        side[s0 as usize] = Some(0);
        let mut queue = VecDeque::from([s0]);
        while let Some(x) = queue.pop_front() {
            for &f in topo.vertex_edges(x) {
                let y = topo.other_vertex(f, x);
                if blocked.contains(&y) {
                    continue;
                }
                let want = side[x as usize].unwrap() ^ u8::from(cut.contains(&f));
                match side[y as usize] {
                    None => {
                        side[y as usize] = Some(want);
                        queue.push_back(y);
                    }
                    Some(s) if s != want => return None,
                    _ => {}
                }
            }
        }
    }
    let a: BTreeSet<u32> = (0..side.len() as u32)
        .filter(|&v| side[v as usize] == Some(0))
        .collect();
    let b: BTreeSet<u32> = (0..side.len() as u32)
        .filter(|&v| side[v as usize] == Some(1))
        .collect();
    match a.len().cmp(&b.len()) {
        std::cmp::Ordering::Less => Some(a),
        std::cmp::Ordering::Greater => Some(b),
        std::cmp::Ordering::Equal => None,
    }
}

#[test]
fn inside_regions_are_the_whole_smaller_parity_side() {
    let mut checked = 0;
    let mut failures = Vec::new();
    for seed in 300..360u64 {
        let m = random_mesh(seed);
        let topo = Topology::build(&m).unwrap();
        let a = analyze(&m).unwrap();
        for p in &a.paths {
            if !matches!(p.kind, PathKind::Closed | PathKind::LL | PathKind::BB) {
                continue;
            }
            let Some(want) = parity_inside(&topo, p) else {
                continue;
            };
            checked += 1;
            let got: BTreeSet<u32> = p.inside_vertices.iter().copied().collect();
            if got != want {
                failures.push(format!(
                    "seed {seed}, path {} ({:?}): missing {:?}, extra {:?}",
                    p.id,
                    p.kind,
                    want.difference(&got).collect::<Vec<_>>(),
                    got.difference(&want).collect::<Vec<_>>()
                ));
            }
        }
    }
    assert!(checked > 50, "enough partitioning paths ({checked})");
    assert!(
        failures.is_empty(),
        "{} of {checked} inside regions differ from their parity side:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
