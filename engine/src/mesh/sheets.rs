//! Cutting a mesh open into manifold sheets along its sewn seams.
//!
//! A garment has edges with three or more triangles (a pocket, collar or cuff sewn onto a panel)
//! and vertices where fans of triangles meet only at a point. The analysis needs each edge to have
//! at most two triangles and each vertex one fan, so such a mesh is analysed cut open:
//!
//! - **Edges.** The triangles at an edge with three or more of them are paired into sheets, in
//!   file order: each unpaired triangle takes the first later one that continues it best, which is
//!   one with the same uvs on the edge (the same uv chart, so the same panel) and the edge in the
//!   opposite direction (consistent orientation); failing both, the first with the same uvs; then
//!   the first with the opposite direction. A triangle left without a partner has the edge on its
//!   sheet's boundary. Each pair, and each triangle left alone, is its own edge.
//! - **Vertices.** The triangles at a vertex are grouped into fans joined across the (cut) edges
//!   at it; each fan after the first gets a copy of the vertex. This also separates fans that
//!   meet only at the vertex (a bow-tie).
//!
//! The pairing reads only the triangles and their uvs, never positions, so it holds for every
//! frame of a mesh generation. A mesh that needs no cut is not copied.

use super::{Mesh, Topology, NO_FACE};

/// The cut: the input's triangles over the vertices of the manifold sheets, and the way back.
#[derive(Clone, Debug, Default)]
pub struct Sheets {
    /// Each triangle's corners as cut vertices (triangles keep their input order and ids).
    pub triangles: Vec<[u32; 3]>,
    /// The input vertex of each cut vertex. Cut vertex `v < vertex_count` is input vertex `v`;
    /// the copies follow.
    pub input_vertex: Vec<u32>,
    /// Topology of the cut mesh: every edge has at most two triangles. Its edge ids are the
    /// input topology's.
    pub topology: Topology,
    /// Edges of the input with three or more triangles.
    pub seam_edges: usize,
    /// Number of vertices of the input mesh.
    pub input_vertex_count: usize,
}

impl Sheets {
    /// Writes the cut mesh of `mesh` (its positions copied to every copy of a vertex) to `out`,
    /// reusing what `out` already holds for this cut.
    pub fn load(&self, mesh: &Mesh, out: &mut Mesh) {
        if out.triangles != self.triangles {
            out.triangles.clone_from(&self.triangles);
        }
        if out.uvs != mesh.uvs {
            out.uvs.clone_from(&mesh.uvs);
        }
        if out.tri_uvs != mesh.tri_uvs {
            out.tri_uvs.clone_from(&mesh.tri_uvs);
        }
        out.positions.clear();
        out.positions.extend(
            self.input_vertex
                .iter()
                .map(|&v| mesh.positions.get(v as usize).copied().unwrap_or_default()),
        );
    }
}

/// A mesh's edges: ends, faces, and each triangle's edges.
pub(crate) struct EdgeTable {
    /// Ends of each edge as `(lower, higher)` input vertex.
    pub edges: Vec<[u32; 2]>,
    /// The one or two faces of each edge.
    pub edge_faces: Vec<[u32; 2]>,
    /// Edge `k` of triangle `t` joins corners `k` and `(k + 1) % 3`.
    pub tri_edges: Vec<[u32; 3]>,
    /// Input edges with three or more triangles (each is several edges in the table).
    pub seams: usize,
}

/// The edges of `mesh` with the triangles at edges of three or more paired into sheets (see the
/// module docs).
pub(crate) fn pair_edges(mesh: &Mesh) -> EdgeTable {
    let nt = mesh.triangles.len();
    // (edge key, corner) for every triangle side, grouped by edge in file order.
    let mut sides: Vec<(u64, u32)> = Vec::with_capacity(3 * nt);
    for (t, tri) in mesh.triangles.iter().enumerate() {
        for k in 0..3 {
            sides.push((key(tri[k], tri[(k + 1) % 3]), (3 * t + k) as u32));
        }
    }
    sides.sort_unstable();
    let mut edges = Vec::with_capacity(3 * nt / 2 + 1);
    let mut edge_faces = Vec::with_capacity(3 * nt / 2 + 1);
    let mut tri_edges = vec![[0u32; 3]; nt];
    let mut seams = 0;
    let mut add = |a: u32, b: Option<u32>, tri_edges: &mut Vec<[u32; 3]>| {
        let (ta, ka) = ((a / 3) as usize, (a % 3) as usize);
        let tri = mesh.triangles[ta];
        let (p, q) = (tri[ka], tri[(ka + 1) % 3]);
        let id = edges.len() as u32;
        edges.push([p.min(q), p.max(q)]);
        tri_edges[ta][ka] = id;
        let mut f = [ta as u32, NO_FACE];
        if let Some(b) = b {
            tri_edges[(b / 3) as usize][(b % 3) as usize] = id;
            f[1] = b / 3;
        }
        edge_faces.push(f);
    };
    let mut i = 0;
    while i < sides.len() {
        let mut j = i + 1;
        while j < sides.len() && sides[j].0 == sides[i].0 {
            j += 1;
        }
        let group: Vec<u32> = sides[i..j].iter().map(|s| s.1).collect();
        match group.as_slice() {
            [a] => add(*a, None, &mut tri_edges),
            [a, b] => add(*a, Some(*b), &mut tri_edges),
            _ => {
                seams += 1;
                let mut taken = vec![false; group.len()];
                for x in 0..group.len() {
                    if taken[x] {
                        continue;
                    }
                    taken[x] = true;
                    let best = (x + 1..group.len())
                        .filter(|&y| !taken[y])
                        .map(|y| (continuation(mesh, group[x], group[y]), y))
                        .filter(|&(score, _)| score > 0)
                        // The highest score; among equals, the first in file order.
                        .max_by_key(|&(score, y)| (score, std::cmp::Reverse(y)));
                    match best {
                        Some((_, y)) => {
                            taken[y] = true;
                            add(group[x], Some(group[y]), &mut tri_edges);
                        }
                        None => add(group[x], None, &mut tri_edges),
                    }
                }
            }
        }
        i = j;
    }
    EdgeTable {
        edges,
        edge_faces,
        tri_edges,
        seams,
    }
}

/// How well the triangle side at corner `b` continues the one at corner `a` across their common
/// edge: 2 for the same uvs at both ends, plus 1 for the edge in the opposite direction.
fn continuation(mesh: &Mesh, a: u32, b: u32) -> u8 {
    let side = |c: u32| {
        let (t, k) = ((c / 3) as usize, (c % 3) as usize);
        let k1 = (k + 1) % 3;
        let tri = mesh.triangles[t];
        let uv = |kk: usize| {
            mesh.tri_uvs
                .get(t)
                .and_then(|u| mesh.uvs.get(u[kk] as usize))
                .map(|p| p.map(f64::to_bits))
        };
        ((tri[k], uv(k)), (tri[k1], uv(k1)))
    };
    let (a0, a1) = side(a);
    let (b0, b1) = side(b);
    let opposite = a0.0 == b1.0;
    let same_uvs = if opposite {
        a0.1.is_some() && a0.1 == b1.1 && a1.1 == b0.1
    } else {
        a0.1.is_some() && a0.1 == b0.1 && a1.1 == b1.1
    };
    2 * u8::from(same_uvs) + u8::from(opposite)
}

/// The vertices split into one per fan (see the module docs), given each edge's faces:
/// `(triangles over cut vertices, input vertex of each cut vertex)`, or `None` when no vertex
/// has more than one fan.
pub(crate) fn split_vertices(
    mesh: &Mesh,
    edge_faces: &[[u32; 2]],
    tri_edges: &[[u32; 3]],
) -> Option<(Vec<[u32; 3]>, Vec<u32>)> {
    let nt = mesh.triangles.len();
    let nv = mesh.positions.len();
    // Union-find over corners: the corners of one vertex in one fan end up together.
    let mut parent: Vec<u32> = (0..3 * nt as u32).collect();
    fn find(p: &mut [u32], mut x: u32) -> u32 {
        while p[x as usize] != x {
            p[x as usize] = p[p[x as usize] as usize];
            x = p[x as usize];
        }
        x
    }
    let corner_of = |t: u32, v: u32| -> Option<u32> {
        let tri = mesh.triangles[t as usize];
        tri.iter().position(|&w| w == v).map(|k| 3 * t + k as u32)
    };
    for (t, te) in tri_edges.iter().enumerate() {
        for (k, &e) in te.iter().enumerate() {
            let f = edge_faces[e as usize];
            let other = if f[0] == t as u32 { f[1] } else { f[0] };
            if other == NO_FACE || other < t as u32 {
                continue;
            }
            let tri = mesh.triangles[t];
            for v in [tri[k], tri[(k + 1) % 3]] {
                if let (Some(a), Some(b)) = (corner_of(t as u32, v), corner_of(other, v)) {
                    let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
                    if ra != rb {
                        parent[ra.max(rb) as usize] = ra.min(rb);
                    }
                }
            }
        }
    }
    let mut cut_of_root = vec![u32::MAX; 3 * nt];
    let mut used = vec![false; nv];
    let mut input_vertex: Vec<u32> = (0..nv as u32).collect();
    let mut triangles = mesh.triangles.clone();
    for c in 0..3 * nt as u32 {
        let v = mesh.triangles[(c / 3) as usize][(c % 3) as usize];
        let r = find(&mut parent, c) as usize;
        if cut_of_root[r] == u32::MAX {
            cut_of_root[r] = if used[v as usize] {
                input_vertex.push(v);
                (input_vertex.len() - 1) as u32
            } else {
                used[v as usize] = true;
                v
            };
        }
        triangles[(c / 3) as usize][(c % 3) as usize] = cut_of_root[r];
    }
    (input_vertex.len() > nv).then_some((triangles, input_vertex))
}

#[inline]
fn key(a: u32, b: u32) -> u64 {
    let (lo, hi) = if a < b { (a, b) } else { (b, a) };
    ((lo as u64) << 32) | hi as u64
}
