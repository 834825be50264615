//! The U-folded sheet shared by `folded_flap_through`, `flap_edge_dip` and `tangled_sheet`.
//!
//! A square sheet of `n x n` vertices, uv `(i, j) / (n - 1)`, cell size `h = 1 / (n - 1)`. Rows
//! `0..=jb` are the flat base: `(i h, j h, 0)` with `z == 0.0` exactly. Rows `jb..=jf` are a
//! round U-fold of radius `RHO`; rows `jf..n` are the flap, going back over the base at height
//! `2 RHO`, with bumps that push it down (each bump `D b(|p - c| / R)`, `b(t) = (1 - t^2)^2`).
//!
//! The flap is offset from the base so that no layer's edge lies over the other's: across the
//! fold the sheet is sheared by `0.37 h` in x, and the flap's rows fall half-way between the
//! base's rows. So the curve where the flap pierces the base meets no two edges at one point,
//! and every bump with a depth over `2 RHO` pierces the base in one generic closed curve (or,
//! centred on the flap's free edge, in a curve from the free edge back to it).

use super::sheet::{Builder, Diagonal};
use super::{Role, Scene};
use std::f64::consts::PI;

/// Radius of the U-fold (world units; the sheet is 1 wide).
pub(crate) const RHO: f64 = 0.04;

/// A bump pushing the flap down: centre `(x, y)` in world xy, radius, depth.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Bump {
    pub x: f64,
    pub y: f64,
    pub radius: f64,
    pub depth: f64,
}

/// Where the rows of a U-folded `n x n` sheet are.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Layout {
    pub h: f64,
    /// Last base row.
    pub jb: usize,
    /// First flap row.
    pub jf: usize,
    /// World y of the base's last row.
    pub y_base_end: f64,
    /// World y of the flap's first row.
    pub y_flap_start: f64,
    /// World y of the flap's free edge (its last row).
    pub y_free: f64,
    /// The shear of the flap in x.
    pub dx: f64,
}

impl Layout {
    pub(crate) fn new(n: usize) -> Self {
        let h = 1.0 / (n - 1) as f64;
        let jb = (n - 1) / 2;
        let nf = ((PI * RHO / h).ceil() as usize).max(3);
        let jf = jb + nf;
        let y_base_end = jb as f64 * h;
        let y_flap_start = y_base_end + 0.5 * h;
        let y_free = y_flap_start - (n - 1 - jf) as f64 * h;
        Layout {
            h,
            jb,
            jf,
            y_base_end,
            y_flap_start,
            y_free,
            dx: 0.37 * h,
        }
    }

    /// Height of the flap from its free edge to its first row.
    pub(crate) fn flap_height(&self) -> f64 {
        self.y_flap_start - self.y_free
    }
}

/// Builds the U-folded sheet with the given bumps on its flap.
pub(crate) fn build(n: usize, bumps: &[Bump]) -> Scene {
    let l = Layout::new(n);
    debug_assert!(l.y_free > 0.0, "the flap must end over the base");
    let mut b = Builder::default();
    b.grid(
        n,
        n,
        (n - 1) as f64,
        |i, j| {
            let x = i as f64 * l.h;
            if j <= l.jb {
                [x, j as f64 * l.h, 0.0]
            } else if j < l.jf {
                let tau = (j - l.jb) as f64 / (l.jf - l.jb) as f64;
                let a = PI * tau;
                [
                    x + l.dx * tau,
                    l.y_base_end + RHO * a.sin() + 0.5 * l.h * tau,
                    RHO * (1.0 - a.cos()),
                ]
            } else {
                let x = x + l.dx;
                let y = l.y_flap_start - (j - l.jf) as f64 * l.h;
                let push: f64 = bumps
                    .iter()
                    .map(|bu| {
                        let t2 =
                            ((x - bu.x).powi(2) + (y - bu.y).powi(2)) / (bu.radius * bu.radius);
                        if t2 < 1.0 {
                            bu.depth * (1.0 - t2) * (1.0 - t2)
                        } else {
                            0.0
                        }
                    })
                    .sum();
                [x, y, 2.0 * RHO - push]
            }
        },
        |_, j| {
            if j <= l.jb {
                Role::Lower
            } else if j < l.jf {
                Role::Fold
            } else {
                Role::Upper
            }
        },
        |_, _| Diagonal::Standard,
    );
    b.finish()
}

/// A bump of depth `4 RHO` (the flap goes as far below the base as it was above it).
pub(crate) fn bump(x: f64, y: f64, radius: f64) -> Bump {
    Bump {
        x,
        y,
        radius,
        depth: 4.0 * RHO,
    }
}
