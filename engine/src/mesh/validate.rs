//! Checks that a mesh can be analysed, with errors that say how to fix the input.

use super::Mesh;
use robust::{orient2d, Coord};

/// What is wrong with a mesh. Each variant names the offending element so it can be found in
/// the input file (indices are 0-based here; the OBJ reader reports 1-based line numbers).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshError {
    /// The mesh has no triangles (or no vertices).
    #[error("empty mesh: no triangles to analyse")]
    Empty,
    /// A face refers to a vertex that does not exist.
    #[error("triangle {triangle} refers to vertex {index}, but the mesh has {count} vertices")]
    VertexIndexOutOfRange {
        triangle: usize,
        index: u64,
        count: usize,
    },
    /// A face refers to a uv that does not exist.
    #[error("triangle {triangle} refers to uv {index}, but the mesh has {count} uvs")]
    UvIndexOutOfRange {
        triangle: usize,
        index: u64,
        count: usize,
    },
    /// The mesh has no parameterization.
    #[error("missing uvs: triangle {triangle} has no texture coordinates (the analysis needs the cloth's 2D parameterization)")]
    MissingUvs { triangle: usize },
    /// A position or uv is NaN or infinite.
    #[error("non-finite coordinate in {what} {index}: {value}")]
    NonFinite {
        what: &'static str,
        index: usize,
        value: String,
    },
    /// A triangle whose corners are collinear or repeated (decided exactly).
    #[error("triangle {triangle} (vertices {vertices:?}) has zero area: its corners are collinear or repeated; remove it or move a corner")]
    ZeroArea { triangle: usize, vertices: [u32; 3] },
    /// The per-corner uv table does not match the triangles.
    #[error(
        "{triangles} triangles but {tri_uvs} uv triples: every triangle needs its three corner uvs"
    )]
    UvTriangleMismatch { triangles: usize, tri_uvs: usize },
    /// A frame's positions do not match the mesh's vertices.
    #[error("{values} position values for a mesh of {vertices} vertices: send x, y, z for every vertex ({} values)", 3 * vertices)]
    PositionCountMismatch { values: usize, vertices: usize },
    /// Too large for the configured limits.
    #[error("mesh too large: {what} {count} exceeds the limit of {limit}")]
    TooLarge {
        what: &'static str,
        count: usize,
        limit: usize,
    },
}

/// Validates indices, finiteness and non-degeneracy. Edges with three or more triangles are not
/// errors: [`super::Topology::build`] cuts the mesh open along them.
pub fn validate(mesh: &Mesh) -> Result<(), MeshError> {
    if mesh.triangles.is_empty() || mesh.positions.is_empty() {
        return Err(MeshError::Empty);
    }
    if mesh.tri_uvs.len() != mesh.triangles.len() {
        if mesh.tri_uvs.is_empty() || mesh.uvs.is_empty() {
            return Err(MeshError::MissingUvs { triangle: 0 });
        }
        return Err(MeshError::UvTriangleMismatch {
            triangles: mesh.triangles.len(),
            tri_uvs: mesh.tri_uvs.len(),
        });
    }
    for (i, p) in mesh.positions.iter().enumerate() {
        if let Some(x) = p.iter().find(|x| !x.is_finite()) {
            return Err(MeshError::NonFinite {
                what: "vertex",
                index: i,
                value: x.to_string(),
            });
        }
    }
    for (i, p) in mesh.uvs.iter().enumerate() {
        if let Some(x) = p.iter().find(|x| !x.is_finite()) {
            return Err(MeshError::NonFinite {
                what: "uv",
                index: i,
                value: x.to_string(),
            });
        }
    }
    let nv = mesh.positions.len();
    let nuv = mesh.uvs.len();
    for (t, (tri, tuv)) in mesh.triangles.iter().zip(&mesh.tri_uvs).enumerate() {
        for &v in tri {
            if v as usize >= nv {
                return Err(MeshError::VertexIndexOutOfRange {
                    triangle: t,
                    index: v as u64,
                    count: nv,
                });
            }
        }
        for &u in tuv {
            if u as usize >= nuv {
                return Err(MeshError::UvIndexOutOfRange {
                    triangle: t,
                    index: u as u64,
                    count: nuv,
                });
            }
        }
        if is_degenerate(&mesh.triangle_points(t)) {
            return Err(MeshError::ZeroArea {
                triangle: t,
                vertices: *tri,
            });
        }
    }
    Ok(())
}

/// Exactly: are the three points collinear (or coincident)? True iff all three coordinate-plane
/// projections of the triangle have zero signed area.
pub(crate) fn is_degenerate(p: &[[f64; 3]; 3]) -> bool {
    const PLANES: [(usize, usize); 3] = [(0, 1), (1, 2), (0, 2)];
    PLANES.iter().all(|&(i, j)| {
        let c = |q: &[f64; 3]| Coord { x: q[i], y: q[j] };
        orient2d(c(&p[0]), c(&p[1]), c(&p[2])) == 0.0
    })
}
