//! The whole analysis, stage after stage, with timings.

use super::broad_phase::{BoxMargins, BroadPhase, Previous};
use super::frame_load;
use super::predicates::PlaneFilter;
use super::tri_tri::{self, NarrowContext};
use super::{chains, classify, regions, Analysis, GiaError, Segment, Timings};
use crate::mesh::{validate, Mesh, MeshError, Topology};
use std::time::Instant;

/// Analyses one mesh state from scratch: validates, builds the topology, runs every stage.
pub fn analyze(mesh: &Mesh) -> Result<Analysis, GiaError> {
    validate(mesh)?;
    let topo = Topology::build(mesh)?;
    analyze_with_topology(mesh, &topo)
}

/// Analyses a validated mesh whose topology is already known.
pub fn analyze_with_topology(mesh: &Mesh, topo: &Topology) -> Result<Analysis, GiaError> {
    Analyzer::default().run(mesh, topo)
}

/// The exact intersection segment of triangles `a` and `b` of a validated mesh (`None` when they
/// do not cross, or share an edge). Symmetric in `a` and `b`.
pub fn intersect_triangles(mesh: &Mesh, topo: &Topology, a: u32, b: u32) -> Option<Segment> {
    NarrowContext {
        mesh,
        topo,
        planes: &[],
        flat: &[],
        weld: &[],
    }
    .intersect(a, b)
}

/// Reusable analysis state for one mesh generation: the BVH (refitted between frames, not
/// rebuilt), the previous frame's positions and segments, and buffers.
///
/// [`Analyzer::run`] is incremental: a triangle pair whose six vertices did not move (bitwise)
/// keeps last frame's segment, so only pairs with a moved triangle are tested again; the result is
/// exactly what [`Analyzer::run_full`] gives (segments are kept sorted by triangle pair, so path
/// order does not depend on which pairs were retested). Call [`Analyzer::reset`] when the topology
/// changes (a new mesh generation).
///
/// A frame as a simulator sends it (f32 positions) goes through [`Analyzer::load`], which returns
/// the [`LoadedFrame`] that [`Analyzer::run_loaded`] takes: the analysis lent out, without a copy.
#[derive(Default)]
pub struct Analyzer {
    broad: BroadPhase,
    candidates: Vec<[u32; 2]>,
    planes: Vec<PlaneFilter>,
    flat: super::flat_fans::FlatFans,
    /// The last analysed frame's positions, as f64 (after a frame given to [`Analyzer::run`] as
    /// it is) or as f32 in `wire_prev` (after one given to [`Analyzer::run_loaded`]).
    prev_positions: Vec<[f64; 3]>,
    wire_prev: Vec<f32>,
    prev_kind: PrevKind,
    /// Counts loads and runs: a [`LoadedFrame`] is this frame's when it carries the count of the
    /// load that made it and nothing ran or loaded since (then `moved_vertex` is its).
    stamp: u64,
    moved_vertex: Vec<bool>,
    moved_tri: Vec<bool>,
    touched: Vec<bool>,
    /// The last frame's segments on the cut-open sheets (for a mesh with seams; without seams
    /// they are kept in `out.segments`).
    segments: Vec<Segment>,
    /// Whether the last frame's segments are in `segments` (the mesh had seams).
    kept_cut: bool,
    fresh: Vec<Segment>,
    /// The last frame's analysis, lent out by [`Analyzer::run_loaded`].
    out: Analysis,
    regions: regions::RegionCache,
    /// The cut mesh of a mesh with seams (see [`crate::mesh::sheets`]), kept between frames.
    cut: Mesh,
}

/// A frame's positions loaded into a mesh and checked by [`Analyzer::load`]: hand it to
/// [`Analyzer::run_loaded`] with the same mesh, its positions untouched, to analyse that frame
/// without comparing its positions again. It is used up by the run; one whose analyzer loaded or
/// ran another frame since, or given with another mesh buffer, is not trusted (that run compares
/// the positions itself, with the same result).
#[must_use = "a loaded frame is analysed by `Analyzer::run_loaded`"]
#[derive(Debug)]
pub struct LoadedFrame {
    stamp: u64,
    /// The address of the mesh's positions (compared, never read through).
    positions: usize,
    vertices: usize,
}

/// The last analysed frame's positions (the copy `kind` names), if there is one for `nv`
/// vertices.
fn previous<'a>(
    kind: PrevKind,
    f64s: &'a [[f64; 3]],
    f32s: &'a [f32],
    nv: usize,
) -> Option<Previous<'a>> {
    let p = match kind {
        PrevKind::None => return None,
        PrevKind::F64 => Previous::F64(f64s),
        PrevKind::F32 => Previous::F32(f32s),
    };
    (p.len() == nv).then_some(p)
}

/// Flags the triangles of `mesh` with a vertex flagged in `moved_vertex` (one sequential pass:
/// it is bound by memory, and faster than the rayon pool's split and collect).
fn moved_triangles(mesh: &Mesh, moved_vertex: &[bool], out: &mut Vec<bool>) {
    out.clear();
    out.extend(mesh.triangles.iter().map(|t| {
        moved_vertex[t[0] as usize] | moved_vertex[t[1] as usize] | moved_vertex[t[2] as usize]
    }));
}

/// Which copy of the last analysed frame's positions the analyzer holds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
enum PrevKind {
    #[default]
    None,
    F64,
    F32,
}

impl Analyzer {
    /// An analyzer with other box margins for its incremental frames (performance only: the
    /// results do not depend on them).
    pub fn with_box_margins(margins: BoxMargins) -> Self {
        let mut a = Analyzer::default();
        a.broad.margins = margins;
        a
    }

    /// Forgets everything kept for the current mesh generation; call it when the topology changes.
    pub fn reset(&mut self) {
        self.broad.reset();
        self.flat.reset();
        self.prev_kind = PrevKind::None;
        self.stamp = self.stamp.wrapping_add(1);
        self.segments.clear();
        self.out.segments.clear();
        self.regions.clear();
        self.cut = Mesh::default();
    }

    /// Loads a frame's positions as a simulator sends them (`flat`: x, y, z per vertex as f32,
    /// `3 * mesh.vertex_count()` values) into `mesh.positions`, widened exactly to f64, and checks
    /// them: every value finite, and no triangle with collinear or repeated corners (decided
    /// exactly; after a frame loaded this way and analysed, only the triangles with a vertex that
    /// moved since are checked, the others were checked then). One pass reads the frame and the
    /// last frame's f32 copy, writes the f64 positions where they differ and notes which vertices
    /// moved, so the [`Analyzer::run_loaded`] given the returned [`LoadedFrame`] does not compare
    /// positions again and keeps the frame as f32 (half the bytes). With `parallel`, a large
    /// frame's pass is split over the rayon pool.
    ///
    /// `mesh` may be any mesh of the generation (the one loaded last time or another: its
    /// positions are compared, not trusted); it must have valid indices (as [`validate`] checks);
    /// its uvs are not looked at. On an error the positions are partly loaded, and the next frame
    /// is compared with the last analysed one.
    pub fn load(
        &mut self,
        flat: &[f32],
        mesh: &mut Mesh,
        parallel: bool,
    ) -> Result<LoadedFrame, MeshError> {
        self.stamp = self.stamp.wrapping_add(1);
        let nv = mesh.vertex_count();
        if flat.len() != 3 * nv {
            return Err(MeshError::PositionCountMismatch {
                values: flat.len(),
                vertices: nv,
            });
        }
        self.moved_vertex.resize(nv, true);
        let previous = previous(self.prev_kind, &self.prev_positions, &self.wire_prev, nv);
        let scan = frame_load::widen_compare(
            flat,
            previous,
            &mut mesh.positions,
            &mut self.moved_vertex,
            parallel,
        );
        if scan.bad {
            // Only on the error path: the first offender, for the reason.
            let i = flat.iter().position(|x| !x.is_finite()).unwrap_or(0);
            return Err(MeshError::NonFinite {
                what: "vertex",
                index: i / 3,
                value: flat.get(i).map_or(String::new(), |x| x.to_string()),
            });
        }
        // The triangles with a moved vertex, for the check below and for the analysis after it.
        if scan.moved == 0 {
            self.moved_tri.clear();
            self.moved_tri.resize(mesh.triangle_count(), false);
        } else {
            moved_triangles(mesh, &self.moved_vertex, &mut self.moved_tri);
        }
        // Every triangle is checked unless the last analysed frame was loaded (and so checked)
        // here; then only those that moved since.
        let check_all = self.prev_kind != PrevKind::F32;
        if scan.moved > 0 || check_all {
            let moved = (!check_all).then_some(self.moved_tri.as_slice());
            if let Some(t) = frame_load::first_degenerate(mesh, moved) {
                return Err(MeshError::ZeroArea {
                    triangle: t,
                    vertices: mesh.triangles[t],
                });
            }
        }
        Ok(LoadedFrame {
            stamp: self.stamp,
            positions: mesh.positions.as_ptr() as usize,
            vertices: nv,
        })
    }

    /// Analyses the frame `frame` loaded into `mesh` (validated, with topology `topo`), reusing
    /// what did not move since the last call. The analysis is lent, not copied: it stays the
    /// analyzer's until its next run.
    pub fn run_loaded(
        &mut self,
        frame: LoadedFrame,
        mesh: &Mesh,
        topo: &Topology,
    ) -> Result<&Analysis, GiaError> {
        let loaded = frame.stamp == self.stamp
            && frame.positions == mesh.positions.as_ptr() as usize
            && frame.vertices == mesh.vertex_count();
        self.analyse(mesh, topo, true, loaded)?;
        Ok(&self.out)
    }

    /// Analyses `mesh` (validated, with topology `topo`), reusing what did not move since the last
    /// call.
    pub fn run(&mut self, mesh: &Mesh, topo: &Topology) -> Result<Analysis, GiaError> {
        self.analyse(mesh, topo, true, false)?;
        Ok(self.owned())
    }

    /// Analyses `mesh` from scratch (the tree is still reused).
    pub fn run_full(&mut self, mesh: &Mesh, topo: &Topology) -> Result<Analysis, GiaError> {
        self.analyse(mesh, topo, false, false)?;
        Ok(self.owned())
    }

    /// The last analysis as a value of its own (the segments are copied: the next frame starts
    /// from them).
    fn owned(&mut self) -> Analysis {
        let a = &mut self.out;
        Analysis {
            vertices: a.vertices,
            triangles: a.triangles,
            components: a.components,
            segments: a.segments.clone(),
            intersecting_pairs: std::mem::take(&mut a.intersecting_pairs),
            paths: std::mem::take(&mut a.paths),
            timings: a.timings,
        }
    }

    /// The last run's analysis, as [`Analyzer::run_loaded`] lent it (its pairs and paths are
    /// empty after [`Analyzer::run`] or [`Analyzer::run_full`], which hand them out).
    pub fn last(&self) -> &Analysis {
        &self.out
    }

    /// Number of paths of the last run whose inside region was taken from the previous frame
    /// (their course over the mesh did not change); 0 after a full run.
    pub fn reused_regions(&self) -> usize {
        self.regions.reused
    }

    /// Number of triangles retested in the last run: those that moved, or all of them after a full
    /// run or a frame where most vertices left their boxes (see [`BoxMargins`]).
    pub fn moved_triangles(&self) -> usize {
        self.moved_tri.iter().filter(|&&m| m).count()
    }

    /// Analyses `mesh` into `self.out` (`loaded`: `moved_vertex` is this frame's, found while
    /// loading it); one with seams is analysed cut open into its sheets and the result said in
    /// the input's vertices (triangles are the same in both).
    fn analyse(
        &mut self,
        mesh: &Mesh,
        topo: &Topology,
        incremental: bool,
        loaded: bool,
    ) -> Result<(), GiaError> {
        // Called from outside the thread pool, the analysis moves into it as one job: its
        // parallel steps then split on a worker instead of each waking the pool and waiting.
        if rayon::current_thread_index().is_some() {
            return self.analyse_in_pool(mesh, topo, incremental, loaded);
        }
        rayon::scope(|_| self.analyse_in_pool(mesh, topo, incremental, loaded))
    }

    /// [`Self::analyse`], on a worker thread of the pool.
    fn analyse_in_pool(
        &mut self,
        mesh: &Mesh,
        topo: &Topology,
        incremental: bool,
        loaded: bool,
    ) -> Result<(), GiaError> {
        self.stamp = self.stamp.wrapping_add(1);
        // The last frame's segments are where this mesh keeps them, or the frame is a full one.
        let cut_open = topo.sheets.is_some();
        let incremental = incremental && self.kept_cut == cut_open;
        self.kept_cut = cut_open;
        let Some(sheets) = topo.sheets.as_deref() else {
            let mut kept = std::mem::take(&mut self.out.segments);
            let result = self.analyse_sheets(mesh, topo, &[], incremental, loaded, &mut kept);
            if result.is_err() {
                kept.clear();
            }
            self.out.segments = kept;
            return result;
        };
        let mut cut = std::mem::take(&mut self.cut);
        sheets.load(mesh, &mut cut);
        let mut kept = std::mem::take(&mut self.segments);
        let result = self.analyse_sheets(
            &cut,
            &sheets.topology,
            &sheets.input_vertex,
            incremental,
            loaded,
            &mut kept,
        );
        match result {
            Ok(()) => {
                self.out.segments.clone_from(&kept);
                super::sheet_results::to_input(&mut self.out, mesh, sheets, topo.component_count);
            }
            Err(_) => kept.clear(),
        }
        self.segments = kept;
        self.cut = cut;
        result
    }

    /// Analyses `mesh` into `self.out`, its segments kept in `segments` (last frame's on entry).
    fn analyse_sheets(
        &mut self,
        mesh: &Mesh,
        topo: &Topology,
        weld: &[u32],
        incremental: bool,
        loaded: bool,
        segments: &mut Vec<Segment>,
    ) -> Result<(), GiaError> {
        use rayon::prelude::*;
        let t0 = Instant::now();
        let n = mesh.triangle_count();
        let nv = mesh.vertex_count();
        let loaded = loaded && self.moved_vertex.len() == nv;
        let previous = previous(self.prev_kind, &self.prev_positions, &self.wire_prev, nv)
            .filter(|_| incremental && self.moved_tri.len() == n);
        let incremental = self.broad.update_boxes(mesh, topo, previous) && previous.is_some();
        // A frame where most of the cloth left its boxes (fast motion) costs least as a full
        // one; the boxes just given keep their margins for the frames after it.
        let incremental = incremental && !self.broad.mostly_escaped();
        if incremental {
            if !loaded {
                let prev = previous.expect("incremental frames have a previous one");
                self.moved_vertex.clear();
                self.moved_vertex.par_extend(
                    mesh.positions
                        .par_iter()
                        .enumerate()
                        .map(|(v, a)| a.map(f64::to_bits) != prev.get(v).map(f64::to_bits)),
                );
                moved_triangles(mesh, &self.moved_vertex, &mut self.moved_tri);
            }
            // Flat flags depend on a vertex's star: recompute for vertices of moved triangles.
            self.touched.clear();
            self.touched.resize(mesh.vertex_count(), false);
            for (t, tri) in mesh.triangles.iter().enumerate() {
                if self.moved_tri[t] {
                    for &v in tri {
                        self.touched[v as usize] = true;
                    }
                }
            }
            self.flat.update(mesh, topo, &self.touched);
        } else {
            self.moved_tri.clear();
            self.moved_tri.resize(n, true);
            self.flat.compute(mesh, topo);
        }
        let moved = incremental.then_some(self.moved_tri.as_slice());
        self.broad
            .candidates(mesh, topo, &self.flat.flat, moved, &mut self.candidates);
        let t1 = Instant::now();
        if incremental && self.planes.len() == n {
            tri_tri::update_triangle_planes(mesh, &self.moved_tri, &mut self.planes);
        } else {
            tri_tri::triangle_planes(mesh, &mut self.planes);
        }
        let ctx = NarrowContext {
            mesh,
            topo,
            planes: &self.planes,
            flat: &self.flat.flat,
            weld,
        };
        tri_tri::intersect_pairs(&ctx, &self.candidates, &mut self.fresh);
        if incremental {
            let mt = &self.moved_tri;
            segments.retain(|s| !mt[s.tris[0] as usize] && !mt[s.tris[1] as usize]);
            segments.append(&mut self.fresh);
        } else {
            std::mem::swap(segments, &mut self.fresh);
            self.fresh.clear();
        }
        segments.par_sort_unstable_by_key(|s| s.tris);
        let segments = &*segments;
        let t2 = Instant::now();
        let chains = match chains::assemble(topo, segments) {
            Ok(c) => c,
            Err(e) => {
                // This frame's segments, planes and boxes are already kept: start over, so the
                // next frame is not compared with a frame that was never analysed.
                self.reset();
                return Err(e);
            }
        };
        let mut paths = classify::classify(mesh, topo, segments, &chains);
        let t3 = Instant::now();
        regions::inside_regions_reusing(mesh, topo, &mut paths, &mut self.regions, incremental);
        let t4 = Instant::now();
        let out = &mut self.out;
        out.intersecting_pairs.clear();
        out.intersecting_pairs
            .extend(segments.iter().map(|s| s.tris));
        out.intersecting_pairs.dedup();
        if loaded {
            // Every position is an f32 widened: keep the frame as f32, rewriting only the
            // vertices that moved when the last frame was kept that way too.
            let same_kind = incremental && self.prev_kind == PrevKind::F32;
            let moved = same_kind.then_some(self.moved_vertex.as_slice());
            frame_load::store_f32(&mesh.positions, moved, &mut self.wire_prev);
            self.prev_kind = PrevKind::F32;
        } else {
            self.prev_positions.clear();
            self.prev_positions.extend_from_slice(&mesh.positions);
            self.prev_kind = PrevKind::F64;
        }
        let ms = |a: Instant, b: Instant| (b - a).as_secs_f64() * 1e3;
        let out = &mut self.out;
        out.vertices = mesh.vertex_count();
        out.triangles = n;
        out.components = topo.component_count;
        out.paths = paths;
        out.timings = Timings {
            broad: ms(t0, t1),
            narrow: ms(t1, t2),
            paths: ms(t2, t3),
            regions: ms(t3, t4),
            total: ms(t0, Instant::now()),
        };
        Ok(())
    }
}
