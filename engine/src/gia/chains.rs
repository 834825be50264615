//! Path assembly: segments chained in world space by their end point labels.
//!
//! A segment end `edge e through face f` continues into the segment of the pair
//! (other face of `e`, `f`): one hash lookup per segment, no distance tolerance, O(segments).
//! A chain ends at a loop vertex, or at `e through f` with `e` on the boundary, or closes.
//! Each chain has two copies, one on each side; at every junction the copy holding `e` moves
//! across `e` and the copy in `f` stays in `f`, which is how the copies are tracked.

use super::{Feature, GiaError, Segment};
use crate::mesh::{Topology, NO_FACE};
use rustc_hash::FxHashMap;

/// How an open chain ends.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum End {
    /// At a loop vertex.
    Loop(u32),
    /// Boundary edge `edge` passes through `face`; copy `holder` (0 or 1) is on the boundary.
    Boundary { holder: u8 },
}

/// One world-space intersection curve.
#[derive(Clone, Debug)]
pub(crate) struct Chain {
    /// Segment ids in order.
    pub segs: Vec<u32>,
    /// End point features: open chains have `segs.len() + 1` (first and last are the ends);
    /// closed chains have `segs.len()`, `junctions[i]` joining `segs[i - 1]` and `segs[i]`.
    pub junctions: Vec<Feature>,
    /// For each copy, the triangle holding each segment on that copy.
    pub sides: [Vec<u32>; 2],
    pub closed: bool,
    /// A closed chain whose copies exchange after one turn (its one parameter path runs twice).
    pub swapped: bool,
    /// Ends of an open chain: at `junctions[0]` and at the last junction.
    pub ends: [Option<End>; 2],
}

#[inline]
fn pair_key(a: u32, b: u32) -> u64 {
    let (lo, hi) = if a < b { (a, b) } else { (b, a) };
    ((lo as u64) << 32) | hi as u64
}

/// The triangle of `s` that holds edge `e` when `e` passes through `f`: the one that is not `f`.
#[inline]
fn holder(s: &Segment, f: u32) -> u32 {
    if s.tris[0] == f {
        s.tris[1]
    } else {
        s.tris[0]
    }
}

/// The segment continuing `s` through its end `f`, or `None` where the chain ends.
fn next(
    topo: &Topology,
    map: &FxHashMap<u64, u32>,
    segments: &[Segment],
    s: u32,
    end: Feature,
) -> Result<Option<u32>, GiaError> {
    match end {
        Feature::Vertex(_) => Ok(None),
        Feature::EdgeFace { edge, face } => {
            let h = holder(&segments[s as usize], face);
            let other = topo.other_face(edge, h);
            if other == NO_FACE {
                return Ok(None);
            }
            map.get(&pair_key(other, face))
                .map(|&n| Some(n))
                .ok_or(GiaError::Unmatched(end))
        }
    }
}

/// The end of segment `s` other than `f`.
#[inline]
fn other_end(s: &Segment, f: Feature) -> Feature {
    if s.ends[0] == f {
        s.ends[1]
    } else {
        s.ends[0]
    }
}

/// Chains all segments.
pub(crate) fn assemble(topo: &Topology, segments: &[Segment]) -> Result<Vec<Chain>, GiaError> {
    let mut map: FxHashMap<u64, u32> = FxHashMap::default();
    map.reserve(segments.len());
    for (i, s) in segments.iter().enumerate() {
        map.insert(pair_key(s.tris[0], s.tris[1]), i as u32);
    }
    let mut visited = vec![false; segments.len()];
    let mut chains = Vec::new();
    for start in 0..segments.len() as u32 {
        if visited[start as usize] {
            continue;
        }
        visited[start as usize] = true;
        // Walk forward from end 1.
        let s0 = &segments[start as usize];
        let mut fwd_segs = vec![start];
        let mut fwd_junctions = vec![s0.ends[0], s0.ends[1]];
        let mut closed = false;
        let mut cur = start;
        let mut f = s0.ends[1];
        while let Some(n) = next(topo, &map, segments, cur, f)? {
            if n == start {
                closed = true;
                break;
            }
            if visited[n as usize] {
                return Err(GiaError::Unmatched(f));
            }
            visited[n as usize] = true;
            f = other_end(&segments[n as usize], f);
            fwd_segs.push(n);
            fwd_junctions.push(f);
            cur = n;
        }
        let (segs, junctions) = if closed {
            fwd_junctions.pop(); // the closing junction is junctions[0]
            (fwd_segs, fwd_junctions)
        } else {
            // Walk backward from end 0 and prepend.
            let mut back_segs = Vec::new();
            let mut back_junctions = Vec::new();
            let mut cur = start;
            let mut f = s0.ends[0];
            while let Some(n) = next(topo, &map, segments, cur, f)? {
                if visited[n as usize] {
                    return Err(GiaError::Unmatched(f));
                }
                visited[n as usize] = true;
                f = other_end(&segments[n as usize], f);
                back_segs.push(n);
                back_junctions.push(f);
                cur = n;
            }
            back_segs.reverse();
            back_junctions.reverse();
            back_segs.extend(fwd_segs);
            back_junctions.extend(fwd_junctions);
            (back_segs, back_junctions)
        };
        chains.push(track_copies(segments, segs, junctions, closed));
    }
    Ok(chains)
}

/// Follows the two copies along a chain and classifies its ends.
fn track_copies(
    segments: &[Segment],
    segs: Vec<u32>,
    junctions: Vec<Feature>,
    closed: bool,
) -> Chain {
    let n = segs.len();
    let mut side0 = Vec::with_capacity(n);
    let mut side1 = Vec::with_capacity(n);
    let first = &segments[segs[0] as usize];
    side0.push(first.tris[0]);
    side1.push(first.tris[1]);
    // Junction between segs[i - 1] and segs[i]: index i in both layouts (open: junctions[i] for
    // 1..n; closed: junctions[i] for 1..n, and junctions[0] closes).
    for i in 1..n {
        let s = &segments[segs[i] as usize];
        let stay = match junctions[i] {
            Feature::EdgeFace { face, .. } => face,
            Feature::Vertex(_) => unreachable_face(),
        };
        let moved = holder(s, stay);
        if side0[i - 1] == stay {
            side0.push(stay);
            side1.push(moved);
        } else {
            side0.push(moved);
            side1.push(stay);
        }
    }
    let mut swapped = false;
    let mut ends = [None, None];
    if closed {
        if let Feature::EdgeFace { face, .. } = junctions[0] {
            // Copy 0 of the last segment continues into copy 0 of the first one iff they agree
            // on which of them stays in `face`.
            let last_is_face = side0[n - 1] == face;
            let first_is_face = side0[0] == face;
            swapped = last_is_face != first_is_face;
        }
    } else {
        let end_of = |j: usize, seg: usize| -> End {
            match junctions[j] {
                Feature::Vertex(v) => End::Loop(v),
                Feature::EdgeFace { face, .. } => End::Boundary {
                    holder: if side0[seg] == face { 1 } else { 0 },
                },
            }
        };
        ends = [Some(end_of(0, 0)), Some(end_of(n, n - 1))];
    }
    Chain {
        segs,
        junctions,
        sides: [side0, side1],
        closed,
        swapped,
        ends,
    }
}

/// Inner junctions are always edge-through-face: a loop vertex ends a chain.
#[inline]
fn unreachable_face() -> u32 {
    NO_FACE
}
