//! The sharply creased sheet shared by `fold_through_itself`, `crease_eight`, `crease_cross` and
//! `crease_bli`.
//!
//! A sheet of `n` columns; rows `0..nb` are the upper sheet B, row `nb` the crease, rows
//! `nb+1..=nb+na` the lower sheet A; uv `(i, j) / (n - 1)`, cell size `h = 1 / (n - 1)`.
//! A lies flat: `(i h, a h, 0)` for its row `a` (the crease is `a = 0`), `z == 0.0` exactly.
//! B is folded back over A about the crease: B's row `b` (counted from the crease, `b = 1..=nb`)
//! is at `(i h + 0.29 b h, 0.83 b h, z)`, sheared and compressed so that no B row, column or
//! diagonal lies over an A edge line (for `b <= 6`; so no intersection point lies on two
//! edges). Its height is
//! `z = +EPS b h (1 + w / 10)` (`w` a fixed pseudo-random number in `[0, 1)`) except at the
//! vertices in the scene's *pushed* set, where it is `-EPS b h (0.6 + w / 10)`: there B has been
//! pushed through A.
//!
//! B's triangles at a crease vertex `p` hinge on the crease; one whose two other corners have
//! opposite signs crosses A's plane along a segment from `p`: `p` is a loop vertex. With the
//! standard diagonal, crease vertex `p_i` has one such triangle, `(i-1, 1), (i, 1), p_i`; a
//! flipped diagonal in B's quad `i` next to the crease gives `p_i` a second one,
//! `(i, 1), (i+1, 1), p_i`.

use super::sheet::{Builder, Diagonal};
use super::{Role, Scene};

/// The slope of B over A outside the pushed set.
const EPS: f64 = 0.25;

/// The shear of B's rows in x, in cells per row.
const SHEAR: f64 = 0.29;

/// B's row spacing in y, in cells.
const SPACING: f64 = 0.83;

/// Builds the creased sheet. `pushed(i, b)`: whether B's vertex in column `i`, row `b` (from the
/// crease) is below A. `flip(i)`: whether B's quad in column `i` next to the crease uses the
/// flipped diagonal.
pub(crate) fn build(
    n: usize,
    na: usize,
    nb: usize,
    pushed: impl Fn(usize, usize) -> bool,
    flip: impl Fn(usize) -> bool,
) -> Scene {
    let h = 1.0 / (n - 1) as f64;
    let mut bld = Builder::default();
    bld.grid(
        n,
        nb + 1 + na,
        (n - 1) as f64,
        |i, j| {
            if j >= nb {
                [i as f64 * h, (j - nb) as f64 * h, 0.0]
            } else {
                let b = nb - j;
                let w = ((i * 37 + b * 17) % 11) as f64 / 11.0;
                let s = b as f64 * h;
                let z = if pushed(i, b) {
                    -EPS * s * (0.6 + 0.1 * w)
                } else {
                    EPS * s * (1.0 + 0.1 * w)
                };
                [i as f64 * h + SHEAR * s, SPACING * s, z]
            }
        },
        |_, j| match j.cmp(&nb) {
            std::cmp::Ordering::Less => Role::Upper,
            std::cmp::Ordering::Equal => Role::Fold,
            std::cmp::Ordering::Greater => Role::Lower,
        },
        |i, j| {
            if j + 1 == nb && flip(i) {
                Diagonal::Flipped
            } else {
                Diagonal::Standard
            }
        },
    );
    bld.finish()
}
