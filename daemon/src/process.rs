//! The one call per frame that the daemon makes into the engine: analysis + response.
//!
//! [`FrameProcessor`] is the seam: the daemon owns the ports, the header checks and the mesh
//! state, and hands each frame's positions, as they lie in shared memory, to a processor that
//! loads and checks them and returns per-vertex forces, displacements and flags with the report
//! numbers. [`GiaProcessor`] is the real one (the incremental
//! [`Analyzer`](untangle_engine::gia::Analyzer), then the response); tests and the overhead benchmark use
//! [`NullProcessor`].

use crate::validate_frame::{check_finite, FrameError};
use std::time::Instant;
use untangle_engine::gia::{Analysis, Analyzer, GiaError};
use untangle_engine::mesh::{validate, Mesh, MeshError, Topology};
use untangle_engine::response::{CouplingReport, Physics, Responder, ResponseSettings};

/// What the engine computed for one frame. Buffers are reused between frames.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FrameOutput {
    /// Force per vertex.
    pub forces: Vec<[f32; 3]>,
    /// Velocity change per vertex (physical units; zero otherwise).
    pub velocities: Vec<[f32; 3]>,
    /// Displacement per vertex.
    pub displacements: Vec<[f32; 3]>,
    /// Flag bits per vertex (`untangle_proto::flags`).
    pub flags: Vec<u32>,
    /// Intersecting triangle pairs.
    pub intersecting_pairs: u32,
    /// Intersection segments.
    pub segments: u32,
    /// Paths per kind, in `PathKind::ALL` order.
    pub path_counts: [u32; 7],
    /// Milliseconds: load (positions widened and checked), broad, narrow, paths, regions,
    /// response, total.
    pub timings_ms: [f32; 7],
    /// When `sparse`: the only vertices whose force, displacement or flags may be nonzero (all
    /// others are zero). The daemon then writes only these (and clears last time's) into a reused
    /// shared-memory sample instead of all V corrections.
    pub touched: Vec<u32>,
    /// Whether `touched` is complete.
    pub sparse: bool,
    /// Whether the corrections are in physical units (`untangle_proto::units::PHYSICAL`).
    pub physical: bool,
    /// The time step the corrections are for (0 in response units).
    pub dt: f64,
    /// The closed loop's numbers (physical units).
    pub coupling: CouplingReport,
}

impl FrameOutput {
    /// Zeroes the per-vertex buffers, sized for `n` vertices (no allocation once grown).
    pub fn reset(&mut self, n: usize) {
        self.forces.clear();
        self.forces.resize(n, [0.0; 3]);
        self.velocities.clear();
        self.velocities.resize(n, [0.0; 3]);
        self.displacements.clear();
        self.displacements.resize(n, [0.0; 3]);
        self.flags.clear();
        self.flags.resize(n, 0);
        self.touched.clear();
        self.sparse = true;
        self.reset_report();
    }

    /// Zeroes the entries listed in `touched` (and the report), keeping the buffers: O(touched)
    /// when the buffers already have `n` entries, a full [`FrameOutput::reset`] otherwise.
    pub fn reset_touched(&mut self, n: usize) {
        if !self.sparse
            || self.forces.len() != n
            || self.velocities.len() != n
            || self.displacements.len() != n
            || self.flags.len() != n
        {
            self.reset(n);
            return;
        }
        for &i in &self.touched {
            let i = i as usize;
            self.forces[i] = [0.0; 3];
            self.velocities[i] = [0.0; 3];
            self.displacements[i] = [0.0; 3];
            self.flags[i] = 0;
        }
        self.touched.clear();
        self.reset_report();
    }

    /// Rebuilds `touched` by scanning every vertex (for a response that writes densely).
    pub fn collect_touched(&mut self) {
        self.touched.clear();
        for i in 0..self.forces.len() {
            if self.forces[i] != [0.0; 3]
                || self.velocities[i] != [0.0; 3]
                || self.displacements[i] != [0.0; 3]
                || self.flags[i] != 0
            {
                self.touched.push(i as u32);
            }
        }
        self.sparse = true;
    }

    fn reset_report(&mut self) {
        self.intersecting_pairs = 0;
        self.segments = 0;
        self.path_counts = [0; 7];
        self.timings_ms = [0.0; 7];
        self.physical = false;
        self.dt = 0.0;
        self.coupling = CouplingReport::default();
    }

    /// Fills the report numbers from an analysis.
    pub fn set_report(&mut self, a: &Analysis) {
        self.intersecting_pairs = a.intersecting_pairs.len().min(u32::MAX as usize) as u32;
        self.segments = a.segments.len().min(u32::MAX as usize) as u32;
        for (c, n) in self.path_counts.iter_mut().zip(a.kind_counts()) {
            *c = n.min(u32::MAX as usize) as u32;
        }
        let t = &a.timings;
        self.timings_ms[1] = t.broad as f32;
        self.timings_ms[2] = t.narrow as f32;
        self.timings_ms[3] = t.paths as f32;
        self.timings_ms[4] = t.regions as f32;
    }
}

/// Analysis and response of one frame, with state kept across the frames of one mesh generation.
pub trait FrameProcessor {
    /// A new mesh generation begins: drop per-mesh state (the BVH, caches).
    fn set_mesh(&mut self, mesh: &Mesh, topo: &Topology);
    /// The simulator's masses, time step and thickness for this mesh generation (call after
    /// [`FrameProcessor::set_mesh`]; checked by the caller).
    fn set_physics(&mut self, _physics: &Physics) {}
    /// The time step of the next frames (0: the one [`FrameProcessor::set_physics`] gave).
    fn set_frame_dt(&mut self, _dt: f64) {}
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
    fn set_mesh(&mut self, _mesh: &Mesh, _topo: &Topology) {}
    fn process(
        &mut self,
        flat: &[f32],
        mesh: &mut Mesh,
        _topo: &Topology,
    ) -> Result<&FrameOutput, FrameError> {
        let t0 = Instant::now();
        self.out.reset_touched(mesh.vertex_count());
        check_finite(flat)?;
        let ms = t0.elapsed().as_secs_f64() as f32 * 1e3;
        self.out.timings_ms[0] = ms;
        self.out.timings_ms[6] = ms;
        Ok(&self.out)
    }
}

/// The engine: the positions loaded and checked exactly, the incremental GIA, then the response
/// (RBF correspondence, forces, boundary push, CCD masks, displacements).
///
/// The load is the analysis' own first stage ([`Analyzer::load_frame`]): one pass over the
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
}

impl FrameProcessor for GiaProcessor {
    fn set_mesh(&mut self, mesh: &Mesh, topo: &Topology) {
        self.analyzer.reset();
        self.responder.set_mesh(mesh, topo);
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
        self.out.reset_touched(mesh.vertex_count());
        self.analyzer
            .load_frame(flat, mesh, self.parallel_load)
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
        let analysis = self.analyzer.run(mesh, topo).map_err(|e| match e {
            GiaError::Mesh(m) => FrameError::InvalidMesh(m),
            other => FrameError::AnalysisFailed(other.to_string()),
        })?;
        self.out.set_report(&analysis);
        let t2 = Instant::now();
        // A clean frame has nothing to correct: the outputs stay zero (and sparse), and neither
        // the response nor the O(V) copy runs, unless the closed loop still holds a path that
        // cleared apart, or must see that the last frame's paths cleared.
        let physical = self.physics.is_physical();
        let has_paths = !analysis.paths.is_empty();
        // (A simulator without self-collision has its layers kept apart every frame.)
        let keeping = self.physics.self_contact == untangle_engine::response::SelfContact::Daemon;
        if has_paths || (physical && (keeping || self.had_paths || self.responder.is_settling())) {
            let response = self
                .responder
                .run_with(mesh, topo, &analysis, &self.settings, &self.physics)
                .map_err(|e| FrameError::AnalysisFailed(e.to_string()))?;
            self.out.coupling = response.coupling;
            // Copy only what the response wrote (O(touched), not O(V)).
            let response = self.responder.response();
            for &v in self.responder.touched() {
                let i = v as usize;
                self.out.forces[i] = response.forces[i];
                self.out.velocities[i] = response.velocities[i];
                self.out.displacements[i] = response.displacements[i];
                self.out.flags[i] = response.flags[i];
                self.out.touched.push(v);
            }
            self.out.sparse = true;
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
        self.out.timings_ms[0] = ms(t0, t1);
        self.out.timings_ms[5] = ms(t2, t3);
        self.out.timings_ms[6] = ms(t0, t3);
        Ok(&self.out)
    }
}
