//! Direct separation (the paper's alternative to forces): every inside vertex moves a bit more
//! than half-way (`displacement_fraction`, 0.6 by default) toward its target. Done for both
//! paths of a pair, the two sheets pass through each other. A vertex with several targets
//! (inside regions of several paths) moves by their average.

use super::Target;
use crate::mesh::Mesh;

/// Accumulates `fraction * (target - x)` per vertex into `sum`, counting into `count`.
pub(crate) fn accumulate(
    mesh: &Mesh,
    targets: &[Target],
    fraction: f64,
    sum: &mut [[f64; 3]],
    count: &mut [u32],
) {
    for t in targets {
        let v = t.vertex as usize;
        let (Some(s), Some(c)) = (sum.get_mut(v), count.get_mut(v)) else {
            continue;
        };
        let x = mesh.positions[v];
        for k in 0..3 {
            s[k] += fraction * (t.world[k] - x[k]);
        }
        *c += 1;
    }
}

/// Averages the accumulated displacements of `vertices` into `out` (zero where no target).
pub(crate) fn finish(sum: &[[f64; 3]], count: &[u32], vertices: &[u32], out: &mut [[f32; 3]]) {
    for &v in vertices {
        let v = v as usize;
        let (s, c) = (sum[v], count[v]);
        out[v] = if c == 0 {
            [0.0; 3]
        } else {
            let n = c as f64;
            [(s[0] / n) as f32, (s[1] / n) as f32, (s[2] / n) as f32]
        };
    }
}
