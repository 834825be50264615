//! The correction and the relaxation of one iteration: moving the vertices by the response,
//! choosing how freely each takes part in the relaxation, and the relaxation itself.

use super::ResolveSettings;
use crate::gia::{Analysis, PathKind};
use crate::mesh::Topology;
use crate::response::{Response, BOUNDARY_PUSH};
use crate::vec3::Vec3;

/// How far one iteration's correction moves a vertex, in world units, and how freely the moved
/// vertices then relax.
#[derive(Clone, Copy, Debug)]
pub(super) struct MoveLimits {
    /// A vertex that moves at all moves at least this far.
    pub min_move: f64,
    /// Force-driven moves are capped at this.
    pub max_step: f64,
    /// The relaxation mobility of a moved vertex.
    pub moved_mobility: f64,
}

/// Per-vertex records the correction keeps across iterations.
pub(super) struct MoveMarks<'a> {
    /// How freely each vertex takes part in this iteration's relaxation.
    pub mobility: &'a mut [f64],
    /// Moved by some iteration's correction.
    pub ever_moved: &'a mut [bool],
    /// Moved or flagged by some iteration.
    pub involved: &'a mut [bool],
}

/// Moves the vertices by the response; sets each vertex's relaxation mobility; returns the
/// largest move.
pub(super) fn apply_correction(
    x: &mut [[f64; 3]],
    resp: &Response,
    mode: super::Mode,
    s: &ResolveSettings,
    limits: MoveLimits,
    marks: MoveMarks<'_>,
) -> f64 {
    let gain = |stiffness: f64| {
        if stiffness > 0.0 {
            s.force_step / stiffness
        } else {
            0.0
        }
    };
    let (force_gain, push_gain) = (
        gain(s.response.stiffness),
        gain(s.response.boundary_stiffness),
    );
    let MoveLimits {
        min_move,
        max_step,
        moved_mobility,
    } = limits;
    // Force-driven moves are capped at `max_step`; direct-separation displacements are not
    // (they are the paper's one-step separation).
    let cap = |d: [f64; 3]| {
        let m = norm(d);
        if m > max_step {
            d.map(|c| c * max_step / m)
        } else {
            d
        }
    };
    let mut max_move = 0.0f64;
    for (v, p) in x.iter_mut().enumerate() {
        let f = resp.forces[v].map(f64::from);
        let flags = resp.flags[v];
        let mut d = match mode {
            super::Mode::Forces => cap(f.map(|c| c * force_gain)),
            super::Mode::Displace if flags & BOUNDARY_PUSH != 0 => {
                let d = resp.displacements[v].map(f64::from);
                let push = cap(f.map(|c| c * push_gain));
                [0, 1, 2].map(|k| d[k] + push[k])
            }
            super::Mode::Displace => resp.displacements[v].map(f64::from),
        };
        let mut m = norm(d);
        if m > 0.0 && m < min_move {
            d = d.map(|c| c * min_move / m);
            m = min_move;
        }
        for k in 0..3 {
            p[k] += d[k];
        }
        max_move = max_move.max(m);
        marks.ever_moved[v] |= m > 0.0;
        marks.involved[v] |= m > 0.0 || flags != 0;
        marks.mobility[v] = if m > 0.0 {
            moved_mobility
        } else if flags != 0 {
            1.0
        } else {
            s.far_mobility
        };
    }
    max_move
}

/// The loose pieces of an iteration, by component: a piece (connected component) whose every
/// path is a BI whose partner lies on another piece. Two such pieces are slotted into each
/// other and nothing else holds them: the cheapest way out, by far, moves each as a whole.
pub(super) fn loose_pieces(analysis: &Analysis, topo: &Topology) -> Vec<bool> {
    let nc = topo.component_count;
    let (mut slotted, mut other) = (vec![false; nc], vec![false; nc]);
    let piece = |p: &crate::gia::Path| {
        p.segment_tris
            .first()
            .map(|&t| topo.tri_component[t as usize] as usize)
    };
    for p in &analysis.paths {
        let Some(c) = piece(p) else { continue };
        let partner = analysis.paths.get(p.partner).and_then(piece);
        if p.kind == PathKind::BI && partner.is_some_and(|pc| pc != c) {
            slotted[c] = true;
        } else {
            other[c] = true;
        }
    }
    slotted.iter().zip(&other).map(|(&s, &o)| s && !o).collect()
}

/// Moves every loose piece (see [`loose_pieces`]) the share `share` of the correction as a
/// whole (`x` corrected, `before` the positions before the correction): each of its vertices
/// moves `share` times the mean of the correction's moves on the piece plus `1 - share` times
/// its own. The boundary push then carries the piece out of the slot in part, instead of only
/// bending the cloth near the slot (which stretches it in proportion to the slot's depth).
pub(super) fn move_loose_pieces(
    x: &mut [[f64; 3]],
    before: &[[f64; 3]],
    topo: &Topology,
    loose: &[bool],
    share: f64,
    ever_moved: &mut [bool],
) {
    let nc = loose.len();
    let mut sum = vec![[0.0f64; 3]; nc];
    let mut count = vec![0usize; nc];
    let piece_of = |v: usize| {
        topo.vertex_tris(v as u32)
            .first()
            .map(|&t| topo.tri_component[t as usize] as usize)
    };
    for (v, (p, q)) in x.iter().zip(before).enumerate() {
        let Some(c) = piece_of(v).filter(|&c| loose[c]) else {
            continue;
        };
        if p != q {
            for k in 0..3 {
                sum[c][k] += p[k] - q[k];
            }
            count[c] += 1;
        }
    }
    for (v, (p, q)) in x.iter_mut().zip(before).enumerate() {
        let Some(c) = piece_of(v).filter(|&c| loose[c] && count[c] > 0) else {
            continue;
        };
        for k in 0..3 {
            p[k] = q[k] + share * sum[c][k] / count[c] as f64 + (1.0 - share) * (p[k] - q[k]);
        }
        ever_moved[v] = true;
    }
}

fn norm(d: [f64; 3]) -> f64 {
    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
}

/// Scratch of [`spread_mobility`].
#[derive(Default)]
pub(super) struct RingScratch {
    seen: Vec<bool>,
    ring: Vec<u32>,
    next: Vec<u32>,
}

/// Makes the `relax_rings` edge rings around the corrected and flagged vertices mobile, falling
/// off with the ring, so the cloth around a correction follows it instead of the correction
/// tearing it, while cloth farther away stays put.
pub(super) fn spread_mobility(
    topo: &Topology,
    mobility: &mut [f64],
    far_mobility: f64,
    rings: u32,
    r: &mut RingScratch,
) {
    let n = mobility.len();
    r.seen.clear();
    r.seen.resize(n, false);
    r.ring.clear();
    for (v, &m) in mobility.iter().enumerate() {
        if m != far_mobility {
            r.seen[v] = true;
            r.ring.push(v as u32);
        }
    }
    for k in 0..rings {
        // Mobility falls off linearly from 1 next to the correction to `far_mobility`.
        let t = (k + 1) as f64 / (rings + 1) as f64;
        let m = 1.0 + t * (far_mobility - 1.0);
        r.next.clear();
        for &v in &r.ring {
            for &e in topo.vertex_edges(v) {
                let w = topo.other_vertex(e, v) as usize;
                if !r.seen[w] {
                    r.seen[w] = true;
                    mobility[w] = m;
                    r.next.push(w as u32);
                }
            }
        }
        std::mem::swap(&mut r.ring, &mut r.next);
    }
}

/// Gauss-Seidel passes over the edges toward their rest lengths, weighted by mobility.
pub(super) fn relax(
    x: &mut [[f64; 3]],
    topo: &Topology,
    rest: &[f64],
    mobility: &[f64],
    passes: u32,
) {
    for _ in 0..passes {
        for (e, &[a, b]) in topo.edges.iter().enumerate() {
            let (a, b) = (a as usize, b as usize);
            let (wa, wb) = (mobility[a], mobility[b]);
            let w = wa + wb;
            if w <= 0.0 {
                continue;
            }
            let d = [x[b][0] - x[a][0], x[b][1] - x[a][1], x[b][2] - x[a][2]];
            let len = norm(d);
            if !(len > 0.0 && len.is_finite()) {
                continue;
            }
            let c = (len - rest[e]) / len;
            for k in 0..3 {
                x[a][k] += wa / w * c * d[k];
                x[b][k] -= wb / w * c * d[k];
            }
        }
    }
}

/// Sum of squared relative edge-length changes against `rest`.
pub(super) fn edge_error(x: &[[f64; 3]], topo: &Topology, rest: &[f64]) -> f64 {
    topo.edges
        .iter()
        .zip(rest)
        .filter(|(_, &r)| r > 0.0)
        .map(|(&[a, b], &r)| ((Vec3(x[a as usize]).dist(Vec3(x[b as usize])) - r) / r).powi(2))
        .sum()
}
