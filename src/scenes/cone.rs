//! `cone`: a disc around a centre vertex wound twice around into a cone, so that it overlaps
//! itself everywhere, with a slope that varies around the cone so that the two sheets cross.
//!
//! The disc has `size - 1` rings and `3 size - 2` spokes (an odd count, so the sheets' spokes
//! interleave). Disc point `(r, theta)` (`r` in `[0, 1]`) goes to world angle
//! `phi = 2 psi`, `psi = theta + 0.35 sin theta` (a degree-two winding, monotone in theta), world
//! radius `g(r) f(psi)` with `g(r) = r (1 + 0.15 r)` and `f = 1 + 0.3 sin(psi - 0.3)`, height
//! `0.6 r cos(psi - 0.3)`. (The `0.15 r` bends the spokes, so no three vertices of a spoke are
//! collinear with the apex.) The sheets at `psi` and `psi + pi` share a world angle; their
//! heights have opposite signs except where `cos(psi - 0.3) = 0`, at `psi1 = 0.3 + pi / 2` and
//! `psi2 = psi1 + pi`, where both are zero and they cross: the intersection is the ray from the
//! apex at world angle `2 psi1`, ending where the sheet at `psi2` (world radius `0.7 g(r)`) runs
//! out at its rim.
//!
//! Expected: one world chain from the apex, a loop vertex (vertex 0), to the rim: a **BLI**
//! path (its own partner), boundary end on the rim at `theta2`, inside end on spoke direction
//! `theta1` at the `r1` with `1.3 g(r1) = 0.7 g(1)` (uv radius `r1 / 2`, about 0.285). Its
//! inside region (the paper's disc around the loop vertex just large enough to hold the inside
//! end, cut by the path) is the disc's smaller sector, from `theta2` to `theta1 + 2 pi` (2.5
//! rad, against 3.8). The spokes are rotated so that none is within a quarter spoke of the
//! path's two directions.

use super::sheet::Builder;
use super::Scene;
use std::f64::consts::{PI, TAU};

/// The winding's parameters (see the module docs).
pub(crate) const WIND: f64 = 0.35;
pub(crate) const PSI0: f64 = 0.3;
pub(crate) const BEND: f64 = 0.15;

/// `theta` with `theta + WIND sin theta = psi`, by bisection (the winding is increasing).
fn unwind(psi: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, TAU);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if mid + WIND * mid.sin() < psi {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The spoke offset (in spokes) that keeps every spoke as far as possible (at least a quarter
/// of a spoke) from the path's directions `theta1` and `theta2`: the middle of the larger gap
/// between their phases.
fn offset(spokes: usize) -> f64 {
    let step = TAU / spokes as f64;
    let f1 = (unwind(PSI0 + PI / 2.0) / step).rem_euclid(1.0);
    let f2 = (unwind(PSI0 + 1.5 * PI) / step).rem_euclid(1.0);
    let (a, b) = if f1 < f2 { (f1, f2) } else { (f2, f1) };
    if b - a >= 0.5 {
        0.5 * (a + b)
    } else {
        (0.5 * (a + b + 1.0)).rem_euclid(1.0)
    }
}

pub(crate) fn build(size: usize) -> Scene {
    let rings = size - 1;
    let spokes = 3 * size - 2;
    let spokes = spokes | 1;
    let mut b = Builder::default();
    b.polar_disc(rings, spokes, offset(spokes), |r, th| {
        let psi = th + WIND * th.sin();
        let phi = 2.0 * psi;
        let rho = r * (1.0 + BEND * r) * (1.0 + 0.3 * (psi - PSI0).sin());
        [
            rho * phi.cos(),
            rho * phi.sin(),
            0.6 * r * (psi - PSI0).cos(),
        ]
    });
    b.finish()
}
