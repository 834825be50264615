//! Building blocks: a mesh under construction, rectangular grids and polar discs.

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

    /// Appends a polar disc: a centre vertex (index `first`, returned) and `rings` rings of
    /// `spokes` vertices; vertex `(k, m)` (ring `k` in `1..=rings`, spoke `m`) has index
    /// `first + 1 + (k - 1) * spokes + m`, uv `0.5 + 0.5 * (k / rings) * (cos, sin)(theta_m)` with
    /// `theta_m = 2 pi (m + offset) / spokes`, world position `pos(k / rings, theta_m)`.
    pub(crate) fn polar_disc(
        &mut self,
        rings: usize,
        spokes: usize,
        offset: f64,
        pos: impl Fn(f64, f64) -> [f64; 3],
    ) -> u32 {
        let first = self.push_vertex(pos(0.0, 0.0), [0.5, 0.5], Role::Other);
        for k in 1..=rings {
            let r = k as f64 / rings as f64;
            for m in 0..spokes {
                let th = std::f64::consts::TAU * (m as f64 + offset) / spokes as f64;
                self.push_vertex(
                    pos(r, th),
                    [0.5 + 0.5 * r * th.cos(), 0.5 + 0.5 * r * th.sin()],
                    Role::Other,
                );
            }
        }
        let id = |k: usize, m: usize| first + 1 + ((k - 1) * spokes + m % spokes) as u32;
        for m in 0..spokes {
            self.push_triangle([first, id(1, m), id(1, m + 1)]);
        }
        for k in 1..rings {
            for m in 0..spokes {
                let (a, b, c, d) = (id(k, m), id(k + 1, m), id(k + 1, m + 1), id(k, m + 1));
                self.push_triangle([a, b, c]);
                self.push_triangle([a, c, d]);
            }
        }
        first
    }

    pub(crate) fn finish(self) -> Scene {
        self.scene
    }
}
