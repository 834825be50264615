//! A frame's positions as a simulator sends them (f32, x, y, z per vertex) loaded into the mesh:
//! one pass that widens them exactly to f64, checks that they are finite and notes which vertices
//! moved since the last analysed frame; then the exact zero-area check of the triangles that
//! moved. The first stage of an incremental frame in the daemon (see `Analyzer::load`).

use super::broad_phase::Previous;
use crate::mesh::{is_degenerate, Mesh};
use rayon::prelude::*;

/// Vertices per parallel work item (96 KB read, 192 KB written).
const CHUNK: usize = 8192;
/// The exponent bits of an f32: all set for NaN and the infinities.
const EXPONENT: u32 = 0x7f80_0000;

#[inline(always)]
fn non_finite(p: &[f32]) -> u32 {
    u32::from(p[0].to_bits() & EXPONENT == EXPONENT)
        | u32::from(p[1].to_bits() & EXPONENT == EXPONENT)
        | u32::from(p[2].to_bits() & EXPONENT == EXPONENT)
}

#[inline(always)]
fn widen(p: &[f32]) -> [f64; 3] {
    [f64::from(p[0]), f64::from(p[1]), f64::from(p[2])]
}

/// Widens `flat` (3 values per entry of `out`) into `out`.
#[inline(always)]
fn widen_block(flat: &[f32], out: &mut [[f64; 3]]) {
    for (o, &x) in out.as_flattened_mut().iter_mut().zip(flat) {
        *o = f64::from(x);
    }
}

/// What a load pass found.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Scan {
    /// Some value is NaN or infinite.
    pub(crate) bad: bool,
    /// Vertices that moved.
    pub(crate) moved: usize,
}

impl Scan {
    fn join(self, o: Scan) -> Scan {
        Scan {
            bad: self.bad | o.bad,
            moved: self.moved + o.moved,
        }
    }
}

/// One chunk of [`widen_compare`]: `flat` has 3 values per entry of `out` and `moved`.
fn widen_compare_chunk(
    flat: &[f32],
    previous: Option<Previous<'_>>,
    out: &mut [[f64; 3]],
    moved: &mut [bool],
) -> Scan {
    let (mut bad, mut count) = (0u32, 0usize);
    let n = out.len();
    let dst = out.iter_mut().zip(moved.iter_mut());
    match previous {
        Some(Previous::F32(q)) => {
            // Blocks of vertices that did not move, the resting cloth's case, are found with
            // whole-block word compares, and written only if the mesh differs from them (it may
            // hold anything: a failed frame, or another buffer); a block where something moved is
            // written whole. Every loop is branch-free, so that the compiler vectorises it.
            const B: usize = 64;
            let blocks = flat
                .chunks(3 * B)
                .zip(q.chunks(3 * B))
                .zip(out.chunks_mut(B).zip(moved.chunks_mut(B)));
            for ((pb, qb), (ob, mb)) in blocks {
                let (mut diff, mut nf) = (0u32, 0u32);
                for (a, b) in pb.iter().zip(qb) {
                    let (a, b) = (a.to_bits(), b.to_bits());
                    diff |= a ^ b;
                    nf |= u32::from(a & EXPONENT == EXPONENT);
                }
                bad |= nf;
                if diff == 0 {
                    mb.fill(false);
                    let mut stale = 0u64;
                    for (p, o) in pb.iter().zip(ob.as_flattened()) {
                        stale |= o.to_bits() ^ f64::from(*p).to_bits();
                    }
                    if stale != 0 {
                        widen_block(pb, ob);
                    }
                    continue;
                }
                for ((p, q), m) in pb
                    .chunks_exact(3)
                    .zip(qb.chunks_exact(3))
                    .zip(mb.iter_mut())
                {
                    *m = (p[0].to_bits() != q[0].to_bits())
                        | (p[1].to_bits() != q[1].to_bits())
                        | (p[2].to_bits() != q[2].to_bits());
                    count += usize::from(*m);
                }
                widen_block(pb, ob);
            }
        }
        Some(Previous::F64(q)) => {
            for ((p, q), (o, m)) in flat.chunks_exact(3).zip(q).zip(dst) {
                bad |= non_finite(p);
                let w = widen(p);
                *m = w.map(f64::to_bits) != q.map(f64::to_bits);
                count += usize::from(*m);
                *o = w;
            }
        }
        None => {
            for (p, (o, m)) in flat.chunks_exact(3).zip(dst) {
                bad |= non_finite(p);
                *m = true;
                *o = widen(p);
            }
            count = n;
        }
    }
    Scan {
        bad: bad != 0,
        moved: count,
    }
}

/// Widens `flat` (3 values per entry of `out`) into `out` exactly and sets `moved[v]` where
/// vertex `v` differs bitwise from `previous` (every vertex without it). Only the entries of
/// `out` that differ from the frame are written. With `parallel`, large frames are split over the
/// rayon pool.
pub(crate) fn widen_compare(
    flat: &[f32],
    previous: Option<Previous<'_>>,
    out: &mut [[f64; 3]],
    moved: &mut [bool],
    parallel: bool,
) -> Scan {
    debug_assert_eq!(flat.len(), 3 * out.len());
    debug_assert_eq!(out.len(), moved.len());
    let previous = previous.filter(|p| p.len() == out.len());
    if !parallel || out.len() < 4 * CHUNK || rayon::current_num_threads() < 2 {
        return widen_compare_chunk(flat, previous, out, moved);
    }
    out.par_chunks_mut(CHUNK)
        .zip(moved.par_chunks_mut(CHUNK))
        .zip(flat.par_chunks(3 * CHUNK))
        .enumerate()
        .map(|(c, ((o, m), f))| {
            let range = c * CHUNK..c * CHUNK + o.len();
            widen_compare_chunk(f, previous.map(|p| p.slice(range)), o, m)
        })
        .reduce(Scan::default, Scan::join)
}

/// The first triangle (of those flagged in `moved`, when given) whose corners are collinear or
/// repeated (decided exactly), in triangle order.
pub(crate) fn first_degenerate(mesh: &Mesh, moved: Option<&[bool]>) -> Option<usize> {
    let p = &mesh.positions;
    let degenerate = |t: usize| {
        let [a, b, c] = mesh.triangles[t];
        is_degenerate(&[p[a as usize], p[b as usize], p[c as usize]])
    };
    match moved {
        Some(m) => (0..mesh.triangles.len()).find(|&t| m[t] && degenerate(t)),
        None => (0..mesh.triangles.len()).find(|&t| degenerate(t)),
    }
}

/// Narrows `positions` (each an f32 widened exactly) back into `wire` (3 values a vertex), all of
/// them, or only where `moved` is set.
pub(crate) fn store_f32(positions: &[[f64; 3]], moved: Option<&[bool]>, wire: &mut Vec<f32>) {
    match moved {
        Some(moved) if wire.len() == 3 * positions.len() && moved.len() == positions.len() => {
            for ((w, p), _) in wire
                .chunks_exact_mut(3)
                .zip(positions)
                .zip(moved)
                .filter(|(_, &m)| m)
            {
                w.copy_from_slice(&p.map(|x| x as f32));
            }
        }
        _ => {
            wire.clear();
            wire.extend(positions.iter().flat_map(|p| p.map(|x| x as f32)));
        }
    }
}
