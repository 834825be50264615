//! The analysis result: segments, paths, kinds, inside regions.

use crate::mesh::EdgeId;
use serde::Serialize;

/// What makes a segment end point: a mesh edge passing through a face, or a vertex shared by the
/// two intersecting triangles (a loop vertex).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Feature {
    /// Mesh edge `edge` passes through the interior of triangle `face`.
    EdgeFace { edge: EdgeId, face: u32 },
    /// The two triangles share vertex `0`, which is an end of their segment.
    Vertex(u32),
}

/// One triangle/triangle intersection segment (in world space; it has a copy on each triangle).
#[derive(Clone, Debug, PartialEq)]
pub struct Segment {
    /// The two intersecting triangles, `tris[0] < tris[1]`.
    pub tris: [u32; 2],
    /// The two end points' features.
    pub ends: [Feature; 2],
    /// World positions of the two end points (computed in floating point; decisions never use
    /// these).
    pub points: [[f64; 3]; 2],
}

/// Kind of a parameter-domain path, after splitting.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, PartialOrd, Ord)]
pub enum PathKind {
    #[serde(rename = "CLOSED")]
    Closed,
    LL,
    BLI,
    BLB,
    BB,
    BI,
    II,
}

impl PathKind {
    /// The paper's name of the kind.
    pub fn name(self) -> &'static str {
        match self {
            PathKind::Closed => "CLOSED",
            PathKind::LL => "LL",
            PathKind::BLI => "BLI",
            PathKind::BLB => "BLB",
            PathKind::BB => "BB",
            PathKind::BI => "BI",
            PathKind::II => "II",
        }
    }
    /// All kinds, in the order reports list them.
    pub const ALL: [PathKind; 7] = [
        PathKind::Closed,
        PathKind::LL,
        PathKind::BLI,
        PathKind::BLB,
        PathKind::BB,
        PathKind::BI,
        PathKind::II,
    ];
}

/// The kind a path had before it was split.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
pub enum SplitFrom {
    #[serde(rename = "EIGHT")]
    Eight,
    #[serde(rename = "CROSS")]
    Cross,
    #[serde(rename = "BLLB")]
    Bllb,
}

impl SplitFrom {
    /// The paper's name.
    pub fn name(self) -> &'static str {
        match self {
            SplitFrom::Eight => "EIGHT",
            SplitFrom::Cross => "CROSS",
            SplitFrom::Bllb => "BLLB",
        }
    }
}

/// One point of a parameter-domain path: a segment end point seen on one side.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathPoint {
    /// The end point's feature.
    pub feature: Feature,
    /// World position.
    pub world: [f64; 3],
    /// Parameter-domain position on this side (in the uvs of [`PathPoint::tri`]).
    pub uv: [f64; 2],
    /// A triangle on this side that holds the point (the face, the edge's triangle, or the
    /// triangle at the loop vertex).
    pub tri: u32,
}

/// A path in the parameter domain: one copy of an intersection curve.
#[derive(Clone, Debug, PartialEq)]
pub struct Path {
    /// Index in [`Analysis::paths`].
    pub id: usize,
    pub kind: PathKind,
    /// The corresponding path (the other copy of the same world curve); itself for paths through
    /// a loop vertex.
    pub partner: usize,
    /// The kind this path was split from, if any.
    pub split_from: Option<SplitFrom>,
    /// Whether the path is closed (its last point joins its first).
    pub closed: bool,
    /// The points in order. A closed path does not repeat its first point.
    pub points: Vec<PathPoint>,
    /// For each point, the index of the same world point on the partner path.
    pub partner_point: Vec<u32>,
    /// Segments in order: `segments[i]` joins `points[i]` and `points[i + 1]` (cyclically when
    /// closed); indices into [`Analysis::segments`].
    pub segments: Vec<u32>,
    /// For each segment, the triangle on this side that holds it.
    pub segment_tris: Vec<u32>,
    /// Loop vertices on the path.
    pub loop_vertices: Vec<u32>,
    /// How many of the path's two ends lie on the cloth boundary (0 for closed paths).
    pub boundary_ends: u8,
    /// Vertices of the inside region, sorted (for II paths: the partner BB's region).
    pub inside_vertices: Vec<u32>,
}

/// Wall-clock time of each stage, in milliseconds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Timings {
    pub broad: f64,
    pub narrow: f64,
    pub paths: f64,
    pub regions: f64,
    pub total: f64,
}

/// Everything the analysis found on one mesh state.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Analysis {
    pub vertices: usize,
    pub triangles: usize,
    pub components: usize,
    /// All intersection segments.
    pub segments: Vec<Segment>,
    /// Every intersecting triangle pair `[a, b]`, `a < b`, sorted.
    pub intersecting_pairs: Vec<[u32; 2]>,
    pub paths: Vec<Path>,
    pub timings: Timings,
}

impl Analysis {
    /// Number of paths of each kind, in [`PathKind::ALL`] order.
    pub fn kind_counts(&self) -> [usize; 7] {
        let mut c = [0; 7];
        for p in &self.paths {
            c[PathKind::ALL.iter().position(|&k| k == p.kind).unwrap_or(0)] += 1;
        }
        c
    }
    /// The paths by kind as text, `CLOSED 3, LL 1` (kinds without a path left out; empty for
    /// none).
    pub fn kinds_text(&self) -> String {
        PathKind::ALL
            .iter()
            .zip(self.kind_counts())
            .filter(|(_, n)| *n > 0)
            .map(|(k, n)| format!("{} {n}", k.name()))
            .collect::<Vec<_>>()
            .join(", ")
    }
    /// Whether the mesh is free of intersections.
    pub fn is_clean(&self) -> bool {
        self.intersecting_pairs.is_empty()
    }
}

/// Why the analysis could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GiaError {
    /// The mesh failed validation.
    #[error(transparent)]
    Mesh(#[from] crate::mesh::MeshError),
    /// Path assembly met an end point whose continuation does not exist. With exact predicates
    /// this cannot happen; it is reported rather than panicking.
    #[error("path assembly found an unmatched end point {0:?}: please report this mesh")]
    Unmatched(Feature),
}
