//! `crease_eight`: a sheet folded sharply over a crease, the folded half pushed through the
//! other half in a region that touches the crease at one vertex.
//!
//! B's pushed vertices: row 1, column `k`; rows 2 and 3, columns `k-1..=k+1` (`k = n / 2`).
//! B's quad in column `k` next to the crease has the flipped diagonal, so crease vertex `p_k`
//! has two B triangles that cross A's plane: the intersection curve leaves loop vertex `p_k`,
//! goes around the pushed region and returns to `p_k`. A closed world chain through one loop
//! vertex: an **EIGHT**, split at `p_k` into a **CLOSED pair** (`split_from` EIGHT). Inside
//! regions: on B the pushed vertices, on A the vertices under the pushed part of B.

use super::{crease, Scene};

pub(crate) fn build(n: usize) -> Scene {
    let k = n / 2;
    crease::build(
        n,
        6,
        6,
        |i, b| match b {
            1 => i == k,
            2 | 3 => (k - 1..=k + 1).contains(&i),
            _ => false,
        },
        |i| i == k,
    )
}
