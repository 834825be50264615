//! `crease_bli`: a sheet folded sharply over a crease whose folded half went over the base on
//! one side and under it on the other (a napkin folded in half with one corner of the top layer
//! tucked through the bottom one).
//!
//! B's pushed vertices: columns `0..=3` of every row (`b = 1..=6`; B's left side edge is column
//! 0, its free edge row 6). There B lies under A, hinged at the crease, which by itself is no
//! intersection (B is folded under A there). Between columns 3 and 4, B passes from under A to
//! over it: the crossing runs from crease vertex `p_4`, whose B triangle
//! `(3, 1), (4, 1), p_4` has one corner under A and one over it (a loop vertex), to B's free
//! edge, where the edge from column 3 to 4 passes through A. One world chain from a loop vertex
//! to the boundary: a **BLI** path, its own partner (the B copy from the free edge to `p_4`,
//! then the A copy under it).
//!
//! Inside region (the paper's disc around the loop vertex, just large enough to hold one path
//! end, cut by the path; the smaller side): the pushed B vertices, the crease vertices
//! `p_0..=p_3` and the A vertices under the pushed part of B, as far as the disc reaches. The
//! tucked part is the smaller side for every size of at least 10 (4 of the `n` columns).
//!
//! It came in when the double-wound `cone` of earlier versions, which cannot be untangled within
//! the resolve bounds, was dropped (see the README, "The cone scene, and why it is wound 400
//! degrees, not twice").

use super::{crease, Scene};

/// B's columns `0..=TUCKED` are under A.
pub(crate) const TUCKED: usize = 3;

pub(crate) fn build(n: usize) -> Scene {
    crease::build(n, 6, 6, |i, b| b >= 1 && i <= TUCKED, |_| false)
}
