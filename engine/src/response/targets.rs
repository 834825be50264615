//! Targets of inside vertices: the RBF maps a vertex's uv to a uv on the partner side; a
//! uv-space BVH over the partner side's triangles locates that uv, and barycentric
//! interpolation of the triangle's corners gives the world-space target.

use super::{geom, RbfFit};
use crate::mesh::{Mesh, Topology};
use parry3d::bounding_volume::Aabb;
use parry3d::math::Vector;
use parry3d::partitioning::{Bvh, BvhBuildStrategy};
use parry3d::query::PointQuery;

/// Where a uv point lies on the cloth: a triangle and barycentric weights of its corners.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Location {
    pub tri: u32,
    pub bary: [f64; 3],
}

/// The target of one inside vertex.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Target {
    /// The inside vertex.
    pub vertex: u32,
    /// The path whose inside region holds it.
    pub path: u32,
    /// Its target in the partner side's parameter domain.
    pub uv: [f64; 2],
    /// The triangle and weights holding the target.
    pub at: Location,
    /// The target in world space.
    pub world: [f64; 3],
}

/// A BVH over every triangle's uv box (a 2D box at `z = 0`), built once per mesh: uvs do not
/// change between frames.
#[derive(Clone, Default)]
pub struct UvLocator {
    bvh: Bvh,
    tris: usize,
}

impl UvLocator {
    /// Builds the BVH over the uv boxes of `mesh`'s triangles.
    pub fn build(mesh: &Mesh) -> Self {
        let leaves = (0..mesh.triangle_count()).map(|t| (t, uv_box(&mesh.triangle_uvs(t))));
        UvLocator {
            bvh: Bvh::from_iter(BvhBuildStrategy::Binned, leaves),
            tris: mesh.triangle_count(),
        }
    }

    /// Number of triangles the locator was built over.
    pub fn triangle_count(&self) -> usize {
        self.tris
    }

    /// The triangle of component `component` holding `uv`, or, when `uv` lies outside that
    /// component's parameter domain, the nearest point of the nearest triangle.
    pub fn locate(
        &self,
        mesh: &Mesh,
        topo: &Topology,
        uv: [f64; 2],
        component: u32,
    ) -> Option<Location> {
        if !(uv[0].is_finite() && uv[1].is_finite()) || self.tris != mesh.triangle_count() {
            return None;
        }
        let q = Vector::new(uv[0] as f32, uv[1] as f32, 0.0);
        let best = self.bvh.find_best(
            f32::INFINITY,
            |node, _| node.aabb().distance_to_local_point(q, true),
            |leaf, _| {
                let t = leaf as usize;
                if topo.tri_component.get(t) != Some(&component) {
                    return None;
                }
                let (d2, w) = geom::closest_in_tri(&mesh.triangle_uvs(t), uv);
                Some((d2.sqrt() as f32, w))
            },
        )?;
        Some(Location {
            tri: best.0,
            bary: best.1 .1,
        })
    }

    /// Like [`UvLocator::locate`], but first walks the mesh from triangle `hint` toward `uv`
    /// (inside-vertex targets of one path are close to each other, so the walk usually takes a
    /// step or two); falls back to the BVH when the walk leaves the domain, meets a uv seam or
    /// takes too long.
    pub fn locate_from(
        &self,
        mesh: &Mesh,
        topo: &Topology,
        uv: [f64; 2],
        component: u32,
        hint: Option<u32>,
    ) -> Option<Location> {
        if let Some(h) = hint {
            if topo.tri_component.get(h as usize) == Some(&component) {
                if let Some(at) = walk(mesh, topo, h, uv, 32) {
                    return Some(at);
                }
            }
        }
        self.locate(mesh, topo, uv, component)
    }

    /// The world position of a location.
    pub fn world(mesh: &Mesh, at: &Location) -> [f64; 3] {
        geom::blend3(&mesh.triangle_points(at.tri as usize), at.bary)
    }
}

/// Walks from triangle `start` toward `uv` across the edge opposite the most negative
/// barycentric coordinate; `None` on leaving the mesh, at a uv seam, or after `steps` steps.
fn walk(mesh: &Mesh, topo: &Topology, start: u32, uv: [f64; 2], steps: usize) -> Option<Location> {
    let mut t = start as usize;
    for _ in 0..steps {
        let tuv = mesh.triangle_uvs(t);
        let b = geom::barycentric(&tuv, uv)?;
        let lo = b[0].min(b[1]).min(b[2]);
        // Clearly inside or clearly outside by the floating-point weights; near an edge the
        // exact test decides.
        const FILTER: f64 = 1e-9;
        let inside = if lo > FILTER {
            true
        } else if lo < -FILTER {
            false
        } else {
            geom::tri_contains(&tuv, uv)
        };
        if inside {
            let b = b.map(|x| x.clamp(0.0, 1.0));
            let sum = b[0] + b[1] + b[2];
            return Some(Location {
                tri: t as u32,
                bary: b.map(|x| x / sum),
            });
        }
        let j = (0..3).min_by(|&x, &y| b[x].total_cmp(&b[y]))?;
        // Edge k joins corners k and k + 1: the edge opposite corner j is k = j + 1.
        let k = (j + 1) % 3;
        let e = topo.tri_edges[t][k];
        let n = topo.other_face(e, t as u32);
        if n == crate::mesh::NO_FACE {
            return None;
        }
        let n = n as usize;
        // The shared edge must have the same uvs on both sides (no seam).
        let (va, vb) = (mesh.triangles[t][k], mesh.triangles[t][(k + 1) % 3]);
        let nuv = mesh.triangle_uvs(n);
        let ntri = mesh.triangles[n];
        for (v, uv_t) in [(va, tuv[k]), (vb, tuv[(k + 1) % 3])] {
            let c = ntri.iter().position(|&w| w == v)?;
            if nuv[c] != uv_t {
                return None;
            }
        }
        t = n;
    }
    None
}

/// A triangle's uv box at `z = 0`, loosened by a relative `1e-6` so f32 rounding never makes it
/// miss a point its triangle holds.
fn uv_box(uv: &[[f64; 2]; 3]) -> Aabb {
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for p in uv {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let pad = 1e-6
        * (hi[0] - lo[0])
            .max(hi[1] - lo[1])
            .max(lo[0].abs())
            .max(lo[1].abs())
        + 1e-12;
    Aabb::new(
        Vector::new((lo[0] - pad) as f32, (lo[1] - pad) as f32, 0.0),
        Vector::new((hi[0] + pad) as f32, (hi[1] + pad) as f32, 0.0),
    )
}

/// A path's correspondence and where it maps to: the fit, evaluated in uv and located on
/// component `component` of `mesh` through `locator`.
#[derive(Clone, Copy)]
pub(crate) struct Mapping<'a> {
    pub mesh: &'a Mesh,
    pub topo: &'a Topology,
    pub locator: &'a UvLocator,
    pub fit: &'a RbfFit,
    pub component: u32,
}

/// Appends a target for each of `vertices` (inside vertices of path `path`, with per-vertex uvs
/// `vertex_uvs`) under the correspondence `map`. Vertices
/// whose target cannot be located (a non-finite uv) get none.
pub(crate) fn compute_targets(
    map: Mapping<'_>,
    vertex_uvs: &[[f64; 2]],
    vertices: &[u32],
    path: u32,
    out: &mut Vec<Target>,
) {
    let Mapping {
        mesh,
        topo,
        locator,
        fit,
        component,
    } = map;
    let mut hint = None;
    for &v in vertices {
        let Some(&uv) = vertex_uvs.get(v as usize) else {
            continue;
        };
        let target_uv = fit.eval(uv);
        if let Some(at) = locator.locate_from(mesh, topo, target_uv, component, hint) {
            hint = Some(at.tri);
            out.push(Target {
                vertex: v,
                path,
                uv: target_uv,
                world: UvLocator::world(mesh, &at),
                at,
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::response::test_meshes::two_sheets;

    #[test]
    fn locates_uvs_in_the_right_component_with_exact_barycentrics() {
        let mesh = two_sheets(4, 0.0);
        let topo = Topology::build(&mesh).unwrap();
        let loc = UvLocator::build(&mesh);
        for comp in 0..2u32 {
            let at = loc.locate(&mesh, &topo, [0.3, 0.55], comp).unwrap();
            assert_eq!(topo.tri_component[at.tri as usize], comp);
            let uv = mesh.triangle_uvs(at.tri as usize);
            assert!(geom::tri_contains(&uv, [0.3, 0.55]));
            let w = UvLocator::world(&mesh, &at);
            // The sheets are the unit square scaled by 2, at heights 0 and 1.
            assert!(
                (w[0] - 0.6).abs() < 1e-12 && (w[1] - 1.1).abs() < 1e-12,
                "{w:?}"
            );
            assert_eq!(w[2], comp as f64);
        }
        // The walk from any start finds the same triangle as the BVH.
        let direct = loc.locate(&mesh, &topo, [0.3, 0.55], 1).unwrap();
        for start in [18, 27, 35, 3] {
            let w = loc
                .locate_from(&mesh, &topo, [0.3, 0.55], 1, Some(start))
                .unwrap();
            assert_eq!(w.tri, direct.tri);
            assert!(w
                .bary
                .iter()
                .zip(&direct.bary)
                .all(|(a, b)| (a - b).abs() < 1e-12));
        }
        // Outside the domain: the nearest point of the nearest triangle.
        let at = loc.locate(&mesh, &topo, [1.5, 0.5], 1).unwrap();
        let w = UvLocator::world(&mesh, &at);
        assert!((w[0] - 2.0).abs() < 1e-12 && (w[1] - 1.0).abs() < 1e-12);
    }
}
