//! `folded_flap_through`: a U-folded sheet whose flap is pushed down through the base by one
//! smooth bump in the middle of the flap.
//!
//! Expected: one closed world curve without loop vertices, so a **CLOSED pair** (partners of
//! each other). Inside regions: on the flap, the flap vertices below the base (`z < 0`); on the
//! base, the base vertices under the pushed-through part of the flap.

use super::u_fold::{self, Layout};
use super::Scene;

pub(crate) fn build(n: usize) -> Scene {
    let l = Layout::new(n);
    let hgt = l.flap_height();
    let bump = u_fold::bump(0.5 + l.dx, l.y_free + 0.5 * hgt, 0.4 * hgt);
    u_fold::build(n, &[bump])
}
