//! `fold_through_itself`: a sheet folded sharply over a crease, the folded half pushed through
//! the other half in a region that reaches the crease along an interval.
//!
//! B's pushed vertices: row 1, columns `k..=k+3`; row 2, `k-1..=k+4`; row 3, `k..=k+3`
//! (`k = n / 2 - 2`). B's triangles at crease vertices `p_k` and `p_{k+4}` cross A's plane (one
//! corner pushed, one not), so the intersection curve runs from loop vertex `p_k` through A
//! around the pushed region to loop vertex `p_{k+4}`: a world chain between two different loop
//! vertices, an **LL** path (its own partner). Inside region: the pushed B vertices, the crease
//! vertices `p_{k+1}..=p_{k+3}` between the loop vertices, and the A vertices under the pushed
//! part of B.

use super::{crease, Scene};

pub(crate) fn build(n: usize) -> Scene {
    let k = n / 2 - 2;
    crease::build(
        n,
        6,
        6,
        |i, b| match b {
            1 | 3 => (k..=k + 3).contains(&i),
            2 => (k - 1..=k + 4).contains(&i),
            _ => false,
        },
        |_| false,
    )
}
