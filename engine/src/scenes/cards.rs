//! `slotted_cards`: two separate flat cards slotted into each other like the cross of a card
//! house, card 2 standing higher than card 1.
//!
//! Card 1 (component 0) stands nearly in the plane `x = 0`, card 2 (component 1) nearly in the
//! plane `y = 0`, both slightly tilted so that their intersection line is oblique to both grids.
//! The line runs from where card 2's bottom edge passes through card 1 (z about 0.61) up to
//! where card 1's top edge passes through card 2 (z about 1). Each copy has one end on its
//! card's boundary and one inside: a **BI/BI pair**, no inside region.
//!
//! [`slotted_cards`] builds the cards of any proportions: how deep the slot runs into each card
//! (a fraction of the card's height) and where across each card it lies (the fraction of the
//! card's width on one side of it); the built-in scene is depth 0.387, across 0.43.

use super::sheet::{Builder, Diagonal};
use super::{Role, Scene};

/// A flat card `o + u e + v f` for uv `(u, v)` in the unit square, `n x n` vertices.
fn card(b: &mut Builder, n: usize, o: [f64; 3], e: [f64; 3], f: [f64; 3]) {
    let d = (n - 1) as f64;
    b.grid(
        n,
        n,
        d,
        |i, j| {
            let (u, v) = (i as f64 / d, j as f64 / d);
            [
                o[0] + u * e[0] + v * f[0],
                o[1] + u * e[1] + v * f[1],
                o[2] + u * e[2] + v * f[2],
            ]
        },
        |_, _| Role::Other,
        |_, _| Diagonal::Standard,
    );
}

/// The proportions of the built-in `slotted_cards`.
pub const SLOT_DEPTH: f64 = 0.387;
pub const SLOT_ACROSS: f64 = 0.43;

pub(crate) fn build(n: usize) -> Scene {
    // The same as `slotted_cards(n, SLOT_DEPTH, SLOT_ACROSS)`, its corners written out.
    two_cards(n, -0.43, -0.41, 0.613)
}

/// Two unit cards of `n x n` vertices slotted into each other: the crossing runs `depth` (a
/// fraction of a card's height) down from card 1's top edge and up from card 2's bottom edge,
/// at `across` (a fraction of a card's width) along each card. The small tilts and offsets keep
/// the crossing off the grid lines. Both fractions are clamped to [0.01, 0.99] (0.5 if not a
/// number); `n` is at least 2.
pub fn slotted_cards(n: usize, depth: f64, across: f64) -> Scene {
    let clamp = |x: f64| {
        if x.is_finite() {
            x.clamp(0.01, 0.99)
        } else {
            0.5
        }
    };
    let (depth, across) = (clamp(depth), clamp(across));
    two_cards(n.max(2), -across, 0.02 - across, 1.0 - depth)
}

/// Card 1 with its corner at `y = y1`, card 2 at `x = x2` and `z = z2`.
fn two_cards(n: usize, y1: f64, x2: f64, z2: f64) -> Scene {
    let mut b = Builder::default();
    card(
        &mut b,
        n,
        [-0.02, y1, 0.0],
        [0.04, 1.0, 0.0],
        [0.0, 0.013, 1.0],
    );
    card(
        &mut b,
        n,
        [x2, 0.017, z2],
        [1.0, -0.03, 0.0],
        [0.011, 0.0, 1.0],
    );
    b.finish()
}
