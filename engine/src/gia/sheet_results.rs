//! The analysis of a mesh cut open into sheets (see [`crate::mesh::sheets`]), said in the input's
//! vertices.
//!
//! The cut keeps every triangle and its id, and its edge ids are the input topology's, so
//! segments, paths and intersecting pairs carry over as they are; only vertex ids change. A copy
//! of a vertex becomes the input vertex (an inside region that holds copies from two sheets holds
//! the input vertex once), and a path point at a vertex takes its uv from its triangle's corner at
//! that input vertex.

use super::{Analysis, Feature};
use crate::mesh::{Mesh, Sheets};

/// Rewrites `a`, found on the cut mesh of `mesh`, in `mesh`'s vertices; `components` is the
/// input's piece count (sheets sewn together are one piece).
pub(crate) fn to_input(a: &mut Analysis, mesh: &Mesh, sheets: &Sheets, components: usize) {
    let input = |v: u32| sheets.input_vertex.get(v as usize).copied().unwrap_or(v);
    let feature = |f: Feature| match f {
        Feature::Vertex(v) => Feature::Vertex(input(v)),
        other => other,
    };
    a.vertices = mesh.vertex_count();
    a.components = components;
    for s in &mut a.segments {
        s.ends = s.ends.map(feature);
    }
    for p in &mut a.paths {
        for pt in &mut p.points {
            pt.feature = feature(pt.feature);
            if let Feature::Vertex(v) = pt.feature {
                let t = pt.tri as usize;
                if let Some(k) = mesh
                    .triangles
                    .get(t)
                    .and_then(|tri| tri.iter().position(|&w| w == v))
                {
                    pt.uv = mesh.triangle_uvs(t)[k];
                }
            }
        }
        for v in &mut p.loop_vertices {
            *v = input(*v);
        }
        for v in &mut p.inside_vertices {
            *v = input(*v);
        }
        p.inside_vertices.sort_unstable();
        p.inside_vertices.dedup();
    }
}
