//! `slotted_cards`: two separate flat cards slotted into each other like the cross of a card
//! house, card 2 standing higher than card 1.
//!
//! Card 1 (component 0) stands nearly in the plane `x = 0`, card 2 (component 1) nearly in the
//! plane `y = 0`, both slightly tilted so that their intersection line is oblique to both grids.
//! The line runs from where card 2's bottom edge passes through card 1 (z about 0.61) up to
//! where card 1's top edge passes through card 2 (z about 1). Each copy has one end on its
//! card's boundary and one inside: a **BI/BI pair**, no inside region.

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

pub(crate) fn build(n: usize) -> Scene {
    let mut b = Builder::default();
    card(
        &mut b,
        n,
        [-0.02, -0.43, 0.0],
        [0.04, 1.0, 0.0],
        [0.0, 0.013, 1.0],
    );
    card(
        &mut b,
        n,
        [-0.41, 0.017, 0.613],
        [1.0, -0.03, 0.0],
        [0.011, 0.0, 1.0],
    );
    b.finish()
}
