//! Small hand-built meshes and analyses for the response's unit tests.

use super::UvLocator;
use crate::gia::{Analysis, Feature, Path, PathKind, PathPoint};
use crate::mesh::{Mesh, Topology};

/// Appends an `n x n`-vertex grid sheet with uv in `[0, 1]^2`, world `(2u, 2v, z(u, v))`.
pub fn push_sheet(mesh: &mut Mesh, n: usize, z: impl Fn(f64, f64) -> f64) {
    let v0 = mesh.positions.len() as u32;
    let t0 = mesh.uvs.len() as u32;
    for j in 0..n {
        for i in 0..n {
            let (u, v) = (i as f64 / (n - 1) as f64, j as f64 / (n - 1) as f64);
            mesh.positions.push([2.0 * u, 2.0 * v, z(u, v)]);
            mesh.uvs.push([u, v]);
        }
    }
    let id = |i: usize, j: usize| (j * n + i) as u32;
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            for t in [[a, b, c], [a, c, d]] {
                mesh.triangles.push(t.map(|x| x + v0));
                mesh.tri_uvs.push(t.map(|x| x + t0));
            }
        }
    }
}

/// Two `n x n` sheets: A (component 0) at `z = 0` except a bump of height `bump` on the
/// vertices within uv distance 0.25 of the centre (raised to `z = bump`); B (component 1) flat
/// at `z = 1`.
pub fn two_sheets(n: usize, bump: f64) -> Mesh {
    let mut m = Mesh::default();
    push_sheet(&mut m, n, |u, v| {
        if ((u - 0.5).powi(2) + (v - 0.5).powi(2)).sqrt() < 0.25 {
            bump
        } else {
            0.0
        }
    });
    push_sheet(&mut m, n, |_, _| 1.0);
    m
}

/// A circle of `k` points of radius `r` around the uv centre, as a path on component `comp`.
pub fn circle_path(
    mesh: &Mesh,
    topo: &Topology,
    id: usize,
    partner: usize,
    comp: u32,
    r: f64,
    k: usize,
) -> Path {
    let loc = UvLocator::build(mesh);
    let mut points = Vec::new();
    for i in 0..k {
        let a = i as f64 * std::f64::consts::TAU / k as f64;
        let uv = [0.5 + r * a.cos(), 0.5 + r * a.sin()];
        let at = loc.locate(mesh, topo, uv, comp).unwrap();
        points.push(PathPoint {
            feature: Feature::EdgeFace {
                edge: 0,
                face: at.tri,
            },
            world: UvLocator::world(mesh, &at),
            uv,
            tri: at.tri,
        });
    }
    let segment_tris = points.iter().map(|p| p.tri).collect();
    let uvs = mesh.vertex_uvs();
    let mut inside_vertices: Vec<u32> = (0..mesh.vertex_count() as u32)
        .filter(|&v| {
            let t = topo.vertex_tris(v)[0];
            let uv = uvs[v as usize];
            topo.tri_component[t as usize] == comp
                && ((uv[0] - 0.5).powi(2) + (uv[1] - 0.5).powi(2)).sqrt() < r
        })
        .collect();
    inside_vertices.sort_unstable();
    Path {
        id,
        kind: PathKind::Closed,
        partner,
        split_from: None,
        closed: true,
        partner_point: (0..k as u32).collect(),
        segments: (0..k as u32).collect(),
        segment_tris,
        points,
        loop_vertices: vec![],
        boundary_ends: 0,
        inside_vertices,
    }
}

/// The bumped two-sheet mesh and a hand-made analysis of its CLOSED pair (radius 0.3 circles).
pub fn closed_pair(n: usize) -> (Mesh, Topology, Analysis) {
    let mesh = two_sheets(n, 2.0);
    let topo = Topology::build(&mesh).unwrap();
    let a = circle_path(&mesh, &topo, 0, 1, 0, 0.3, 24);
    let b = circle_path(&mesh, &topo, 1, 0, 1, 0.3, 24);
    let mut pairs: Vec<[u32; 2]> = a
        .segment_tris
        .iter()
        .zip(&b.segment_tris)
        .map(|(&x, &y)| [x.min(y), x.max(y)])
        .collect();
    pairs.sort_unstable();
    pairs.dedup();
    let analysis = Analysis {
        vertices: mesh.vertex_count(),
        triangles: mesh.triangle_count(),
        components: 2,
        intersecting_pairs: pairs,
        paths: vec![a, b],
        ..Default::default()
    };
    (mesh, topo, analysis)
}
