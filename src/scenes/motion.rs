//! Motion for benchmarks and tests of the incremental analysis: a sheet in slow motion.

use crate::mesh::Mesh;

/// Moves every vertex by about 1% of the mesh's mean edge length along a slow wave that changes
/// with `frame` (directions vary smoothly over the cloth and in time): a cloth where everything
/// moves a little every frame, as in a simulator.
pub fn drift(mesh: &mut Mesh, frame: usize) {
    let step = 0.01 * mean_edge_length(mesh);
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

/// The mean length of the triangles' edges.
pub fn mean_edge_length(mesh: &Mesh) -> f64 {
    let n = mesh.triangle_count();
    if n == 0 {
        return 0.0;
    }
    let mut total = 0.0;
    for t in 0..n {
        let p = mesh.triangle_points(t);
        for k in 0..3 {
            let (a, b) = (p[k], p[(k + 1) % 3]);
            total += ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
        }
    }
    total / (3 * n) as f64
}
