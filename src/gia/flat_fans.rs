//! Flat fans: vertices around which no two triangles can cross, found exactly and cheaply.
//!
//! Most of the cloth is locally flat: the triangles around a vertex `v` project along some
//! coordinate axis to counter-clockwise sectors that wind around `v` exactly once. Then the
//! projections of two fan triangles meet only in `v`, so the closed triangles meet only in `v`
//! and, since the perturbation is infinitesimal, they do not cross either. Such a vertex is
//! *flat* and the narrow phase skips every pair that shares only it: the bulk of all candidate
//! pairs. The test uses exact `orient2d` signs and coordinate comparisons only; a vertex that fails
//! it (a tangled, folded or boundary fan) is simply tested pair by pair.

use crate::mesh::{Mesh, Topology};
use rayon::prelude::*;
use robust::{orient2d, Coord};

/// One flag a vertex: `true` when no two triangles sharing only that vertex can intersect.
pub(crate) fn flat_fans(mesh: &Mesh, topo: &Topology, out: &mut Vec<bool>) {
    out.clear();
    out.par_extend(
        (0..mesh.vertex_count() as u32)
            .into_par_iter()
            .with_min_len(1024)
            .map(|v| is_flat(mesh, topo, v)),
    );
}

/// Recomputes the flags of the vertices marked in `touched` (the others keep theirs).
pub(crate) fn update_flat_fans(
    mesh: &Mesh,
    topo: &Topology,
    touched: &[bool],
    flat: &mut Vec<bool>,
) {
    if flat.len() != mesh.vertex_count() {
        return flat_fans(mesh, topo, flat);
    }
    flat.par_iter_mut()
        .with_min_len(1024)
        .enumerate()
        .filter(|(v, _)| touched[*v])
        .for_each(|(v, f)| *f = is_flat(mesh, topo, v as u32));
}

fn is_flat(mesh: &Mesh, topo: &Topology, v: u32) -> bool {
    let tris = topo.vertex_tris(v);
    if tris.len() < 3
        || topo
            .vertex_edges(v)
            .iter()
            .any(|&e| topo.is_boundary_edge(e))
    {
        return false;
    }
    let pos = &mesh.positions;
    // Projection axis: the dominant component of the fan's summed normal (any axis would be
    // correct; this one is the most likely to pass).
    let mut n = [0.0f64; 3];
    for &t in tris {
        let [a, b, c] = mesh.triangle_points(t as usize);
        let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let w = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        n[0] += u[1] * w[2] - u[2] * w[1];
        n[1] += u[2] * w[0] - u[0] * w[2];
        n[2] += u[0] * w[1] - u[1] * w[0];
    }
    let k = (0..3)
        .max_by(|&i, &j| n[i].abs().total_cmp(&n[j].abs()))
        .unwrap_or(2);
    let (i, j) = if n[k] >= 0.0 {
        ((k + 1) % 3, (k + 2) % 3)
    } else {
        ((k + 2) % 3, (k + 1) % 3)
    };
    let pr = |x: u32| {
        let p = pos[x as usize];
        Coord { x: p[i], y: p[j] }
    };
    let pv = pr(v);
    let mut winding = 0;
    for &t in tris {
        let tri = mesh.triangles[t as usize];
        let r = tri.iter().position(|&x| x == v).unwrap_or(0);
        let (a, b) = (pr(tri[(r + 1) % 3]), pr(tri[(r + 2) % 3]));
        if orient2d(pv, a, b) <= 0.0 {
            return false;
        }
        // A counter-clockwise sector (v, a, b) contains the ray from v along +i (half-open).
        if a.y <= pv.y && pv.y < b.y {
            winding += 1;
        }
    }
    winding == 1
}
