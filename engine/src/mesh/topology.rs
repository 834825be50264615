//! Edges, edge-to-face incidence, vertex fans, boundary and connected components.

use super::sheets::{self, EdgeTable, Sheets};
use super::{Mesh, MeshError};
use rustc_hash::FxHashMap;
use std::sync::Arc;

/// Index of an undirected mesh edge in [`Topology::edges`].
pub type EdgeId = u32;

/// Marks "no second face" in [`Topology::edge_faces`]: the edge is on the boundary.
pub const NO_FACE: u32 = u32::MAX;

/// Connectivity of a triangle mesh, derived from its triangles alone.
#[derive(Clone, Debug, Default)]
pub struct Topology {
    /// Undirected edges as `(lower vertex, higher vertex)`.
    pub edges: Vec<[u32; 2]>,
    /// The one or two faces of each edge; the second is [`NO_FACE`] on the boundary.
    pub edge_faces: Vec<[u32; 2]>,
    /// Edge `k` of triangle `t` joins corners `k` and `(k + 1) % 3`.
    pub tri_edges: Vec<[EdgeId; 3]>,
    /// CSR offsets into [`Topology::vertex_tris_flat`], `vertex_count + 1` long.
    pub vertex_tris_start: Vec<u32>,
    /// The triangles around each vertex.
    pub vertex_tris_flat: Vec<u32>,
    /// CSR offsets into [`Topology::vertex_edges_flat`].
    pub vertex_edges_start: Vec<u32>,
    /// The edges at each vertex.
    pub vertex_edges_flat: Vec<EdgeId>,
    /// Connected component (cloth piece) of each triangle, numbered from 0.
    pub tri_component: Vec<u32>,
    /// Number of connected components.
    pub component_count: usize,
    /// The mesh cut open into manifold sheets (see [`super::sheets`]), when it has an edge with
    /// three or more triangles or a vertex where fans meet; `None` for a manifold mesh. An edge
    /// with three or more triangles is then several edges here, one for each pair of triangles
    /// the cut keeps together (and one for each triangle it leaves alone), with the same ends.
    pub sheets: Option<Arc<Sheets>>,
}

impl Topology {
    /// Builds the topology. An edge with three or more triangles, or a vertex where several fans
    /// meet, is not an error: the mesh is then also cut open into manifold sheets
    /// ([`Topology::sheets`]). Fails only on a triangle that names a vertex the mesh lacks.
    pub fn build(mesh: &Mesh) -> Result<Self, MeshError> {
        let nv = mesh.positions.len();
        for (t, tri) in mesh.triangles.iter().enumerate() {
            if let Some(&v) = tri.iter().find(|&&v| v as usize >= nv) {
                return Err(MeshError::VertexIndexOutOfRange {
                    triangle: t,
                    index: v as u64,
                    count: nv,
                });
            }
        }
        let EdgeTable {
            edges,
            edge_faces,
            tri_edges,
            seams: seam_edges,
        } = manifold_edges(mesh).unwrap_or_else(|| sheets::pair_edges(mesh));
        let split = sheets::split_vertices(mesh, &edge_faces, &tri_edges);
        if seam_edges == 0 && split.is_none() {
            return Ok(assemble(
                nv,
                &mesh.triangles,
                edges,
                edge_faces,
                tri_edges,
                None,
            ));
        }
        let (cut_tris, input_vertex) =
            split.unwrap_or_else(|| (mesh.triangles.clone(), (0..nv as u32).collect()));
        let cut_edges: Vec<[u32; 2]> = edge_faces
            .iter()
            .enumerate()
            .map(|(e, f)| {
                let t = f[0] as usize;
                let k = tri_edges[t]
                    .iter()
                    .position(|&x| x as usize == e)
                    .unwrap_or(0);
                let (a, b) = (cut_tris[t][k], cut_tris[t][(k + 1) % 3]);
                [a.min(b), a.max(b)]
            })
            .collect();
        let cut = assemble(
            input_vertex.len(),
            &cut_tris,
            cut_edges,
            edge_faces.clone(),
            tri_edges.clone(),
            None,
        );
        let sheets = Sheets {
            triangles: cut_tris,
            input_vertex,
            topology: cut,
            seam_edges,
            input_vertex_count: nv,
        };
        Ok(assemble(
            nv,
            &mesh.triangles,
            edges,
            edge_faces,
            tri_edges,
            Some(Arc::new(sheets)),
        ))
    }

    /// The number of vertices.
    #[inline]
    pub fn vertex_count(&self) -> usize {
        self.vertex_edges_start.len().saturating_sub(1)
    }

    /// The triangles around vertex `v`.
    #[inline]
    pub fn vertex_tris(&self, v: u32) -> &[u32] {
        let s = self.vertex_tris_start[v as usize] as usize;
        let e = self.vertex_tris_start[v as usize + 1] as usize;
        &self.vertex_tris_flat[s..e]
    }

    /// The edges at vertex `v`.
    #[inline]
    pub fn vertex_edges(&self, v: u32) -> &[EdgeId] {
        let s = self.vertex_edges_start[v as usize] as usize;
        let e = self.vertex_edges_start[v as usize + 1] as usize;
        &self.vertex_edges_flat[s..e]
    }

    /// Whether edge `e` lies on the cloth boundary (has a single face).
    #[inline]
    pub fn is_boundary_edge(&self, e: EdgeId) -> bool {
        self.edge_faces[e as usize][1] == NO_FACE
    }

    /// The face across edge `e` from face `t`, or [`NO_FACE`] on the boundary.
    #[inline]
    pub fn other_face(&self, e: EdgeId, t: u32) -> u32 {
        let f = self.edge_faces[e as usize];
        if f[0] == t {
            f[1]
        } else {
            f[0]
        }
    }

    /// The vertex at the other end of edge `e` from `v`.
    #[inline]
    pub fn other_vertex(&self, e: EdgeId, v: u32) -> u32 {
        let [a, b] = self.edges[e as usize];
        if a == v {
            b
        } else {
            a
        }
    }
}

/// The edges, when no edge has more than two triangles.
fn manifold_edges(mesh: &Mesh) -> Option<EdgeTable> {
    let nt = mesh.triangles.len();
    let mut map: FxHashMap<u64, EdgeId> = FxHashMap::default();
    map.reserve(nt * 3 / 2 + 16);
    let mut edges = Vec::with_capacity(nt * 3 / 2 + 16);
    let mut edge_faces: Vec<[u32; 2]> = Vec::with_capacity(nt * 3 / 2 + 16);
    let mut tri_edges = Vec::with_capacity(nt);
    for (t, tri) in mesh.triangles.iter().enumerate() {
        let mut te = [0; 3];
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            let (lo, hi) = if a < b { (a, b) } else { (b, a) };
            let key = ((lo as u64) << 32) | hi as u64;
            let id = *map.entry(key).or_insert_with(|| {
                edges.push([lo, hi]);
                edge_faces.push([NO_FACE, NO_FACE]);
                (edges.len() - 1) as EdgeId
            });
            let f = &mut edge_faces[id as usize];
            if f[0] == NO_FACE {
                f[0] = t as u32;
            } else if f[1] == NO_FACE {
                f[1] = t as u32;
            } else {
                return None;
            }
            te[k] = id;
        }
        tri_edges.push(te);
    }
    Some(EdgeTable {
        edges,
        edge_faces,
        tri_edges,
        seams: 0,
    })
}

/// The topology of `triangles` over `nv` vertices with the given edges: vertex fans and
/// components.
fn assemble(
    nv: usize,
    triangles: &[[u32; 3]],
    edges: Vec<[u32; 2]>,
    edge_faces: Vec<[u32; 2]>,
    tri_edges: Vec<[EdgeId; 3]>,
    sheets: Option<Arc<Sheets>>,
) -> Topology {
    let nt = triangles.len();
    let (vertex_tris_start, vertex_tris_flat) = csr(
        nv,
        triangles
            .iter()
            .enumerate()
            .flat_map(|(t, tri)| tri.iter().map(move |&v| (v, t as u32))),
    );
    let (vertex_edges_start, vertex_edges_flat) = csr(
        nv,
        edges
            .iter()
            .enumerate()
            .flat_map(|(e, ab)| ab.iter().map(move |&v| (v, e as u32))),
    );

    // Components over triangles through shared edges (a union-find over edges).
    let mut parent: Vec<u32> = (0..nt as u32).collect();
    fn find(p: &mut [u32], mut x: u32) -> u32 {
        while p[x as usize] != x {
            p[x as usize] = p[p[x as usize] as usize];
            x = p[x as usize];
        }
        x
    }
    for f in &edge_faces {
        if f[1] != NO_FACE {
            let (a, b) = (find(&mut parent, f[0]), find(&mut parent, f[1]));
            if a != b {
                parent[a.max(b) as usize] = a.min(b);
            }
        }
    }
    // Triangles that touch only at a vertex are one piece too (a bow-tie is one cloth).
    for v in 0..nv {
        let s = vertex_tris_start[v] as usize;
        let e = vertex_tris_start[v + 1] as usize;
        if e > s {
            let first = vertex_tris_flat[s];
            for &t in &vertex_tris_flat[s + 1..e] {
                let (a, b) = (find(&mut parent, first), find(&mut parent, t));
                if a != b {
                    parent[a.max(b) as usize] = a.min(b);
                }
            }
        }
    }
    let mut label = vec![u32::MAX; nt];
    let mut tri_component = vec![0; nt];
    let mut count = 0u32;
    for (t, comp) in tri_component.iter_mut().enumerate() {
        let r = find(&mut parent, t as u32) as usize;
        if label[r] == u32::MAX {
            label[r] = count;
            count += 1;
        }
        *comp = label[r];
    }

    Topology {
        edges,
        edge_faces,
        tri_edges,
        vertex_tris_start,
        vertex_tris_flat,
        vertex_edges_start,
        vertex_edges_flat,
        tri_component,
        component_count: count as usize,
        sheets,
    }
}

/// Compressed rows from `(row, value)` pairs.
fn csr(rows: usize, pairs: impl Iterator<Item = (u32, u32)> + Clone) -> (Vec<u32>, Vec<u32>) {
    let mut start = vec![0u32; rows + 1];
    for (r, _) in pairs.clone() {
        start[r as usize + 1] += 1;
    }
    for i in 0..rows {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut flat = vec![0u32; start[rows] as usize];
    for (r, v) in pairs {
        flat[fill[r as usize] as usize] = v;
        fill[r as usize] += 1;
    }
    (start, flat)
}
