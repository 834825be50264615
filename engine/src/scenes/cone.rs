//! `cone`: a paper cone around its apex, overwound: a sector of cloth whose two straight edges
//! both run out from the apex (vertex 0), wound 400 degrees around it (an excess `E` of 40
//! degrees), so that the last 40 degrees of the sector lie over the first 40, with a slope that
//! varies so that the two overlapping ends cross.
//!
//! The cloth is `size - 1` rings of `n` spoke intervals (`n + 1` spoke vertices a ring, the
//! first and last on the two straight edges; `n` is [`spokes`]). Spoke `i` is at winding angle
//! `phi = TOTAL i / n`; its uv direction is `UV_SCALE phi` (a disc with a wedge cut out). Ring
//! `k` (`r = k / (size - 1)`) of spoke `phi` is at world angle `phi`, world radius
//! `g(r) R(phi)` with `g(r) = r (1 + BEND r)` (the bend keeps a spoke's vertices off one line
//! through the apex) and `R(phi) = 1 + GROW phi / TOTAL` (the cloth gets longer along the
//! winding), height `r s(phi)` with slope `s = H - C (phi - E / 2)` on the first `E` of winding,
//! `H - C E / 2` in the middle and `H + C (phi - 2 pi - E / 2)` on the last `E`.
//!
//! Over the overlap (world angle `psi` in `[0, E]`) the first end is at height over radius
//! `s(psi) / (R(psi) (1 + BEND r))`, the last at `s(psi + 2 pi) / (R(psi + 2 pi) (1 + BEND r'))`:
//! the first is above at `psi = 0`, the last above at `psi = E`, so they cross along a curve
//! from the apex near the world angle [`crossing`] (where `s / R` agree), out to where the first
//! (shorter) end runs out at its rim, inside the last end.
//!
//! Expected: one world chain from the apex, a loop vertex (on the cloth's boundary, where its
//! two straight edges meet), to the rim of the first end: a **BLI** path (its own partner), one
//! boundary end.
//!
//! The excess is kept moderate so that `untangle resolve` can untangle the cone within the
//! issue's bounds (5% RMS edge-length change, 5% of the diagonal RMS displacement), in both
//! modes: an overwound cone embeds without self-intersection as a spiral cone (one end carried
//! over the other across the overlap). Measured at the default size 10: forces 0.9% edge
//! change, 1.0% displacement; displace 1.1% and 1.1%. A 420-degree cone with four spokes a size
//! needed 4% and 33% edge change (forces, displace), and larger excesses more: the resolve's
//! BLI correspondence reflects the path's two halves, right for a fold, not for a winding, so
//! the narrow ring triangles of a finely spoked cone are stretched; the spoke count
//! (1.5 a size) keeps the triangles well shaped.

use super::{Role, Scene};
use std::f64::consts::TAU;

/// Total winding around the apex (400 degrees).
pub(crate) const TOTAL: f64 = TAU * 400.0 / 360.0;
/// The excess over a full turn (40 degrees).
pub(crate) const E: f64 = TOTAL - TAU;
/// Slope in the middle of the crossing.
pub(crate) const H: f64 = 0.5;
/// Change of slope per radian on the overlapping ends.
pub(crate) const C: f64 = 0.15;
/// Growth of the radius along the winding.
pub(crate) const GROW: f64 = 0.15;
/// Spoke bend.
pub(crate) const BEND: f64 = 0.15;
/// uv angle per world angle.
pub(crate) const UV_SCALE: f64 = 0.8;

/// The slope at winding angle `phi` (in `[0, TOTAL]`).
pub(crate) fn slope(phi: f64) -> f64 {
    if phi <= E {
        H - C * (phi - E / 2.0)
    } else if phi <= TAU {
        H - C * E / 2.0
    } else {
        H + C * (phi - TAU - E / 2.0)
    }
}

/// The radius factor at winding angle `phi`.
pub(crate) fn radius(phi: f64) -> f64 {
    1.0 + GROW * phi / TOTAL
}

/// The overlap angle `psi` in `(0, E)` where the two ends cross:
/// `slope(psi) / radius(psi) == slope(psi + 2 pi) / radius(psi + 2 pi)`, by bisection.
pub(crate) fn crossing() -> f64 {
    let f = |psi: f64| slope(psi) * radius(psi + TAU) - slope(psi + TAU) * radius(psi);
    let (mut lo, mut hi) = (0.0, E);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if f(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The spoke-interval count at `size`: `3 size / 2 + 1`, bumped by one while either end's spoke
/// phase at the crossing is within a quarter spoke of a spoke (the phases of the two ends
/// differ by `2 pi n / TOTAL`, which moves by `2 pi / TOTAL`, 0.9 of a turn, with each step of
/// `n`, so a good `n` is at most a few steps away).
pub(crate) fn spokes(size: usize) -> usize {
    let psi = crossing();
    let first = 3 * size / 2 + 1;
    for n in first..first + 32 {
        let step = TOTAL / n as f64;
        let ok = [psi, psi + TAU].iter().all(|&p| {
            let f = (p / step).rem_euclid(1.0);
            f > 0.25 && f < 0.75
        });
        if ok {
            return n;
        }
    }
    first
}

pub(crate) fn build(size: usize) -> Scene {
    let rings = size - 1;
    let n = spokes(size);
    let mut s = Scene::default();
    let m = &mut s.mesh;
    m.positions.push([0.0, 0.0, 0.0]);
    m.uvs.push([0.5, 0.5]);
    for k in 1..=rings {
        let r = k as f64 / rings as f64;
        for i in 0..=n {
            let phi = TOTAL * i as f64 / n as f64;
            let rho = r * (1.0 + BEND * r) * radius(phi);
            m.positions
                .push([rho * phi.cos(), rho * phi.sin(), r * slope(phi)]);
            let u = UV_SCALE * phi;
            m.uvs
                .push([0.5 + 0.5 * r * u.cos(), 0.5 + 0.5 * r * u.sin()]);
        }
    }
    let id = |k: usize, i: usize| (1 + (k - 1) * (n + 1) + i) as u32;
    for i in 0..n {
        m.triangles.push([0, id(1, i), id(1, i + 1)]);
    }
    for k in 1..rings {
        for i in 0..n {
            let (a, b, c, d) = (id(k, i), id(k + 1, i), id(k + 1, i + 1), id(k, i + 1));
            m.triangles.push([a, b, c]);
            m.triangles.push([a, c, d]);
        }
    }
    m.tri_uvs = m.triangles.clone();
    s.roles = vec![Role::Other; m.positions.len()];
    s
}
