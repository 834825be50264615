//! Deliberately degenerate scenes, with exact (integer and dyadic) coordinates.
//!
//! - `flat_floor`: an `n x n` grid in the plane `z = 0`, every coordinate an integer: all
//!   neighbouring triangles are exactly coplanar. Expected: no intersection at all.
//! - `two_layers_same_grid`: two separate layers over the same integer xy grid. Layer 1 is flat
//!   (`z = 0`); layer 2 is the saddle `z = (i - c)(j - c) / 8`, exactly zero along grid row `c`
//!   and grid column `c`, where its vertices and edges coincide exactly with layer 1's. Its
//!   triangles meet layer 1's edge on edge and vertex on vertex along two crossing grid lines.
//!   The answer depends on the analysis's tie-breaking rule; what must hold is that it does not
//!   fail and its paths are consistent (every path closed or ending on the boundary or at loop
//!   vertices, partners mutual, every segment used once by each copy).

use super::sheet::{Builder, Diagonal};
use super::{Role, Scene};

pub(crate) fn flat_floor(n: usize) -> Scene {
    let mut b = Builder::default();
    b.grid(
        n,
        n,
        (n - 1) as f64,
        |i, j| [i as f64, j as f64, 0.0],
        |_, _| Role::Other,
        |_, _| Diagonal::Standard,
    );
    b.finish()
}

pub(crate) fn two_layers_same_grid(n: usize) -> Scene {
    let c = (n / 2) as f64;
    let mut b = Builder::default();
    b.grid(
        n,
        n,
        (n - 1) as f64,
        |i, j| [i as f64, j as f64, 0.0],
        |_, _| Role::Other,
        |_, _| Diagonal::Standard,
    );
    b.grid(
        n,
        n,
        (n - 1) as f64,
        |i, j| {
            let (x, y) = (i as f64, j as f64);
            [x, y, (x - c) * (y - c) / 8.0]
        },
        |_, _| Role::Other,
        |_, _| Diagonal::Standard,
    );
    b.finish()
}
