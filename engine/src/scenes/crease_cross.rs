//! `crease_cross`: as `crease_eight`, but the folded half is only three rows wide, so the pushed
//! region touches the crease at one vertex and the folded half's free edge.
//!
//! B's pushed vertices: row 1, column `k`; rows 2 and 3 (row 3 is B's free edge), columns
//! `k-1..=k+1` (`k = n / 2`), flipped diagonal in B's quad `k` at the crease. Two world chains
//! leave loop vertex `p_k` and end where B's free edge passes through A: two BLI halves sharing
//! a loop vertex, a **CROSS**, split at `p_k` into a **BB/II pair** (`split_from` CROSS): BB on
//! B (from its free edge through `p_k` back to it), II on A. Inside region of the BB path: the
//! pushed B vertices; the II path has its partner's.

use super::{crease, Scene};

pub(crate) fn build(n: usize) -> Scene {
    let k = n / 2;
    crease::build(
        n,
        6,
        3,
        |i, b| match b {
            1 => i == k,
            2 | 3 => (k - 1..=k + 1).contains(&i),
            _ => false,
        },
        |i| i == k,
    )
}
