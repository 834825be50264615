//! Topology of a cloth mesh: positions, per-corner uvs, triangles, edges, boundary, components.
//!
//! A [`Mesh`] is what the input formats produce and what every stage reads. [`Topology`] is derived
//! from the triangles once per mesh generation (it does not depend on positions), so the daemon
//! builds it when a mesh arrives and reuses it for every frame.
//!
//! # UV seams
//! A face may index its uvs independently of its positions (`f v/vt`). Where two faces share a
//! mesh edge but give it different uvs, the edge is a *seam*: the parameter domain is cut there,
//! but the cloth is not. The analysis (paths, inside regions) works on the 3D topology, so a path
//! crosses a seam as it crosses any interior edge, and the boundary is only the topological
//! boundary. The uvs are used where the method measures in parameter space (the BLI disc, the RBF
//! correspondence, the boundary distance field); there each triangle uses its own corner uvs, and
//! a per-vertex uv (needed for the BLI disc) is taken from the vertex's first corner.

pub mod sheets;
mod topology;
mod validate;

pub use sheets::Sheets;
pub use topology::{EdgeId, Topology, NO_FACE};
pub(crate) use validate::is_degenerate;
pub use validate::{validate, MeshError};

/// A triangle mesh with a 2D parameterization given per corner.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// World positions, one per vertex.
    pub positions: Vec<[f64; 3]>,
    /// The uv table (`vt` lines of an OBJ).
    pub uvs: Vec<[f64; 2]>,
    /// Vertex indices of each triangle, counter-clockwise seen from the front.
    pub triangles: Vec<[u32; 3]>,
    /// uv indices of each triangle's three corners (into [`Mesh::uvs`]).
    pub tri_uvs: Vec<[u32; 3]>,
}

impl Mesh {
    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// The mean length of the triangles' edges (an interior edge counts once for each of its two
    /// triangles); 0 without triangles.
    pub fn mean_edge_length(&self) -> f64 {
        use rayon::prelude::*;
        let n = self.triangle_count();
        if n == 0 {
            return 0.0;
        }
        let total: f64 = (0..n)
            .into_par_iter()
            .with_min_len(4096)
            .map(|t| {
                let p = self.triangle_points(t);
                (0..3)
                    .map(|k| {
                        let (a, b) = (p[k], p[(k + 1) % 3]);
                        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2))
                            .sqrt()
                    })
                    .sum::<f64>()
            })
            .sum();
        total / (3 * n) as f64
    }

    /// The world positions of triangle `t`'s corners.
    #[inline]
    pub fn triangle_points(&self, t: usize) -> [[f64; 3]; 3] {
        let [a, b, c] = self.triangles[t];
        [
            self.positions[a as usize],
            self.positions[b as usize],
            self.positions[c as usize],
        ]
    }

    /// The uvs of triangle `t`'s corners.
    #[inline]
    pub fn triangle_uvs(&self, t: usize) -> [[f64; 2]; 3] {
        let [a, b, c] = self.tri_uvs[t];
        [
            self.uvs[a as usize],
            self.uvs[b as usize],
            self.uvs[c as usize],
        ]
    }

    /// One uv per vertex: the uv of the vertex's first corner (see the module docs on seams).
    pub fn vertex_uvs(&self) -> Vec<[f64; 2]> {
        let mut out = vec![[f64::NAN; 2]; self.positions.len()];
        let mut seen = vec![false; self.positions.len()];
        for (t, tri) in self.triangles.iter().enumerate() {
            for (&v, &uv) in tri.iter().zip(&self.tri_uvs[t]) {
                let v = v as usize;
                if !seen[v] {
                    seen[v] = true;
                    out[v] = self.uvs[uv as usize];
                }
            }
        }
        out
    }
}
