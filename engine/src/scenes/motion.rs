//! Motion for benchmarks and tests of the incremental analysis: a sheet in slow motion.

use crate::mesh::Mesh;

/// Moves every vertex by about 1% of the mesh's mean edge length along a slow wave that changes
/// with `frame` (directions vary smoothly over the cloth and in time): a cloth where everything
/// moves a little every frame, as in a simulator.
pub fn drift(mesh: &mut Mesh, frame: usize) {
    let step = 0.01 * mesh.mean_edge_length();
    let f = frame as f64;
    for p in &mut mesh.positions {
        let [x, y, _] = *p;
        let d = [
            (3.0 * x + 0.2 * f).sin(),
            (2.0 * y + 0.3 * f).cos(),
            (2.0 * x + 3.0 * y + 0.25 * f).sin(),
        ];
        for k in 0..3 {
            p[k] += step * d[k] / 3f64.sqrt();
        }
    }
}
