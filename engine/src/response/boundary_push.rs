//! BI/BI pairs (the paper's section 5.3, eqs. 5-6): push the intersection toward the nearest
//! cloth boundary.
//!
//! `d(u)` is the parameter-space distance from `u` to the nearest boundary edge of the same
//! cloth piece (exact Euclidean distance in uv, found with a uv-space BVH over the boundary
//! edges; its gradient is the unit vector from the nearest boundary point to `u`). On each
//! triangle, `J = [dx/du dx/dv]` (3x2) maps uv directions to world directions, and the force
//! field is `F(u) = min(k d(u), F_max) normalize(-J grad d(u))`.
//!
//! For a BI path `P` with BI partner `P'`, `F` is averaged over `P'` (one sample at each
//! segment's midpoint, weighted by the segment's uv length over the path's) and applied to every
//! vertex of the triangles holding a segment of `P`; the opposite total force is spread evenly
//! over the vertices of the triangles holding `P'`'s segments, so momentum is conserved.
//! Processing `P'` in turn pushes the other side.

use super::{geom, ResponseSettings};
use crate::gia::Path;
use crate::mesh::{Mesh, Topology};
use crate::vec3::Vec3;
use parry3d::bounding_volume::Aabb;
use parry3d::math::Vector;
use parry3d::partitioning::{Bvh, BvhBuildStrategy};
use parry3d::query::PointQuery;

/// The boundary edges of a mesh in uv, with a BVH, built once per mesh.
#[derive(Clone, Default)]
pub struct BoundaryField {
    bvh: Bvh,
    /// Each boundary edge's two uv end points and its cloth piece.
    edges: Vec<([[f64; 2]; 2], u32)>,
}

impl BoundaryField {
    /// Collects the boundary edges (with the uvs of their one face) and builds the BVH.
    pub fn build(mesh: &Mesh, topo: &Topology) -> Self {
        let mut edges = Vec::new();
        for (t, te) in topo.tri_edges.iter().enumerate() {
            let uv = mesh.triangle_uvs(t);
            for (k, &e) in te.iter().enumerate() {
                if topo.is_boundary_edge(e) {
                    edges.push(([uv[k], uv[(k + 1) % 3]], topo.tri_component[t]));
                }
            }
        }
        let leaves = edges.iter().enumerate().map(|(i, (s, _))| {
            let lo = [s[0][0].min(s[1][0]), s[0][1].min(s[1][1])];
            let hi = [s[0][0].max(s[1][0]), s[0][1].max(s[1][1])];
            let pad = 1e-6 * (hi[0] - lo[0]).max(hi[1] - lo[1]) + 1e-12;
            (
                i,
                Aabb::new(
                    Vector::new((lo[0] - pad) as f32, (lo[1] - pad) as f32, 0.0),
                    Vector::new((hi[0] + pad) as f32, (hi[1] + pad) as f32, 0.0),
                ),
            )
        });
        BoundaryField {
            bvh: Bvh::from_iter(BvhBuildStrategy::Binned, leaves),
            edges,
        }
    }

    /// `d(u)` and `grad d(u)` (a unit uv vector pointing away from the nearest boundary point)
    /// on cloth piece `component`; `None` when the piece has no boundary or `u` is on it.
    pub fn distance(&self, uv: [f64; 2], component: u32) -> Option<(f64, [f64; 2])> {
        if !(uv[0].is_finite() && uv[1].is_finite()) {
            return None;
        }
        let q = Vector::new(uv[0] as f32, uv[1] as f32, 0.0);
        let (i, _) = self.bvh.find_best(
            f32::INFINITY,
            |node, _| node.aabb().distance_to_local_point(q, true),
            |leaf, _| {
                let (s, c) = &self.edges[leaf as usize];
                if *c != component {
                    return None;
                }
                Some(geom::closest_on_segment(s[0], s[1], uv).1.sqrt() as f32)
            },
        )?;
        let (s, _) = &self.edges[i as usize];
        let (t, d2) = geom::closest_on_segment(s[0], s[1], uv);
        let d = d2.sqrt();
        if d.is_nan() || d <= 0.0 {
            return None;
        }
        let near = [
            s[0][0] + t * (s[1][0] - s[0][0]),
            s[0][1] + t * (s[1][1] - s[0][1]),
        ];
        Some((d, [(uv[0] - near[0]) / d, (uv[1] - near[1]) / d]))
    }
}

/// Eq. 6 at uv point `uv` of triangle `tri`: the boundary-push force.
pub fn boundary_force(
    mesh: &Mesh,
    topo: &Topology,
    field: &BoundaryField,
    tri: u32,
    uv: [f64; 2],
    settings: &ResponseSettings,
) -> [f64; 3] {
    let t = tri as usize;
    let Some(&comp) = topo.tri_component.get(t) else {
        return [0.0; 3];
    };
    let Some((d, g)) = field.distance(uv, comp) else {
        return [0.0; 3];
    };
    let Some(j) = geom::jacobian(&mesh.triangle_points(t), &mesh.triangle_uvs(t)) else {
        return [0.0; 3];
    };
    let dir = [
        -(j[0][0] * g[0] + j[1][0] * g[1]),
        -(j[0][1] * g[0] + j[1][1] * g[1]),
        -(j[0][2] * g[0] + j[1][2] * g[1]),
    ];
    let len = Vec3(dir).norm();
    if !(len > 0.0 && len.is_finite()) {
        return [0.0; 3];
    }
    let m = (settings.boundary_stiffness * d).min(settings.boundary_max_force) / len;
    [dir[0] * m, dir[1] * m, dir[2] * m]
}

/// The force of eq. 6 averaged over `partner` by uv segment length.
pub(crate) fn average_over_path(
    mesh: &Mesh,
    topo: &Topology,
    field: &BoundaryField,
    partner: &Path,
    settings: &ResponseSettings,
) -> [f64; 3] {
    let np = partner.points.len();
    let nseg = partner.segment_tris.len().min(if partner.closed {
        np
    } else {
        np.saturating_sub(1)
    });
    let mut sum = [0.0; 3];
    let mut total = 0.0;
    for j in 0..nseg {
        let a = partner.points[j].uv;
        let b = partner.points[(j + 1) % np].uv;
        let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        let tri = partner.segment_tris[j];
        if tri as usize >= mesh.triangle_count() || !len.is_finite() {
            continue;
        }
        let mid = [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])];
        let f = boundary_force(mesh, topo, field, tri, mid, settings);
        for k in 0..3 {
            sum[k] += len * f[k];
        }
        total += len;
    }
    if total > 0.0 {
        sum.map(|x| x / total)
    } else {
        [0.0; 3]
    }
}

/// The distinct vertices of the triangles holding `path`'s segments, into `out` (sorted).
pub(crate) fn segment_vertices(mesh: &Mesh, path: &Path, out: &mut Vec<u32>) {
    out.clear();
    for &t in &path.segment_tris {
        if let Some(tri) = mesh.triangles.get(t as usize) {
            out.extend_from_slice(tri);
        }
    }
    out.sort_unstable();
    out.dedup();
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::response::test_meshes::push_sheet;

    #[test]
    fn distance_field_and_force_point_to_the_nearest_boundary() {
        let mut m = Mesh::default();
        push_sheet(&mut m, 6, |_, _| 0.0);
        let topo = Topology::build(&m).unwrap();
        let field = BoundaryField::build(&m, &topo);
        let (d, g) = field.distance([0.1, 0.5], 0).unwrap();
        assert!((d - 0.1).abs() < 1e-12);
        assert!((g[0] - 1.0).abs() < 1e-12 && g[1].abs() < 1e-12);
        assert!(field.distance([0.1, 0.5], 1).is_none());
        // World is (2u, 2v, 0): the push points to -x, magnitude min(k d, F_max).
        let s = ResponseSettings::default();
        let f = boundary_force(&m, &topo, &field, 0, [0.1, 0.5], &s);
        assert!((f[0] + 10.0).abs() < 1e-9 && f[1].abs() < 1e-9, "{f:?}");
        let s = ResponseSettings {
            boundary_stiffness: 20.0,
            ..s
        };
        let f = boundary_force(&m, &topo, &field, 0, [0.5, 0.92], &s);
        assert!(f[0].abs() < 1e-9 && (f[1] - 1.6).abs() < 1e-9, "{f:?}");
    }
}
