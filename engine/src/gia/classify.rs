//! Classification: the parameter-domain paths of each world chain, their kinds, splits and
//! partners (the world-chain table of Wicke, Lanker and Gross, "Untangling Cloth With
//! Boundaries").
//!
//! | world chain                                   | paths                                   |
//! |-----------------------------------------------|-----------------------------------------|
//! | closed                                        | CLOSED pair (its copies)                |
//! | closed, copies exchange after a turn          | one CLOSED path, its own partner        |
//! | both ends at the same loop vertex             | EIGHT, split into a CLOSED pair         |
//! | ends at two loop vertices                     | LL, its own partner                     |
//! | a loop vertex and a boundary end              | BLI, its own partner                    |
//! | two boundary ends, same copy on the boundary  | BB / II                                 |
//! | two boundary ends, different copies           | BI / BI                                 |
//!
//! **Loop vertices shared by several chains.** A path reverses at a loop vertex: each chain's two
//! copies join there, so every chain above is followed on its own. The one exception is the
//! paper's CROSS: where exactly two BLI chains end at the same loop vertex, they are the two BLI
//! halves of one CROSS path, which is split at the loop vertex into a BB/II pair: the copies that
//! are on the boundary at the far ends join through the vertex into the BB path, the other two
//! into the II path. Three or more chains at one loop vertex are kept as they are.
//!
//! BLB, BLLB and BB/BI need an edge meeting an edge; under symbolic perturbation that never
//! happens, so they are not produced (the kinds exist for completeness).

use super::chains::{Chain, End};
use super::{Feature, Path, PathKind, PathPoint, Segment, SplitFrom};
use crate::mesh::{Mesh, Topology};
use crate::vec3::Vec3;
use rustc_hash::FxHashMap;

/// One copy of a chain (or of part of one) as a point sequence on one side.
struct Copy {
    points: Vec<PathPoint>,
    segments: Vec<u32>,
    segment_tris: Vec<u32>,
}

impl Copy {
    fn reversed(mut self) -> Copy {
        self.points.reverse();
        self.segments.reverse();
        self.segment_tris.reverse();
        self
    }
    /// Appends `other`, whose first point is this copy's last.
    fn join(mut self, other: Copy) -> Copy {
        self.points.extend_from_slice(&other.points[1..]);
        self.segments.extend(other.segments);
        self.segment_tris.extend(other.segment_tris);
        self
    }
}

/// Builds the copy `s` of a chain, in chain order.
fn copy_of(mesh: &Mesh, topo: &Topology, segments: &[Segment], chain: &Chain, s: usize) -> Copy {
    let n = chain.segs.len();
    let sides = &chain.sides[s];
    let npts = chain.junctions.len();
    let points = (0..npts)
        .map(|j| {
            let tri = if chain.closed {
                sides[j % n]
            } else {
                sides[j.min(n - 1)]
            };
            let feature = chain.junctions[j];
            let world = world_of(segments, chain, j, feature);
            PathPoint {
                feature,
                world,
                uv: point_uv(mesh, topo, tri, feature, world),
                tri,
            }
        })
        .collect();
    Copy {
        points,
        segments: chain.segs.clone(),
        segment_tris: sides.clone(),
    }
}

/// The world position of junction `j`, read off a segment that has it as an end.
fn world_of(segments: &[Segment], chain: &Chain, j: usize, f: Feature) -> [f64; 3] {
    let n = chain.segs.len();
    let seg = &segments[chain.segs[j.min(n - 1)] as usize];
    if seg.ends[0] == f {
        seg.points[0]
    } else {
        seg.points[1]
    }
}

/// The parameter-domain position of a path point in triangle `tri`'s uvs.
fn point_uv(mesh: &Mesh, topo: &Topology, tri: u32, f: Feature, x: [f64; 3]) -> [f64; 2] {
    let t = tri as usize;
    let vs = mesh.triangles[t];
    let uvs = mesh.triangle_uvs(t);
    let corner = |v: u32| vs.iter().position(|&w| w == v);
    match f {
        Feature::Vertex(v) => corner(v).map(|k| uvs[k]).unwrap_or(uvs[0]),
        Feature::EdgeFace { edge, face } if face != tri => {
            let [p, q] = topo.edges[edge as usize];
            let (Some(kp), Some(kq)) = (corner(p), corner(q)) else {
                return uvs[0];
            };
            let (pp, pq) = (mesh.positions[p as usize], mesh.positions[q as usize]);
            let d = Vec3(pq) - Vec3(pp);
            let lam = ((Vec3(x) - Vec3(pp)).dot(d) / d.dot(d)).clamp(0.0, 1.0);
            let lam = if lam.is_finite() { lam } else { 0.5 };
            lerp2(uvs[kp], uvs[kq], lam)
        }
        Feature::EdgeFace { .. } => {
            let [a, b, c] = mesh.triangle_points(t);
            let w = barycentric(a, b, c, x);
            [
                w[0] * uvs[0][0] + w[1] * uvs[1][0] + w[2] * uvs[2][0],
                w[0] * uvs[0][1] + w[1] * uvs[1][1] + w[2] * uvs[2][1],
            ]
        }
    }
}

fn lerp2(a: [f64; 2], b: [f64; 2], t: f64) -> [f64; 2] {
    [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
}

/// Barycentric coordinates of `x` projected onto the plane of `a, b, c`.
pub(crate) fn barycentric(a: [f64; 3], b: [f64; 3], c: [f64; 3], x: [f64; 3]) -> [f64; 3] {
    let (a, b, c, x) = (Vec3(a), Vec3(b), Vec3(c), Vec3(x));
    let (v0, v1, v2) = (b - a, c - a, x - a);
    let (d00, d01, d11) = (v0.dot(v0), v0.dot(v1), v1.dot(v1));
    let (d20, d21) = (v2.dot(v0), v2.dot(v1));
    let den = d00 * d11 - d01 * d01;
    if den == 0.0 || !den.is_finite() {
        return [1.0 / 3.0; 3];
    }
    let v = (d11 * d20 - d01 * d21) / den;
    let w = (d00 * d21 - d01 * d20) / den;
    [1.0 - v - w, v, w]
}

/// A path under construction (ids assigned at the end).
struct Draft {
    kind: PathKind,
    split_from: Option<SplitFrom>,
    closed: bool,
    copy: Copy,
    /// Offset of the partner draft relative to this one in the output (0 = itself).
    partner: isize,
    partner_point: Vec<u32>,
    loop_vertices: Vec<u32>,
    boundary_ends: u8,
}

/// The parameter-domain paths of all chains.
pub(crate) fn classify(
    mesh: &Mesh,
    topo: &Topology,
    segments: &[Segment],
    chains: &[Chain],
) -> Vec<Path> {
    // CROSS detection: BLI chains grouped by their loop vertex.
    let mut bli_at: FxHashMap<u32, Vec<usize>> = FxHashMap::default();
    for (i, c) in chains.iter().enumerate() {
        if let Some((v, _)) = bli_shape(c) {
            bli_at.entry(v).or_default().push(i);
        }
    }
    let mut cross_done = vec![false; chains.len()];
    let mut drafts: Vec<Draft> = Vec::new();
    for (i, chain) in chains.iter().enumerate() {
        if cross_done[i] {
            continue;
        }
        if let Some((v, _)) = bli_shape(chain) {
            let group = &bli_at[&v];
            if group.len() == 2 {
                let j = if group[0] == i { group[1] } else { group[0] };
                cross_done[i] = true;
                cross_done[j] = true;
                cross(mesh, topo, segments, chain, &chains[j], v, &mut drafts);
                continue;
            }
        }
        one_chain(mesh, topo, segments, chain, &mut drafts);
    }
    drafts
        .into_iter()
        .enumerate()
        .map(|(id, d)| Path {
            id,
            kind: d.kind,
            partner: (id as isize + d.partner) as usize,
            split_from: d.split_from,
            closed: d.closed,
            points: d.copy.points,
            partner_point: d.partner_point,
            segments: d.copy.segments,
            segment_tris: d.copy.segment_tris,
            loop_vertices: d.loop_vertices,
            boundary_ends: d.boundary_ends,
            inside_vertices: Vec::new(),
        })
        .collect()
}

/// For a chain with one loop-vertex end and one boundary end: the vertex and which end (0 or 1)
/// is the loop end.
fn bli_shape(c: &Chain) -> Option<(u32, usize)> {
    match c.ends {
        [Some(End::Loop(v)), Some(End::Boundary { .. })] => Some((v, 0)),
        [Some(End::Boundary { .. }), Some(End::Loop(v))] => Some((v, 1)),
        _ => None,
    }
}

fn identity(n: usize) -> Vec<u32> {
    (0..n as u32).collect()
}

/// A pair of partner drafts with point `i` corresponding to point `i`.
fn push_pair(
    drafts: &mut Vec<Draft>,
    kinds: [PathKind; 2],
    copies: [Copy; 2],
    closed: bool,
    split: Option<SplitFrom>,
    loops: Vec<u32>,
    bends: [u8; 2],
) {
    let [c0, c1] = copies;
    let (n0, n1) = (c0.points.len(), c1.points.len());
    drafts.push(Draft {
        kind: kinds[0],
        split_from: split,
        closed,
        copy: c0,
        partner: 1,
        partner_point: identity(n0),
        loop_vertices: loops.clone(),
        boundary_ends: bends[0],
    });
    drafts.push(Draft {
        kind: kinds[1],
        split_from: split,
        closed,
        copy: c1,
        partner: -1,
        partner_point: identity(n1),
        loop_vertices: loops,
        boundary_ends: bends[1],
    });
}

fn one_chain(
    mesh: &Mesh,
    topo: &Topology,
    segments: &[Segment],
    chain: &Chain,
    drafts: &mut Vec<Draft>,
) {
    let c0 = copy_of(mesh, topo, segments, chain, 0);
    let c1 = copy_of(mesh, topo, segments, chain, 1);
    if chain.closed {
        if chain.swapped {
            // One closed path through both copies; point i and i + n are the same world point.
            let n = c0.points.len();
            let mut c = c0;
            c.points.extend(c1.points);
            c.segments.extend(c1.segments);
            c.segment_tris.extend(c1.segment_tris);
            let pp = (0..2 * n).map(|i| ((i + n) % (2 * n)) as u32).collect();
            drafts.push(Draft {
                kind: PathKind::Closed,
                split_from: None,
                closed: true,
                copy: c,
                partner: 0,
                partner_point: pp,
                loop_vertices: vec![],
                boundary_ends: 0,
            });
        } else {
            push_pair(
                drafts,
                [PathKind::Closed; 2],
                [c0, c1],
                true,
                None,
                vec![],
                [0, 0],
            );
        }
        return;
    }
    match (chain.ends[0], chain.ends[1]) {
        (Some(End::Loop(a)), Some(End::Loop(b))) if a == b => {
            // EIGHT: each copy is a closed loop through the vertex; split into a CLOSED pair.
            let drop_last = |mut c: Copy| {
                c.points.pop();
                c
            };
            push_pair(
                drafts,
                [PathKind::Closed; 2],
                [drop_last(c0), drop_last(c1)],
                true,
                Some(SplitFrom::Eight),
                vec![a],
                [0, 0],
            );
        }
        (Some(End::Loop(a)), Some(End::Loop(b))) => {
            // LL: out along copy 0 from a to b, back along copy 1; closed, its own partner.
            let n = c0.points.len() - 1; // segments
            let mut c = c0.join(c1.reversed());
            c.points.pop(); // back at a
            let pp = (0..2 * n).map(|i| ((2 * n - i) % (2 * n)) as u32).collect();
            drafts.push(Draft {
                kind: PathKind::LL,
                split_from: None,
                closed: true,
                copy: c,
                partner: 0,
                partner_point: pp,
                loop_vertices: vec![a, b],
                boundary_ends: 0,
            });
        }
        (Some(End::Loop(v)), Some(End::Boundary { holder })) => {
            push_bli(drafts, v, holder, c0.reversed(), c1.reversed());
        }
        (Some(End::Boundary { holder }), Some(End::Loop(v))) => {
            push_bli(drafts, v, holder, c0, c1);
        }
        (Some(End::Boundary { holder: h0 }), Some(End::Boundary { holder: h1 })) => {
            if h0 == h1 {
                let (bb, ii) = if h0 == 0 { (c0, c1) } else { (c1, c0) };
                push_pair(
                    drafts,
                    [PathKind::BB, PathKind::II],
                    [bb, ii],
                    false,
                    None,
                    vec![],
                    [2, 0],
                );
            } else {
                push_pair(
                    drafts,
                    [PathKind::BI, PathKind::BI],
                    [c0, c1],
                    false,
                    None,
                    vec![],
                    [1, 1],
                );
            }
        }
        _ => {}
    }
}

/// BLI: from the boundary along the copy on the boundary to the loop vertex `v`, back along the
/// other copy to the inside end. `c0`, `c1` run from the boundary end to `v`.
fn push_bli(drafts: &mut Vec<Draft>, v: u32, holder: u8, c0: Copy, c1: Copy) {
    let (bc, ic) = if holder == 0 { (c0, c1) } else { (c1, c0) };
    let n = bc.points.len() - 1;
    let c = bc.join(ic.reversed());
    let pp = (0..=2 * n).map(|i| (2 * n - i) as u32).collect();
    drafts.push(Draft {
        kind: PathKind::BLI,
        split_from: None,
        closed: false,
        copy: c,
        partner: 0,
        partner_point: pp,
        loop_vertices: vec![v],
        boundary_ends: 1,
    });
}

/// CROSS: two BLI chains at loop vertex `v`, split into a BB/II pair.
fn cross(
    mesh: &Mesh,
    topo: &Topology,
    segments: &[Segment],
    a: &Chain,
    b: &Chain,
    v: u32,
    drafts: &mut Vec<Draft>,
) {
    // Orient both chains boundary -> v and split each into (boundary copy, inside copy).
    let halves = |c: &Chain| -> (Copy, Copy) {
        let (c0, c1) = (
            copy_of(mesh, topo, segments, c, 0),
            copy_of(mesh, topo, segments, c, 1),
        );
        let (holder, c0, c1) = match c.ends {
            [Some(End::Loop(_)), Some(End::Boundary { holder })] => {
                (holder, c0.reversed(), c1.reversed())
            }
            [Some(End::Boundary { holder }), Some(End::Loop(_))] => (holder, c0, c1),
            _ => (0, c0, c1),
        };
        if holder == 0 {
            (c0, c1)
        } else {
            (c1, c0)
        }
    };
    let (ab, ai) = halves(a);
    let (bb, bi) = halves(b);
    let bb_path = ab.join(bb.reversed());
    let ii_path = ai.join(bi.reversed());
    push_pair(
        drafts,
        [PathKind::BB, PathKind::II],
        [bb_path, ii_path],
        false,
        Some(SplitFrom::Cross),
        vec![v],
        [2, 0],
    );
}
