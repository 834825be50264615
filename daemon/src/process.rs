//! The one call per frame that the daemon makes into the engine: analysis + response.
//!
//! [`FrameProcessor`] is the seam: the daemon owns the ports, the header checks and the mesh
//! state, and hands each frame's positions, as they lie in shared memory, to a processor that
//! loads and checks them and returns the nonzero corrections (vertex, force, velocity,
//! displacement, flags) with the report numbers. [`GiaProcessor`] is the real one (the incremental
//! [`Analyzer`](untangle_engine::gia::Analyzer), then the response); tests and the overhead benchmark use
//! [`NullProcessor`].

use crate::validate_frame::{check_finite, FrameError};
use std::time::Instant;
use untangle_engine::gia::{Analysis, Analyzer, GiaError};
use untangle_engine::mesh::{validate, Mesh, MeshError, Topology};
use untangle_engine::response::{Correction, CouplingReport, Physics, Responder, ResponseSettings};
use untangle_proto::{timing, units, CorrectionsHeader, VertexCorrection};

/// Milliseconds each stage of a frame took, as the corrections header carries them (its
/// `timings_ms`, slots `untangle_proto::timing`; the daemon adds `DAEMON_TOTAL`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrameTimings {
    /// The positions widened and checked (see [`timing::LOAD`]).
    pub load: f32,
    /// The broad phase of the analysis.
    pub broad_phase: f32,
    /// Exact triangle/triangle tests.
    pub narrow_phase: f32,
    /// Segments chained into paths and classified.
    pub paths: f32,
    /// Inside regions.
    pub regions: f32,
    /// The response.
    pub response: f32,
    /// The processor's whole time for the frame.
    pub analysis_total: f32,
}

impl FrameTimings {
    /// Writes every slot but `DAEMON_TOTAL` of a header's `timings_ms`.
    pub fn write_into(&self, slots: &mut [f32; 8]) {
        slots[timing::LOAD] = self.load;
        slots[timing::BROAD_PHASE] = self.broad_phase;
        slots[timing::NARROW_PHASE] = self.narrow_phase;
        slots[timing::PATHS] = self.paths;
        slots[timing::REGIONS] = self.regions;
        slots[timing::RESPONSE] = self.response;
        slots[timing::ANALYSIS_TOTAL] = self.analysis_total;
    }
}

/// What the engine computed for one frame: the nonzero corrections, sparse, and the report
/// numbers. Buffers are reused between frames.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FrameOutput {
    /// Vertices of the mesh (the length of the corrections payload).
    pub vertex_count: usize,
    /// The vertices with a nonzero correction, each once with it; every other vertex's
    /// correction is zero.
    pub corrections: Vec<Correction>,
    /// How many of `corrections` have flags set.
    pub flagged_vertices: u32,
    /// Intersecting triangle pairs.
    pub intersecting_pairs: u32,
    /// Intersection segments.
    pub segments: u32,
    /// Paths per kind, in `PathKind::ALL` order.
    pub path_counts: [u32; 7],
    /// How long each stage took.
    pub timings: FrameTimings,
    /// Whether the corrections are in physical units (`untangle_proto::units::PHYSICAL`).
    pub physical: bool,
    /// The time step the corrections are for (0 in response units).
    pub dt: f64,
    /// The closed loop's numbers (physical units).
    pub coupling: CouplingReport,
}

impl FrameOutput {
    /// No corrections and a zero report, for a mesh of `n` vertices (no allocation once grown).
    pub fn clear(&mut self, n: usize) {
        self.vertex_count = n;
        self.corrections.clear();
        self.flagged_vertices = 0;
        self.intersecting_pairs = 0;
        self.segments = 0;
        self.path_counts = [0; 7];
        self.timings = FrameTimings::default();
        self.physical = false;
        self.dt = 0.0;
        self.coupling = CouplingReport::default();
    }

    /// Makes this a copy of `other`, reusing this one's buffer.
    pub fn copy_from(&mut self, other: &FrameOutput) {
        self.vertex_count = other.vertex_count;
        self.corrections.clear();
        self.corrections.extend_from_slice(&other.corrections);
        self.flagged_vertices = other.flagged_vertices;
        self.intersecting_pairs = other.intersecting_pairs;
        self.segments = other.segments;
        self.path_counts = other.path_counts;
        self.timings = other.timings;
        self.physical = other.physical;
        self.dt = other.dt;
        self.coupling = other.coupling;
    }

    /// Adds vertex `vertex`'s correction (a vertex not listed yet).
    pub fn push(&mut self, vertex: u32, value: VertexCorrection) {
        self.flagged_vertices += u32::from(value.flags != 0);
        self.corrections.push(Correction { vertex, value });
    }

    /// Fills the report numbers from an analysis.
    pub fn set_report(&mut self, a: &Analysis) {
        self.intersecting_pairs = a.intersecting_pairs.len().min(u32::MAX as usize) as u32;
        self.segments = a.segments.len().min(u32::MAX as usize) as u32;
        for (c, n) in self.path_counts.iter_mut().zip(a.kind_counts()) {
            *c = n.min(u32::MAX as usize) as u32;
        }
        let t = &a.timings;
        self.timings.broad_phase = t.broad as f32;
        self.timings.narrow_phase = t.narrow as f32;
        self.timings.paths = t.paths as f32;
        self.timings.regions = t.regions as f32;
    }

    /// Writes the report into a corrections header (all but its identity, status and
    /// `DAEMON_TOTAL`).
    pub fn write_header(&self, header: &mut CorrectionsHeader) {
        header.intersecting_pairs = self.intersecting_pairs;
        header.segments = self.segments;
        header.path_counts[..7].copy_from_slice(&self.path_counts);
        header.flagged_vertices = self.flagged_vertices;
        self.timings.write_into(&mut header.timings_ms);
        header.units = if self.physical {
            units::PHYSICAL
        } else {
            units::RESPONSE
        };
        header.dt = self.dt as f32;
        let c = &self.coupling;
        header.tracked_paths = c.tracked_paths;
        header.shrinking_paths = c.shrinking_paths;
        header.stalled_paths = c.stalled_paths;
        header.oldest_path_frames = c.oldest_path_frames;
        header.settling_vertices = c.settling_vertices;
        header.max_step = c.max_step;
        header.kept_apart = c.kept_apart;
    }
}

/// Analysis and response of one frame, with state kept across the frames of one mesh generation.
///
/// The daemon keeps one processor per client: the one given to `serve` is the model, and each
/// client gets its own from [`FrameProcessor::new_client`]. Clients' frames run on the rayon
/// pool, so a processor is `Send`.
pub trait FrameProcessor: Send {
    /// A fresh processor with this one's settings, for the new client `client`
    /// (`MeshHeader::client_id`).
    fn new_client(&self, client: u32) -> Box<dyn FrameProcessor>;
    /// A new mesh generation begins: drop per-mesh state (the BVH, caches).
    fn set_mesh(&mut self, mesh: &Mesh, topo: &Topology);
    /// The simulator's masses, time step and thickness for this mesh generation (call after
    /// [`FrameProcessor::set_mesh`]; checked by the caller).
    fn set_physics(&mut self, _physics: &Physics) {}
    /// The time step of the next frames (0: the one [`FrameProcessor::set_physics`] gave).
    fn set_frame_dt(&mut self, _dt: f64) {}
    /// The simulator's number of the next frame (`StateHeader::frame`).
    fn set_frame_number(&mut self, _frame: u64) {}
    /// The next frame is not one step after the last one processed (frames were skipped or
    /// rejected in between): motion measured across them is not a step's.
    fn motion_unknown(&mut self) {}
    /// Processes one frame: `flat` is its positions as sent (x, y, z per vertex as f32, exactly
    /// `3 * mesh.vertex_count()` values: the daemon checked the count, not the values). The
    /// processor checks them (NaN and infinities are a [`FrameError::NonFinite`]) and loads them
    /// into `mesh.positions` as far as it needs them.
    fn process(
        &mut self,
        flat: &[f32],
        mesh: &mut Mesh,
        topo: &Topology,
    ) -> Result<&FrameOutput, FrameError>;
}

/// No analysis: checks that the positions are finite (without loading them) and answers zero
/// corrections. For measuring the daemon's own overhead, and for clients testing their coupling.
#[derive(Default)]
pub struct NullProcessor {
    out: FrameOutput,
}

impl FrameProcessor for NullProcessor {
    fn new_client(&self, _client: u32) -> Box<dyn FrameProcessor> {
        Box::new(NullProcessor::default())
    }
    fn set_mesh(&mut self, _mesh: &Mesh, _topo: &Topology) {}
    fn process(
        &mut self,
        flat: &[f32],
        mesh: &mut Mesh,
        _topo: &Topology,
    ) -> Result<&FrameOutput, FrameError> {
        let t0 = Instant::now();
        self.out.clear(mesh.vertex_count());
        check_finite(flat)?;
        let ms = t0.elapsed().as_secs_f64() as f32 * 1e3;
        self.out.timings.load = ms;
        self.out.timings.analysis_total = ms;
        Ok(&self.out)
    }
}

/// The engine: the positions loaded and checked exactly, the incremental GIA, then the response
/// (RBF correspondence, forces, boundary push, CCD masks, displacements).
///
/// The load is the analysis' own first stage ([`Analyzer::load`]): one pass over the
/// frame in shared memory widens it to f64, checks it is finite and finds the vertices that
/// moved since the last frame, so that only their triangles are checked for zero area and
/// retested; the whole mesh is validated once a generation, on its first frame.
#[derive(Default)]
pub struct GiaProcessor {
    analyzer: Analyzer,
    responder: Responder,
    settings: ResponseSettings,
    physics: Physics,
    mesh_dt: f64,
    /// Whether the last frame had paths (its clearing must reach the closed loop).
    had_paths: bool,
    parallel_load: bool,
    /// Whether this generation's mesh passed [`validate`] (on its first good frame).
    validated: bool,
    out: FrameOutput,
}

impl GiaProcessor {
    /// A processor with the given response gains (the `[response]` table of the daemon's
    /// settings).
    pub fn with_settings(settings: ResponseSettings) -> Self {
        GiaProcessor {
            settings,
            ..Default::default()
        }
    }

    /// Splits the load of large frames over the rayon pool (`ServeSettings::parallel_load`).
    pub fn with_parallel_load(mut self, parallel: bool) -> Self {
        self.parallel_load = parallel;
        self
    }

    /// A fresh processor with this one's settings and no state.
    pub fn fresh(&self) -> GiaProcessor {
        GiaProcessor::with_settings(self.settings.clone()).with_parallel_load(self.parallel_load)
    }

    /// The analysis of the last frame [`FrameProcessor::process`] answered (what it holds after
    /// an error is not meaningful).
    pub fn last_analysis(&self) -> &Analysis {
        self.analyzer.last()
    }

    /// The output of the last frame [`FrameProcessor::process`] answered.
    pub fn last_output(&self) -> &FrameOutput {
        &self.out
    }
}

impl FrameProcessor for GiaProcessor {
    fn new_client(&self, _client: u32) -> Box<dyn FrameProcessor> {
        Box::new(self.fresh())
    }
    fn set_mesh(&mut self, mesh: &Mesh, _topo: &Topology) {
        self.analyzer.reset();
        self.responder.set_mesh(mesh);
        self.validated = false;
        self.had_paths = false;
        self.physics = Physics::default();
        self.mesh_dt = 0.0;
    }

    fn set_physics(&mut self, physics: &Physics) {
        self.physics = physics.clone();
        self.mesh_dt = physics.dt;
    }

    fn set_frame_dt(&mut self, dt: f64) {
        self.physics.dt = if dt > 0.0 { dt } else { self.mesh_dt };
    }

    fn motion_unknown(&mut self) {
        self.responder.forget_motion();
    }

    fn process(
        &mut self,
        flat: &[f32],
        mesh: &mut Mesh,
        topo: &Topology,
    ) -> Result<&FrameOutput, FrameError> {
        let t0 = Instant::now();
        self.out.clear(mesh.vertex_count());
        let frame = self
            .analyzer
            .load(flat, mesh, self.parallel_load)
            .map_err(|e| match e {
                // The wire's own error, with the offending value.
                MeshError::NonFinite { .. } => check_finite(flat).err().unwrap_or_else(|| e.into()),
                e => e.into(),
            })?;
        if !self.validated {
            validate(mesh)?;
            self.validated = true;
        }
        let t1 = Instant::now();
        let analysis = self
            .analyzer
            .run_loaded(frame, mesh, topo)
            .map_err(|e| match e {
                GiaError::Mesh(m) => FrameError::InvalidMesh(m),
                other => FrameError::AnalysisFailed(other.to_string()),
            })?;
        self.out.set_report(analysis);
        let t2 = Instant::now();
        // A clean frame has nothing to correct: the outputs stay zero (and sparse), and neither
        // the response runs, unless the closed loop still holds a path that
        // cleared apart, or must see that the last frame's paths cleared.
        let physical = self.physics.is_physical();
        let has_paths = !analysis.paths.is_empty();
        // (A simulator without self-collision has its layers kept apart every frame.)
        let keeping = self.physics.self_contact == untangle_engine::response::SelfContact::Daemon;
        if has_paths || (physical && (keeping || self.had_paths || self.responder.is_settling())) {
            let response = self
                .responder
                .run_with(mesh, topo, analysis, &self.settings, &self.physics)
                .map_err(|e| FrameError::AnalysisFailed(e.to_string()))?;
            self.out.coupling = response.coupling;
            // Only what the response wrote (O(touched), not O(V)).
            let flagged = self.responder.corrections_into(&mut self.out.corrections);
            self.out.flagged_vertices = flagged.min(u32::MAX as usize) as u32;
            if physical {
                for t in self.responder.path_tracks() {
                    tracing::trace!(
                        path = t.path,
                        track = t.track,
                        age = t.age,
                        shrinking = t.shrinking,
                        gain = t.gain,
                        "path"
                    );
                }
            }
        } else {
            // No solve this frame: the positions it kept are no longer the last step's.
            self.responder.forget_motion();
        }
        if !physical {
            self.responder.forget_motion();
        }
        self.had_paths = has_paths;
        self.out.physical = physical;
        self.out.dt = if physical { self.physics.dt } else { 0.0 };
        let t3 = Instant::now();
        let ms = |a: Instant, b: Instant| (b - a).as_secs_f64() as f32 * 1e3;
        self.out.timings.load = ms(t0, t1);
        self.out.timings.response = ms(t2, t3);
        self.out.timings.analysis_total = ms(t0, t3);
        Ok(&self.out)
    }
}
