//! The whole response of one frame: correspondences, targets, forces, boundary push,
//! displacements and masks, with every buffer kept in a [`Responder`] between frames.

use super::correct::{Corners, Corrector, CouplingReport, Outputs, Pull};
use super::track::PathTrack;
use super::{
    boundary_push, displace, forces, masks, rbf, targets, BoundaryField, Physics, RbfError, RbfFit,
    ResponseSettings, SelfContact, Target, UvLocator, BOUNDARY_PUSH, SETTLING,
};
use crate::gia::{Analysis, Path, PathKind};
use crate::mesh::{Mesh, Topology};
use crate::vec3::Vec3;
use rayon::prelude::*;
use serde::Serialize;
use std::time::Instant;
use untangle_proto::VertexCorrection;

/// One vertex's correction, as the daemon writes it into shared memory.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Correction {
    /// The vertex.
    pub vertex: u32,
    /// Its force, velocity change, displacement and flags.
    pub value: VertexCorrection,
}

/// Wall-clock time of each response stage, in milliseconds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct ResponseTimings {
    /// RBF fits and target location.
    pub correspondence: f64,
    /// Eq. 4 forces (targets and sample points) and displacements.
    pub forces: f64,
    /// BI/BI boundary push.
    pub boundary: f64,
    /// CCD-disable mask.
    pub masks: f64,
    pub total: f64,
}

/// A path the response had to skip, and why.
#[derive(Clone, Debug, PartialEq)]
pub struct PathIssue {
    pub path: usize,
    pub error: ResponseError,
}

/// Why the response could not (fully) run.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ResponseError {
    /// The analysis was made on a different mesh.
    #[error("the analysis is of a mesh with {analysis_vertices} vertices and {analysis_triangles} triangles, but the mesh has {mesh_vertices} and {mesh_triangles}: analyse this mesh state first")]
    MeshMismatch {
        analysis_vertices: usize,
        analysis_triangles: usize,
        mesh_vertices: usize,
        mesh_triangles: usize,
    },
    /// A path refers to something that does not exist (an inconsistent analysis).
    #[error("path {path}: {what} out of range (the analysis does not belong to this mesh)")]
    BadIndex { path: usize, what: &'static str },
    /// The path's correspondence could not be fitted.
    #[error(transparent)]
    Rbf(#[from] RbfError),
}

/// The response of one frame. All per-vertex vectors have one entry per mesh vertex.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Response {
    /// Correction force per vertex; sums to zero. In physical units (masses and a time step
    /// known, [`Response::physical`]) a force for one step; otherwise response units
    /// (`stiffness` times a distance, see [`ResponseSettings`]).
    pub forces: Vec<[f32; 3]>,
    /// The same correction as a velocity change (world units / s); zero in response units.
    pub velocities: Vec<[f32; 3]>,
    /// The same correction as a position change for this step (world units). In response
    /// units the direct-separation displacement, zero outside inside regions.
    pub displacements: Vec<[f32; 3]>,
    /// CCD-disable flags per vertex ([`super::INSIDE`], [`super::NEAR_PATH`],
    /// [`BOUNDARY_PUSH`]); nonzero means "switch CCD off here".
    pub flags: Vec<u32>,
    /// Number of inside vertices that got a target.
    pub targets: usize,
    /// Number of sample points used for vertex-free inside regions.
    pub samples: usize,
    /// Number of BI/BI paths pushed toward the boundary.
    pub pushed_paths: usize,
    /// Paths that were skipped, with the reason.
    pub issues: Vec<PathIssue>,
    /// Whether the corrections are in physical units.
    pub physical: bool,
    /// The closed loop's numbers (physical units only).
    pub coupling: CouplingReport,
    pub timings: ResponseTimings,
}

/// Reusable response state: the uv BVH and boundary field of the current mesh (rebuilt when the
/// mesh's vertex, triangle or uv count changes, or after [`Responder::set_mesh`]) and every
/// scratch buffer, so steady-state frames allocate only the small per-path RBF systems.
#[derive(Default)]
pub struct Responder {
    mesh_key: Option<(usize, usize, usize)>,
    vertex_uvs: Vec<[f64; 2]>,
    locator: UvLocator,
    field: Option<BoundaryField>,
    acc: Vec<[f64; 3]>,
    dsum: Vec<[f64; 3]>,
    dcount: Vec<u32>,
    path_targets: Vec<Vec<Target>>,
    targets: Vec<Target>,
    tri_seen: Vec<u32>,
    va: Vec<u32>,
    vb: Vec<u32>,
    band: masks::BandScratch,
    touched: Touched,
    pulls: Vec<Pull>,
    held: Vec<u32>,
    corrector: Corrector,
    response: Response,
}

/// The vertices a frame wrote to (forces, displacements, flags): the next frame clears only
/// these, so a frame costs what its intersections cost, not what the mesh's size costs.
#[derive(Clone, Debug, Default)]
pub(crate) struct Touched {
    seen: Vec<bool>,
    list: Vec<u32>,
}

impl Touched {
    /// Forgets everything, for `n` vertices.
    pub(crate) fn reset(&mut self, n: usize) {
        self.seen.clear();
        self.seen.resize(n, false);
        self.list.clear();
    }

    #[inline]
    pub(crate) fn touch(&mut self, v: u32) {
        if let Some(s) = self.seen.get_mut(v as usize) {
            if !*s {
                *s = true;
                self.list.push(v);
            }
        }
    }

    #[cfg(test)]
    pub(crate) fn list(&self) -> &[u32] {
        &self.list
    }
}

/// One-shot response (builds a fresh [`Responder`]); a simulation loop keeps a `Responder`.
pub fn respond(
    mesh: &Mesh,
    topo: &Topology,
    analysis: &Analysis,
    settings: &ResponseSettings,
) -> Result<Response, ResponseError> {
    let mut r = Responder::default();
    r.run(mesh, topo, analysis, settings)?;
    Ok(r.take())
}

impl Responder {
    /// (Re)builds the per-mesh structures (uv BVH, per-vertex uvs; the boundary field lazily).
    /// Call it when a mesh's uvs change without its counts changing.
    pub fn set_mesh(&mut self, mesh: &Mesh) {
        self.corrector.reset();
        self.vertex_uvs = mesh.vertex_uvs();
        self.locator = UvLocator::build(mesh);
        self.field = None;
        self.mesh_key = Some(key(mesh));
    }

    /// The targets of the last frame (one per inside vertex that got one).
    pub fn targets(&self) -> &[Target] {
        &self.targets
    }

    /// The vertices the last frame wrote (every vertex whose force, displacement or flags may be
    /// nonzero; all others are zero), each once.
    pub fn touched(&self) -> &[u32] {
        &self.touched.list
    }

    /// How each path of the last frame relates to earlier frames (physical units only: the
    /// closed loop follows paths only when it has masses and a time step).
    pub fn path_tracks(&self) -> &[PathTrack] {
        &self.corrector.tracker.current
    }

    /// Forgets the measured motion (the next frame is not one step after the last one
    /// analysed, or this frame is not answered in physical units).
    pub fn forget_motion(&mut self) {
        self.corrector.forget_motion();
    }

    /// Whether a cleared path is still held apart: the next frame has corrections even if it
    /// has no path.
    pub fn is_settling(&self) -> bool {
        self.corrector.tracker.is_settling()
    }

    /// The last frame's response.
    pub fn response(&self) -> &Response {
        &self.response
    }

    /// Moves the last response out (the next frame allocates its buffers again).
    pub fn take(&mut self) -> Response {
        std::mem::take(&mut self.response)
    }

    /// Computes the response to `analysis` (an analysis of `mesh`, with topology `topo`), in
    /// response units.
    pub fn run(
        &mut self,
        mesh: &Mesh,
        topo: &Topology,
        analysis: &Analysis,
        settings: &ResponseSettings,
    ) -> Result<&Response, ResponseError> {
        self.run_with(mesh, topo, analysis, settings, &Physics::default())
    }

    /// Computes the response to `analysis` for a simulator with `physics`: in physical units
    /// when it declares masses and a time step ([`Physics::is_physical`]), with the closed loop
    /// across the frames of one responder (each path followed from frame to frame, its gain
    /// rising while it does not shrink, a cleared path held apart until it settles); else as
    /// [`Responder::run`].
    pub fn run_with(
        &mut self,
        mesh: &Mesh,
        topo: &Topology,
        analysis: &Analysis,
        settings: &ResponseSettings,
        physics: &Physics,
    ) -> Result<&Response, ResponseError> {
        let t0 = Instant::now();
        self.begin_frame(mesh, topo, analysis)?;

        // Correspondence and targets, one path per task (paths are independent); then the
        // sample-point forces of vertex-free regions.
        let fits = self.fit_paths(mesh, topo, analysis, settings);
        let ts = Instant::now();
        self.sample_forces(mesh, topo, analysis, settings, &fits);
        let t_sample = ms(ts, Instant::now());
        self.response.targets = self.targets.len();
        let t1 = Instant::now();

        self.target_forces(mesh, settings);
        let t2 = Instant::now();

        self.boundary_push(mesh, topo, analysis, settings, physics);
        let t3 = Instant::now();

        // CCD-disable mask (before the physical solve: the keeper leaves flagged vertices alone).
        let out = &mut self.response;
        masks::mark_inside(analysis, &mut out.flags, &mut self.touched);
        masks::mark_band(
            mesh,
            topo,
            analysis,
            settings,
            &mut out.flags,
            &mut self.touched,
            &mut self.band,
        );
        let t4 = Instant::now();

        out.physical = physics.is_physical();
        out.coupling = CouplingReport::default();
        if out.physical {
            self.physical(mesh, topo, analysis, settings, physics);
        }
        let t5 = Instant::now();
        self.response.timings = ResponseTimings {
            correspondence: ms(t0, t1) - t_sample,
            forces: ms(t1, t2) + t_sample + ms(t4, t5),
            boundary: ms(t2, t3),
            masks: ms(t3, t4),
            total: ms(t0, t5),
        };
        Ok(&self.response)
    }

    /// The nonzero corrections of the last frame, one entry a vertex (every vertex not listed
    /// has none), into `out`; returns how many of them have flags set.
    pub fn corrections_into(&self, out: &mut Vec<Correction>) -> usize {
        let r = &self.response;
        out.clear();
        let mut flagged = 0;
        out.extend(self.touched.list.iter().map(|&v| {
            let i = v as usize;
            flagged += usize::from(r.flags[i] != 0);
            Correction {
                vertex: v,
                value: VertexCorrection {
                    force: r.forces[i],
                    velocity: r.velocities[i],
                    displacement: r.displacements[i],
                    flags: r.flags[i],
                },
            }
        }));
        flagged
    }

    /// Checks that `analysis` is of `mesh`, rebuilds the per-mesh structures if the mesh
    /// changed, and clears what the last frame wrote (every buffer, when its size changed).
    fn begin_frame(
        &mut self,
        mesh: &Mesh,
        topo: &Topology,
        analysis: &Analysis,
    ) -> Result<(), ResponseError> {
        let (nv, nt) = (mesh.vertex_count(), mesh.triangle_count());
        if analysis.vertices != nv || analysis.triangles != nt || topo.tri_component.len() != nt {
            return Err(ResponseError::MeshMismatch {
                analysis_vertices: analysis.vertices,
                analysis_triangles: analysis.triangles,
                mesh_vertices: nv,
                mesh_triangles: nt,
            });
        }
        if self.mesh_key != Some(key(mesh)) {
            self.set_mesh(mesh);
        }
        let out = &mut self.response;
        out.issues.clear();
        out.targets = 0;
        out.samples = 0;
        out.pushed_paths = 0;
        if out.forces.len() != nv
            || out.velocities.len() != nv
            || out.displacements.len() != nv
            || out.flags.len() != nv
            || self.acc.len() != nv
            || self.touched.seen.len() != nv
        {
            reset(&mut out.forces, nv, [0.0; 3]);
            reset(&mut out.velocities, nv, [0.0; 3]);
            reset(&mut out.displacements, nv, [0.0; 3]);
            reset(&mut out.flags, nv, 0);
            reset(&mut self.acc, nv, [0.0; 3]);
            reset(&mut self.dsum, nv, [0.0; 3]);
            reset(&mut self.dcount, nv, 0);
            self.touched.reset(nv);
        } else {
            // Clear only what the last frame wrote.
            for &v in &self.touched.list {
                let v = v as usize;
                out.forces[v] = [0.0; 3];
                out.velocities[v] = [0.0; 3];
                out.displacements[v] = [0.0; 3];
                out.flags[v] = 0;
                self.acc[v] = [0.0; 3];
                self.dsum[v] = [0.0; 3];
                self.dcount[v] = 0;
                self.touched.seen[v] = false;
            }
            self.touched.list.clear();
        }
        self.targets.clear();
        self.pulls.clear();
        Ok(())
    }

    /// Each path's RBF correspondence with its partner and the targets of its inside vertices
    /// (into `path_targets`), one path per task: `None` for II and BI paths (they have none),
    /// else the fit and the partner's side, or why it could not be fitted.
    fn fit_paths(
        &mut self,
        mesh: &Mesh,
        topo: &Topology,
        analysis: &Analysis,
        settings: &ResponseSettings,
    ) -> Vec<Fit> {
        let (nv, nt) = (mesh.vertex_count(), mesh.triangle_count());
        let np = analysis.paths.len();
        if self.path_targets.len() < np {
            self.path_targets.resize_with(np, Vec::new);
        }
        let (locator, vertex_uvs) = (&self.locator, &self.vertex_uvs);
        analysis
            .paths
            .par_iter()
            .zip(self.path_targets[..np].par_iter_mut())
            .map(|(path, out_targets)| {
                out_targets.clear();
                if matches!(path.kind, PathKind::II | PathKind::BI) {
                    return None;
                }
                if let Err(e) = check_path(analysis, path, nv, nt) {
                    return Some(Err(e));
                }
                let partner = &analysis.paths[path.partner];
                let component = side_component(topo, partner);
                let count = settings.center_count(path.segment_tris.len().max(1));
                let (mut centers, mut values) = (Vec::new(), Vec::new());
                let fit = rbf::sample_centers(path, partner, count, &mut centers, &mut values)
                    .and_then(|()| RbfFit::fit(path.id, &centers, &values, settings));
                let fit = match fit {
                    Ok(f) => f,
                    Err(e) => return Some(Err(e.into())),
                };
                targets::compute_targets(
                    targets::Mapping {
                        mesh,
                        topo,
                        locator,
                        fit: &fit,
                        component,
                    },
                    vertex_uvs,
                    &path.inside_vertices,
                    path.id as u32,
                    out_targets,
                );
                Some(Ok((fit, component)))
            })
            .collect()
    }

    /// The paths that could not be fitted become issues; the fitted ones without an inside
    /// vertex get sample-point forces; every path's targets are gathered into `targets`.
    fn sample_forces(
        &mut self,
        mesh: &Mesh,
        topo: &Topology,
        analysis: &Analysis,
        settings: &ResponseSettings,
        fits: &[Fit],
    ) {
        let out = &mut self.response;
        for (path, fit) in analysis.paths.iter().zip(fits) {
            match fit {
                None => {}
                Some(Err(error)) => out.issues.push(PathIssue {
                    path: path.id,
                    error: error.clone(),
                }),
                Some(Ok((fit, component))) if path.inside_vertices.is_empty() => {
                    out.samples += forces::apply_sample_forces(
                        &mut forces::Accum {
                            acc: &mut self.acc,
                            touched: &mut self.touched,
                            dsum: &mut self.dsum,
                            dcount: &mut self.dcount,
                            pulls: &mut self.pulls,
                        },
                        targets::Mapping {
                            mesh,
                            topo,
                            locator: &self.locator,
                            fit,
                            component: *component,
                        },
                        path,
                        settings,
                        &mut self.tri_seen,
                    );
                }
                Some(Ok(_)) => {}
            }
        }
        for t in &self.path_targets[..analysis.paths.len()] {
            self.targets.extend_from_slice(t);
        }
    }

    /// Eq. 4 forces toward the targets, and the direct-separation displacements.
    fn target_forces(&mut self, mesh: &Mesh, settings: &ResponseSettings) {
        forces::apply_target_forces(
            &mut forces::Accum {
                acc: &mut self.acc,
                touched: &mut self.touched,
                dsum: &mut self.dsum,
                dcount: &mut self.dcount,
                pulls: &mut self.pulls,
            },
            mesh,
            &self.targets,
            settings,
        );
        displace::accumulate(
            mesh,
            &self.targets,
            settings.displacement_fraction,
            &mut self.dsum,
            &mut self.dcount,
        );
        displace::finish(
            &self.dsum,
            &self.dcount,
            &self.touched.list,
            &mut self.response.displacements,
        );
    }

    /// The BI/BI boundary push (eqs. 5-6) of each pair, then every accumulated force written
    /// out as f32.
    fn boundary_push(
        &mut self,
        mesh: &Mesh,
        topo: &Topology,
        analysis: &Analysis,
        settings: &ResponseSettings,
        physics: &Physics,
    ) {
        let (nv, nt) = (mesh.vertex_count(), mesh.triangle_count());
        for path in &analysis.paths {
            if path.kind != PathKind::BI {
                continue;
            }
            if let Err(error) = check_path(analysis, path, nv, nt) {
                self.response.issues.push(PathIssue {
                    path: path.id,
                    error,
                });
                continue;
            }
            let partner = &analysis.paths[path.partner];
            if partner.kind != PathKind::BI || partner.id == path.id {
                continue;
            }
            self.push_pair(mesh, topo, path, partner, settings, physics);
        }
        let out = &mut self.response;
        for &v in &self.touched.list {
            let a = self.acc[v as usize];
            out.forces[v as usize] = [a[0] as f32, a[1] as f32, a[2] as f32];
        }
    }

    /// One BI/BI pair: `path`'s segment vertices pushed along the partner's distance-to-boundary
    /// gradient, the partner's back (momentum conserved), and in physical units the pulls that
    /// carry the push.
    fn push_pair(
        &mut self,
        mesh: &Mesh,
        topo: &Topology,
        path: &Path,
        partner: &Path,
        settings: &ResponseSettings,
        physics: &Physics,
    ) {
        let field = self
            .field
            .get_or_insert_with(|| BoundaryField::build(mesh, topo));
        let f = boundary_push::average_over_path(mesh, topo, field, partner, settings);
        boundary_push::segment_vertices(mesh, path, &mut self.va);
        boundary_push::segment_vertices(mesh, partner, &mut self.vb);
        if self.va.is_empty() || self.vb.is_empty() {
            return;
        }
        let back = -(self.va.len() as f64) / self.vb.len() as f64;
        // In physical units each pushed vertex of this side pulls against one of the other
        // side's, at the step bound (the gain and the bound scale it).
        let fl = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
        if fl > 0.0 && fl.is_finite() {
            let [ta, tb, tc] = mesh.triangle_points(path.segment_tris[0] as usize);
            let h = ((Vec3(tb) - Vec3(ta)).norm()
                + (Vec3(tc) - Vec3(tb)).norm()
                + (Vec3(ta) - Vec3(tc)).norm())
                / 3.0;
            let step = settings.step_limit(physics.dt) * h / fl;
            for (i, &v) in self.va.iter().enumerate() {
                self.pulls.push(Pull {
                    a: Corners::vertex(v),
                    b: Corners::vertex(self.vb[i % self.vb.len()]),
                    goal: f.map(|x| x * step),
                    path: path.id as u32,
                    predicted: false,
                });
            }
        }
        let out = &mut self.response;
        for &v in &self.va {
            self.touched.touch(v);
            let a = &mut self.acc[v as usize];
            for k in 0..3 {
                a[k] += f[k];
            }
            out.flags[v as usize] |= BOUNDARY_PUSH;
        }
        for &v in &self.vb {
            self.touched.touch(v);
            let a = &mut self.acc[v as usize];
            for k in 0..3 {
                a[k] += back * f[k];
            }
            out.flags[v as usize] |= BOUNDARY_PUSH;
        }
        out.pushed_paths += 1;
    }
}

impl Responder {
    /// Corrections in physical units: the response-unit forces and displacements of this frame
    /// are replaced by the solve of its pulls (see [`super::correct`]), with the gains of the
    /// closed loop and the settling pulls of cleared paths.
    fn physical(
        &mut self,
        mesh: &Mesh,
        topo: &Topology,
        analysis: &Analysis,
        settings: &ResponseSettings,
        physics: &Physics,
    ) {
        let out = &mut self.response;
        for &v in &self.touched.list {
            let v = v as usize;
            out.forces[v] = [0.0; 3];
            out.displacements[v] = [0.0; 3];
        }
        self.target_pulls(mesh, settings, physics);
        self.loop_gains(mesh, analysis, settings, physics);
        let mut report = CouplingReport::default();
        if physics.self_contact == SelfContact::Daemon {
            let (flags, held) = (&self.response.flags, &self.held);
            report.kept_apart = self.corrector.keeper.pulls(
                mesh,
                topo,
                physics.thickness,
                settings.settle_gap,
                |v| flags[v as usize] != 0 || held.binary_search(&v).is_ok(),
                &mut self.pulls,
            );
        } else {
            self.corrector.keeper.forget_motion();
        }
        for t in &self.corrector.tracker.current {
            if t.tracked {
                report.tracked_paths += 1;
                if t.shrinking {
                    report.shrinking_paths += 1;
                } else {
                    report.stalled_paths += 1;
                }
            }
            report.oldest_path_frames = report.oldest_path_frames.max(t.age);
        }
        let out = &mut self.response;
        let max_step = self.corrector.solve(
            mesh,
            topo,
            &self.pulls,
            physics,
            settings,
            &mut Outputs {
                touched: &mut self.touched,
                forces: &mut out.forces,
                velocities: &mut out.velocities,
                displacements: &mut out.displacements,
            },
        );
        for &v in &self.held {
            self.touched.touch(v);
            out.flags[v as usize] |= SETTLING;
        }
        report.settling_vertices = self.held.len() as u32;
        report.max_step = max_step as f32;
        out.coupling = report;
    }

    /// Vertex targets become pulls against the partner point, aimed past the surface by the
    /// overshoot or the simulator's thickness, whichever is more.
    fn target_pulls(&mut self, mesh: &Mesh, settings: &ResponseSettings, physics: &Physics) {
        for t in &self.targets {
            let x = mesh.positions[t.vertex as usize];
            let aim = forces::aim_past(
                mesh,
                &t.at,
                x,
                t.world,
                settings.overshoot,
                physics.thickness,
            );
            self.pulls.push(Pull {
                a: Corners::vertex(t.vertex),
                b: Corners::of_location(mesh, &t.at),
                goal: (Vec3(aim) - Vec3(x)).0,
                path: t.path,
                predicted: false,
            });
        }
    }

    /// The closed loop: paths followed from the last frames, each pull scaled by its path's
    /// gain, and the settling pulls of cleared paths (their vertices into `held`, sorted).
    fn loop_gains(
        &mut self,
        mesh: &Mesh,
        analysis: &Analysis,
        settings: &ResponseSettings,
        physics: &Physics,
    ) {
        let tracker = &mut self.corrector.tracker;
        tracker.update(analysis, &self.targets, settings);
        for p in &mut self.pulls {
            let g = tracker.gain(p.path);
            p.goal = p.goal.map(|x| x * g);
        }
        self.held.clear();
        // A vertex a live path pulls (one of its targets) is not held apart.
        let live: rustc_hash::FxHashSet<u32> = self.targets.iter().map(|t| t.vertex).collect();
        tracker.settle_pulls(
            mesh,
            physics.thickness,
            settings,
            |v| live.contains(&v),
            &mut self.pulls,
            &mut self.held,
        );
        self.held.sort_unstable();
        self.held.dedup();
    }
}

/// A path's correspondence and the partner's side, or why it has none (see
/// [`Responder::fit_paths`]).
type Fit = Option<Result<(RbfFit, u32), ResponseError>>;

fn key(mesh: &Mesh) -> (usize, usize, usize) {
    (mesh.vertex_count(), mesh.triangle_count(), mesh.uvs.len())
}

fn ms(a: Instant, b: Instant) -> f64 {
    (b - a).as_secs_f64() * 1e3
}

fn reset<T: Copy>(v: &mut Vec<T>, n: usize, x: T) {
    v.clear();
    v.resize(n, x);
}

/// The cloth piece holding `path` (the side its points lie on).
fn side_component(topo: &Topology, path: &Path) -> u32 {
    let t = path
        .segment_tris
        .first()
        .copied()
        .or_else(|| path.points.first().map(|p| p.tri))
        .unwrap_or(0);
    topo.tri_component[t as usize]
}

/// Every index of `path` (and its partner) in range.
fn check_path(analysis: &Analysis, path: &Path, nv: usize, nt: usize) -> Result<(), ResponseError> {
    let bad = |what| ResponseError::BadIndex {
        path: path.id,
        what,
    };
    let Some(partner) = analysis.paths.get(path.partner) else {
        return Err(bad("partner"));
    };
    for p in [path, partner] {
        if p.segment_tris.iter().any(|&t| t as usize >= nt) {
            return Err(bad("a segment triangle"));
        }
        if p.points.iter().any(|q| q.tri as usize >= nt) {
            return Err(bad("a point's triangle"));
        }
        if p.segment_tris.is_empty() && p.points.is_empty() {
            return Err(bad("an empty path"));
        }
    }
    if path.inside_vertices.iter().any(|&v| v as usize >= nv) {
        return Err(bad("an inside vertex"));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::response::test_meshes::closed_pair;
    use crate::response::{INSIDE, NEAR_PATH};

    fn total(f: &[[f32; 3]]) -> [f64; 3] {
        let mut s = [0.0; 3];
        for v in f {
            for k in 0..3 {
                s[k] += v[k] as f64;
            }
        }
        s
    }

    #[test]
    fn closed_pair_targets_move_inside_vertices_toward_the_partner_side() {
        let (mesh, topo, a) = closed_pair(17);
        let s = ResponseSettings::default();
        let mut r = Responder::default();
        let resp = r.run(&mesh, &topo, &a, &s).unwrap().clone();
        assert!(resp.issues.is_empty(), "{:?}", resp.issues);
        let n_inside = a.paths[0].inside_vertices.len() + a.paths[1].inside_vertices.len();
        assert!(n_inside > 10);
        assert_eq!(resp.targets, n_inside);
        for t in r.targets() {
            let x = mesh.positions[t.vertex as usize];
            let side = topo.tri_component[topo.vertex_tris(t.vertex)[0] as usize];
            let target_side = topo.tri_component[t.at.tri as usize];
            assert_ne!(side, target_side, "a target must be on the partner sheet");
            // The partner sheet at the same uv (the correspondence is the identity here).
            let uv = mesh.vertex_uvs()[t.vertex as usize];
            assert!((t.uv[0] - uv[0]).abs() < 1e-6 && (t.uv[1] - uv[1]).abs() < 1e-6);
            let expect_z = if side == 0 {
                1.0
            } else if ((uv[0] - 0.5).powi(2) + (uv[1] - 0.5).powi(2)).sqrt() < 0.25 {
                2.0
            } else {
                // Between bump and path: sheet A's slope, somewhere in [0, 2].
                t.world[2]
            };
            assert!((t.world[2] - expect_z).abs() < 1e-6, "{t:?}");
            assert!((t.world[0] - x[0]).abs() < 1e-6 && (t.world[1] - x[1]).abs() < 1e-6);
            // Force toward the target, displacement more than half-way.
            let f = resp.forces[t.vertex as usize];
            let d = resp.displacements[t.vertex as usize];
            let gap = t.world[2] - x[2];
            if gap.abs() > 1e-9 {
                assert!(
                    (f[2] as f64) * gap > 0.0,
                    "force points away from the target"
                );
                let frac = d[2] as f64 / gap;
                assert!(frac > 0.5 && frac < 1.0, "{frac}");
            }
        }
        // The raised centre of A is pushed down, B's centre pulled up.
        let centre_a = 8 * 17 + 8;
        let centre_b = 17 * 17 + centre_a;
        assert!(resp.forces[centre_a][2] < 0.0);
        assert!(resp.forces[centre_b][2] > 0.0);
        // Flags: inside vertices INSIDE, the band NEAR_PATH, the corners nothing.
        for p in &a.paths {
            for &v in &p.inside_vertices {
                assert!(resp.flags[v as usize] & INSIDE != 0);
            }
        }
        for pair in &a.intersecting_pairs {
            for &t in pair {
                for v in mesh.triangles[t as usize] {
                    assert!(resp.flags[v as usize] & NEAR_PATH != 0);
                }
            }
        }
        assert_eq!(resp.flags[0], 0);
        assert_eq!(resp.flags[17 * 17], 0);
        assert_eq!(resp.forces[0], [0.0; 3]);
    }

    #[test]
    fn reused_responder_matches_a_fresh_one_frame_after_frame() {
        let (mesh, topo, a) = closed_pair(17);
        let (_, _, bi) = bi_bi();
        let s = ResponseSettings::default();
        let clean = Analysis {
            vertices: a.vertices,
            triangles: a.triangles,
            ..Default::default()
        };
        let mut r = Responder::default();
        let first = r.run(&mesh, &topo, &a, &s).unwrap().clone();
        assert!(first.flags.iter().any(|&f| f != 0));
        let second = r.run(&mesh, &topo, &clean, &s).unwrap().clone();
        assert!(second.forces.iter().all(|f| *f == [0.0; 3]));
        assert!(second.displacements.iter().all(|f| *f == [0.0; 3]));
        assert!(second.flags.iter().all(|&f| f == 0));
        let third = r.run(&mesh, &topo, &a, &s).unwrap();
        assert_eq!(third.forces, first.forces);
        assert_eq!(third.displacements, first.displacements);
        assert_eq!(third.flags, first.flags);
        // A different mesh through the same responder.
        let (m2, t2, _) = bi_bi();
        let fresh = respond(&m2, &t2, &bi, &s).unwrap();
        let reused = r.run(&m2, &t2, &bi, &s).unwrap();
        assert_eq!(reused.forces, fresh.forces);
        assert_eq!(reused.flags, fresh.flags);
    }

    #[test]
    fn forces_conserve_momentum() {
        let (mesh, topo, a) = closed_pair(17);
        let s = ResponseSettings {
            max_force: 1e9,
            ..Default::default()
        };
        let resp = respond(&mesh, &topo, &a, &s).unwrap();
        let sum = total(&resp.forces);
        let scale: f64 = resp
            .forces
            .iter()
            .map(|f| (f[0].abs() + f[1].abs() + f[2].abs()) as f64)
            .sum();
        assert!(scale > 1.0);
        for k in 0..3 {
            assert!(sum[k].abs() < 1e-6 * scale, "sum {sum:?}, scale {scale}");
        }
    }

    #[test]
    fn vertex_free_region_uses_samples_and_conserves_momentum() {
        let (mesh, topo, mut a) = closed_pair(17);
        // A tiny loop on each side inside a few triangles: no vertex inside.
        for p in &mut a.paths {
            let c = [0.53, 0.52];
            for (i, q) in p.points.iter_mut().enumerate() {
                let ang = i as f64 * std::f64::consts::TAU / 24.0;
                q.uv = [c[0] + 0.02 * ang.cos(), c[1] + 0.02 * ang.sin()];
            }
            p.inside_vertices.clear();
            let comp = p.id as u32;
            let loc = UvLocator::build(&mesh);
            for (i, q) in p.points.iter_mut().enumerate() {
                q.tri = loc.locate(&mesh, &topo, q.uv, comp).unwrap().tri;
                p.segment_tris[i] = q.tri;
            }
        }
        let resp = respond(&mesh, &topo, &a, &ResponseSettings::default()).unwrap();
        assert_eq!(resp.targets, 0);
        assert!(resp.samples >= 2, "{}", resp.samples);
        // Direct separation moves the sample triangles' corners too: A's down, B's up.
        let da: f64 = resp.displacements[..17 * 17]
            .iter()
            .map(|d| d[2] as f64)
            .sum();
        let db: f64 = resp.displacements[17 * 17..]
            .iter()
            .map(|d| d[2] as f64)
            .sum();
        assert!(da < 0.0 && db > 0.0, "{da} {db}");
        let sum = total(&resp.forces);
        assert!(sum.iter().all(|x| x.abs() < 1e-4), "{sum:?}");
        // A's sample sits on the bump (z = 2), B's target is at z = 1: A is pushed down.
        let za: f64 = resp.forces[..17 * 17].iter().map(|f| f[2] as f64).sum();
        assert!(za < 0.0);
    }

    #[test]
    fn mismatched_or_inconsistent_analysis_is_an_error_not_a_panic() {
        let (mesh, topo, mut a) = closed_pair(9);
        a.vertices += 1;
        assert!(matches!(
            respond(&mesh, &topo, &a, &ResponseSettings::default()),
            Err(ResponseError::MeshMismatch { .. })
        ));
        a.vertices -= 1;
        a.paths[0].inside_vertices.push(1_000_000);
        a.paths[1].partner = 99;
        let resp = respond(&mesh, &topo, &a, &ResponseSettings::default()).unwrap();
        assert_eq!(resp.issues.len(), 2);
        assert!(resp
            .issues
            .iter()
            .all(|i| matches!(i.error, ResponseError::BadIndex { .. })));
    }

    /// Sheet A horizontal (`z = 0`), sheet B vertical (`y = 1`, `x` in `[1, 3]`): A's boundary
    /// edge `x = 2` pierces B, B's boundary edge `x = 1` pierces A, a BI/BI pair along
    /// `y = 1, z = 0, x in [1, 2]`.
    fn bi_bi() -> (Mesh, Topology, Analysis) {
        use crate::gia::{Feature, PathPoint};
        use crate::response::test_meshes::push_sheet;
        let mut mesh = Mesh::default();
        push_sheet(&mut mesh, 9, |_, _| 0.0);
        let nb = mesh.vertex_count();
        push_sheet(&mut mesh, 9, |_, _| 0.0);
        for p in &mut mesh.positions[nb..] {
            let (u, v) = (p[0] / 2.0, p[1] / 2.0);
            *p = [1.0 + 2.0 * u, 1.0, 2.0 * v - 1.0];
        }
        let topo = Topology::build(&mesh).unwrap();
        let loc = UvLocator::build(&mesh);
        let path = |id: usize, comp: u32, uv_of: &dyn Fn(f64) -> [f64; 2]| {
            let xs: Vec<f64> = (0..=6).map(|i| 1.0 + i as f64 / 6.0).collect();
            let points: Vec<PathPoint> = xs
                .iter()
                .map(|&x| {
                    let uv = uv_of(x);
                    let at = loc.locate(&mesh, &topo, uv, comp).unwrap();
                    PathPoint {
                        feature: Feature::EdgeFace { edge: 0, face: 0 },
                        world: [x, 1.0, 0.0],
                        uv,
                        tri: at.tri,
                    }
                })
                .collect();
            let segment_tris = points
                .windows(2)
                .map(|w| {
                    let m = [
                        (w[0].uv[0] + w[1].uv[0]) / 2.0,
                        (w[0].uv[1] + w[1].uv[1]) / 2.0,
                    ];
                    loc.locate(&mesh, &topo, m, comp).unwrap().tri
                })
                .collect();
            Path {
                id,
                kind: PathKind::BI,
                partner: 1 - id,
                split_from: None,
                closed: false,
                partner_point: (0..7).collect(),
                segments: (0..6).collect(),
                segment_tris,
                points,
                loop_vertices: vec![],
                boundary_ends: 1,
                inside_vertices: vec![],
            }
        };
        let pa = path(0, 0, &|x| [x / 2.0, 0.5]);
        let pb = path(1, 1, &|x| [(x - 1.0) / 2.0, 0.5]);
        let mut pairs: Vec<[u32; 2]> = pa
            .segment_tris
            .iter()
            .zip(&pb.segment_tris)
            .map(|(&a, &b)| [a.min(b), a.max(b)])
            .collect();
        pairs.sort_unstable();
        pairs.dedup();
        let a = Analysis {
            vertices: mesh.vertex_count(),
            triangles: mesh.triangle_count(),
            components: 2,
            intersecting_pairs: pairs,
            paths: vec![pa, pb],
            ..Default::default()
        };
        (mesh, topo, a)
    }

    #[test]
    fn bi_bi_pushes_each_sheet_off_the_other_and_conserves_momentum() {
        let (mesh, topo, a) = bi_bi();
        let resp = respond(&mesh, &topo, &a, &ResponseSettings::default()).unwrap();
        assert!(resp.issues.is_empty(), "{:?}", resp.issues);
        assert_eq!(resp.pushed_paths, 2);
        let sum = total(&resp.forces);
        assert!(sum.iter().all(|x| x.abs() < 1e-4), "{sum:?}");
        let nb = 81;
        let mut pushed = 0;
        for (v, (f, &fl)) in resp.forces.iter().zip(&resp.flags).enumerate() {
            if fl & BOUNDARY_PUSH == 0 {
                assert_eq!(*f, [0.0; 3], "vertex {v} has a force but no flag");
                continue;
            }
            pushed += 1;
            assert_eq!(fl & INSIDE, 0);
            // A moves toward -x (its edge x = 2 back across B's edge x = 1), B toward +x.
            if v < nb {
                assert!(f[0] < 0.0, "A vertex {v}: {f:?}");
            } else {
                assert!(f[0] > 0.0, "B vertex {v}: {f:?}");
            }
            assert!(f[1].abs() < 1e-6 && f[2].abs() < 1e-6, "{f:?}");
        }
        assert!(pushed >= 8);
    }
}

#[cfg(test)]
mod with_core {
    use super::*;
    use crate::response::test_meshes::two_sheets;

    #[test]
    fn real_analysis_of_a_bump_through_a_sheet() {
        let mesh = two_sheets(17, 2.0);
        let topo = Topology::build(&mesh).unwrap();
        let a = crate::gia::analyze_with_topology(&mesh, &topo).unwrap();
        eprintln!(
            "pairs {} paths {:?}",
            a.intersecting_pairs.len(),
            a.paths
                .iter()
                .map(|p| (p.kind, p.partner, p.points.len(), p.inside_vertices.len()))
                .collect::<Vec<_>>()
        );
        let resp = respond(&mesh, &topo, &a, &ResponseSettings::default()).unwrap();
        eprintln!("targets {} issues {:?}", resp.targets, resp.issues);
        assert!(resp.issues.is_empty());
        assert!(resp.targets > 0);
    }

    /// The daemon copies only `touched()`: it must hold every vertex with a nonzero entry, on
    /// every scene, and over consecutive frames of one responder (stale entries cleared).
    #[test]
    fn touched_lists_every_nonzero_entry() {
        let mut r = Responder::default();
        let physical = Physics {
            masses: crate::response::Masses::Uniform(1e-3),
            dt: 2e-3,
            thickness: 0.0,
            self_contact: crate::response::SelfContact::Simulator,
        };
        for name in crate::scenes::NAMES {
            let mesh = crate::scenes::build(name, None).unwrap();
            let topo = Topology::build(&mesh).unwrap();
            let a = crate::gia::analyze_with_topology(&mesh, &topo).unwrap();
            for physics in [
                &Physics::default(),
                &physical,
                &physical,
                &Physics::default(),
            ] {
                r.run_with(&mesh, &topo, &a, &ResponseSettings::default(), physics)
                    .unwrap();
                let touched: std::collections::HashSet<u32> = r.touched().iter().copied().collect();
                assert_eq!(touched.len(), r.touched().len(), "{name}: listed twice");
                let resp = r.response();
                for v in 0..mesh.vertex_count() {
                    let nonzero = resp.forces[v] != [0.0; 3]
                        || resp.velocities[v] != [0.0; 3]
                        || resp.displacements[v] != [0.0; 3]
                        || resp.flags[v] != 0;
                    assert!(
                        !nonzero || touched.contains(&(v as u32)),
                        "{name}: vertex {v} not listed"
                    );
                }
            }
        }
    }
}

#[cfg(test)]
mod robustness {
    use super::*;
    use crate::gia::{Feature, PathPoint};
    use crate::response::test_meshes::closed_pair;
    use proptest::prelude::*;

    fn arb_path(nv: u32, nt: u32, np: usize) -> impl Strategy<Value = Path> {
        let kinds = prop::sample::select(PathKind::ALL.to_vec());
        (
            kinds,
            0..np + 2,
            any::<bool>(),
            prop::collection::vec(
                (
                    -0.5f64..1.5,
                    -0.5f64..1.5,
                    0..nt + 3,
                    prop::option::of(-1e3f64..1e3),
                ),
                0..12,
            ),
            prop::collection::vec(0..nv + 5, 0..20),
            prop::collection::vec(0u32..14, 0..12),
        )
            .prop_map(move |(kind, partner, closed, pts, inside, pp)| {
                let points: Vec<PathPoint> = pts
                    .iter()
                    .map(|&(u, v, tri, z)| PathPoint {
                        feature: Feature::Vertex(0),
                        world: [u, v, z.unwrap_or(f64::NAN)],
                        uv: [u, v],
                        tri,
                    })
                    .collect();
                Path {
                    id: 0,
                    kind,
                    partner,
                    split_from: None,
                    closed,
                    segment_tris: points.iter().map(|p| p.tri).collect(),
                    segments: vec![],
                    partner_point: pp,
                    points,
                    loop_vertices: vec![],
                    boundary_ends: 0,
                    inside_vertices: inside,
                }
            })
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]
        /// Whatever paths an analysis holds (indices out of range, NaNs, empty or degenerate
        /// curves, wrong partners), the response reports issues and never panics; its forces
        /// are finite and sum to zero.
        #[test]
        fn inconsistent_analyses_never_panic(paths in prop::collection::vec(arb_path(2 * 81, 2 * 128, 4), 0..4)) {
            let (mesh, topo, mut a) = closed_pair(9);
            a.paths = paths;
            for (i, p) in a.paths.iter_mut().enumerate() {
                p.id = i;
            }
            let resp = respond(&mesh, &topo, &a, &ResponseSettings::default()).unwrap();
            let mut sum = [0.0f64; 3];
            for f in &resp.forces {
                prop_assert!(f.iter().all(|x| x.is_finite()));
                for k in 0..3 {
                    sum[k] += f[k] as f64;
                }
            }
            prop_assert!(sum.iter().all(|x| x.abs() < 1e-3), "{:?}", sum);
            prop_assert!(resp.displacements.iter().all(|d| d.iter().all(|x| x.is_finite())));
        }
    }
}
