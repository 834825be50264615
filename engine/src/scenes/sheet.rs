//! Building blocks: a mesh under construction and rectangular grids.

use super::{Role, Scene};

/// A scene under construction: components are appended one after another.
#[derive(Default)]
pub(crate) struct Builder {
    scene: Scene,
}

/// Which diagonal splits a grid quad with corners `a = (i, j)`, `b = (i+1, j)`, `c = (i+1, j+1)`,
/// `d = (i, j+1)`.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Diagonal {
    /// `a-c`: triangles `[a, b, c]`, `[a, c, d]`.
    Standard,
    /// `b-d`: triangles `[a, b, d]`, `[b, c, d]`.
    Flipped,
}

impl Builder {
    fn push_vertex(&mut self, p: [f64; 3], uv: [f64; 2], role: Role) -> u32 {
        let m = &mut self.scene.mesh;
        m.positions.push(p);
        m.uvs.push(uv);
        self.scene.roles.push(role);
        (m.positions.len() - 1) as u32
    }

    fn push_triangle(&mut self, t: [u32; 3]) {
        let m = &mut self.scene.mesh;
        m.triangles.push(t);
        m.tri_uvs.push(t);
    }

    /// Appends a grid of `nu x nv` vertices; vertex `(i, j)` gets index `first + j * nu + i`
    /// (returned: `first`), uv `(i, j) / uv_div`, world position `pos(i, j)` and role
    /// `role(i, j)`. Quad `(i, j)` is split by `diag(i, j)`. Triangles are counter-clockwise in uv.
    pub(crate) fn grid(
        &mut self,
        nu: usize,
        nv: usize,
        uv_div: f64,
        pos: impl Fn(usize, usize) -> [f64; 3],
        role: impl Fn(usize, usize) -> Role,
        diag: impl Fn(usize, usize) -> Diagonal,
    ) -> u32 {
        let first = self.scene.mesh.positions.len() as u32;
        for j in 0..nv {
            for i in 0..nu {
                self.push_vertex(
                    pos(i, j),
                    [i as f64 / uv_div, j as f64 / uv_div],
                    role(i, j),
                );
            }
        }
        let id = |i: usize, j: usize| first + (j * nu + i) as u32;
        for j in 0..nv - 1 {
            for i in 0..nu - 1 {
                let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
                match diag(i, j) {
                    Diagonal::Standard => {
                        self.push_triangle([a, b, c]);
                        self.push_triangle([a, c, d]);
                    }
                    Diagonal::Flipped => {
                        self.push_triangle([a, b, d]);
                        self.push_triangle([b, c, d]);
                    }
                }
            }
        }
        first
    }

    pub(crate) fn finish(self) -> Scene {
        self.scene
    }
}
