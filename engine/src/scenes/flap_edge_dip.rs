//! `flap_edge_dip`: a U-folded sheet whose flap's free edge dips through the base (a bump
//! centred on the free edge).
//!
//! Expected: one world curve from the flap's free edge back to it; at both ends the copy on the
//! flap is on the boundary, so a **BB/II pair**: BB on the flap, II on the base. Inside region
//! of the BB path: the flap vertices below the base (`z < 0`); the II path has its partner's.

use super::u_fold::{self, Layout};
use super::Scene;

pub(crate) fn build(n: usize) -> Scene {
    let l = Layout::new(n);
    let hgt = l.flap_height();
    let bump = u_fold::bump(0.5 + l.dx, l.y_free, 0.4 * hgt);
    u_fold::build(n, &[bump])
}
