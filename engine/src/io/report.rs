//! The analysis report: the JSON object of `untangle analyze --json` and a readable summary.

use crate::gia::{Analysis, PathKind, SplitFrom, Timings};
use serde::Serialize;
use std::fmt::Write as _;

/// The JSON report of one analysis. Field order is the order of the specification; the
/// extra field `paths_by_kind` comes last.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Report {
    pub vertices: usize,
    pub triangles: usize,
    pub components: usize,
    /// Number of triangle/triangle intersection segments.
    pub segments: usize,
    /// Every intersecting triangle pair `[a, b]`, `a < b`, sorted.
    pub intersecting_pairs: Vec<[u32; 2]>,
    pub paths: Vec<PathReport>,
    pub timings_ms: TimingsReport,
    /// How many paths there are of each kind (every kind listed, zeros included).
    pub paths_by_kind: KindCounts,
    /// Edges with three or more triangles (sewn seams), analysed cut open into sheets.
    pub seam_edges: usize,
    /// For an OBJ: every intersecting pair as the file's faces, counted from 1 as the file
    /// counts them (a quad or n-gon is one face however many triangles it was split into),
    /// sorted, each pair once; absent for other formats.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub intersecting_faces: Option<Vec<[u32; 2]>>,
}

/// One path of the report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PathReport {
    pub id: usize,
    /// `CLOSED`, `LL`, `BLI`, `BLB`, `BB`, `BI` or `II`.
    pub kind: PathKind,
    pub partner: usize,
    /// `EIGHT`, `CROSS`, `BLLB` or `null`.
    pub split_from: Option<SplitFrom>,
    /// Number of segments on the path.
    pub segments: usize,
    pub loop_vertices: Vec<u32>,
    pub boundary_ends: u8,
    pub inside_vertices: Vec<u32>,
}

/// Stage timings in milliseconds; `total` covers the whole analysis after the mesh is loaded.
pub type TimingsReport = Timings;

/// Path counts per kind, in the paper's order.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct KindCounts {
    #[serde(rename = "CLOSED")]
    pub closed: usize,
    #[serde(rename = "LL")]
    pub ll: usize,
    #[serde(rename = "BLI")]
    pub bli: usize,
    #[serde(rename = "BLB")]
    pub blb: usize,
    #[serde(rename = "BB")]
    pub bb: usize,
    #[serde(rename = "BI")]
    pub bi: usize,
    #[serde(rename = "II")]
    pub ii: usize,
}

impl KindCounts {
    /// Counts the paths of `a` by kind.
    pub fn of(a: &Analysis) -> Self {
        let mut k = KindCounts::default();
        for p in &a.paths {
            *match p.kind {
                PathKind::Closed => &mut k.closed,
                PathKind::LL => &mut k.ll,
                PathKind::BLI => &mut k.bli,
                PathKind::BLB => &mut k.blb,
                PathKind::BB => &mut k.bb,
                PathKind::BI => &mut k.bi,
                PathKind::II => &mut k.ii,
            } += 1;
        }
        k
    }
}

impl Report {
    /// Adds what the file says beyond the triangles: its seams, and (given the 0-based input face
    /// of each triangle, as an OBJ's) the intersecting pairs as the file's faces from 1.
    pub fn with_source(mut self, topo: &crate::mesh::Topology, faces: Option<&[u32]>) -> Self {
        self.seam_edges = topo.sheets.as_ref().map_or(0, |s| s.seam_edges);
        self.intersecting_faces = faces.map(|faces| {
            let face = |t: u32| {
                faces
                    .get(t as usize)
                    .copied()
                    .unwrap_or(t)
                    .saturating_add(1)
            };
            let mut v: Vec<[u32; 2]> = self
                .intersecting_pairs
                .iter()
                .map(|&[a, b]| {
                    let (fa, fb) = (face(a), face(b));
                    [fa.min(fb), fa.max(fb)]
                })
                .collect();
            v.sort_unstable();
            v.dedup();
            v
        });
        self
    }

    /// The report of `analysis`.
    pub fn new(analysis: &Analysis) -> Self {
        Report {
            vertices: analysis.vertices,
            triangles: analysis.triangles,
            components: analysis.components,
            segments: analysis.segments.len(),
            intersecting_pairs: analysis.intersecting_pairs.clone(),
            paths: analysis
                .paths
                .iter()
                .map(|p| PathReport {
                    id: p.id,
                    kind: p.kind,
                    partner: p.partner,
                    split_from: p.split_from,
                    segments: p.segments.len(),
                    loop_vertices: p.loop_vertices.clone(),
                    boundary_ends: p.boundary_ends,
                    inside_vertices: p.inside_vertices.clone(),
                })
                .collect(),
            timings_ms: analysis.timings,
            paths_by_kind: KindCounts::of(analysis),
            seam_edges: 0,
            intersecting_faces: None,
        }
    }

    /// The report as one line of JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("a report always serializes")
    }
}

/// How many paths the text summary lists one by one before it only counts the rest.
const LISTED_PATHS: usize = 40;

/// A readable summary of `analysis` of the mesh called `name`: counts, the paths by kind with
/// their partners and inside regions, and the timings.
pub fn text_summary(analysis: &Analysis, name: &str) -> String {
    let a = analysis;
    let mut s = String::new();
    let plural =
        |n: usize, one: &str, many: &str| format!("{n} {}", if n == 1 { one } else { many });
    let _ = writeln!(
        s,
        "{name}: {}, {}, {}",
        plural(a.vertices, "vertex", "vertices"),
        plural(a.triangles, "triangle", "triangles"),
        plural(a.components, "component", "components"),
    );
    if a.is_clean() {
        let _ = writeln!(s, "no intersections: the cloth is untangled");
    } else {
        let _ = writeln!(
            s,
            "{}, {}, {}",
            plural(
                a.segments.len(),
                "intersection segment",
                "intersection segments"
            ),
            plural(
                a.intersecting_pairs.len(),
                "intersecting triangle pair",
                "intersecting triangle pairs"
            ),
            plural(a.paths.len(), "path", "paths"),
        );
        let by_kind = a.kinds_text();
        if !by_kind.is_empty() {
            let _ = writeln!(s, "paths by kind: {by_kind}");
        }
        list_paths(&mut s, a);
    }
    let t = &a.timings;
    let _ = writeln!(
        s,
        "timings (ms): broad {:.3}, narrow {:.3}, paths {:.3}, regions {:.3}, total {:.3}",
        t.broad, t.narrow, t.paths, t.regions, t.total
    );
    s
}

/// The path lines of [`text_summary`]: up to [`LISTED_PATHS`] of each kind.
fn list_paths(s: &mut String, a: &Analysis) {
    let plural =
        |n: usize, one: &str, many: &str| format!("{n} {}", if n == 1 { one } else { many });
    for kind in PathKind::ALL {
        for p in a.paths.iter().filter(|p| p.kind == kind).take(LISTED_PATHS) {
            let _ = write!(
                s,
                "  path {:>3}  {:<6} partner {:>3}  {}",
                p.id,
                kind.name(),
                p.partner,
                plural(p.segments.len(), "segment", "segments"),
            );
            if let Some(f) = p.split_from {
                let _ = write!(s, ", split from {}", f.name());
            }
            if !p.loop_vertices.is_empty() {
                let _ = write!(s, ", loop vertices {:?}", p.loop_vertices);
            }
            if p.boundary_ends > 0 {
                let _ = write!(
                    s,
                    ", {} on the boundary",
                    plural(p.boundary_ends as usize, "end", "ends")
                );
            }
            let _ = writeln!(
                s,
                ", inside {}",
                plural(p.inside_vertices.len(), "vertex", "vertices")
            );
        }
        let n = a.paths.iter().filter(|p| p.kind == kind).count();
        if n > LISTED_PATHS {
            let _ = writeln!(
                s,
                "  ... and {} more {} paths (see --json)",
                n - LISTED_PATHS,
                kind.name()
            );
        }
    }
}
