//! `tangled_sheet`: the benchmark sheet. A U-folded `n x n` sheet (`n` = 36, 126, 224, 400 give
//! 2450, 31250, 99458 and 318402 triangles) whose flap is pushed through the base by three
//! bumps and whose free edge dips through it in two places. The bumps scale with the sheet, so
//! the scene is tangled in the same way at every size.
//!
//! Expected: **3 CLOSED pairs** and **2 BB/II pairs** (BB on the flap). Inside regions as in
//! `folded_flap_through` and `flap_edge_dip`, one per bump.

use super::u_fold::{self, Layout};
use super::Scene;

pub(crate) fn build(n: usize) -> Scene {
    let l = Layout::new(n);
    let hgt = l.flap_height();
    let (yb, r) = (l.y_free + 0.62 * hgt, 0.3 * hgt);
    let bumps = [
        u_fold::bump(0.2 + l.dx, yb, r),
        u_fold::bump(0.5 + l.dx, yb + 0.03 * hgt, r),
        u_fold::bump(0.8 + l.dx, yb, r),
        u_fold::bump(0.35 + l.dx, l.y_free, 0.25 * hgt),
        u_fold::bump(0.65 + l.dx, l.y_free, 0.25 * hgt),
    ];
    u_fold::build(n, &bumps)
}
