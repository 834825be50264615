//! Offline untangling of a modelled garment (`untangle resolve`): analyse, apply the response,
//! relax edge lengths toward the input's, repeat until the analysis finds no intersecting pair.
//!
//! Each iteration:
//! 1. [`crate::gia::Analyzer`] finds the paths and inside regions.
//! 2. The [`crate::response::Responder`] computes forces, displacements and flags.
//! 3. The correction is applied: in [`Mode::Displace`] every inside vertex moves by its
//!    displacement (a bit more than half-way to its target); in [`Mode::Forces`] every vertex
//!    moves by `force_step * F / stiffness` (so an unsaturated force moves a vertex that
//!    fraction of the way to its target). BI/BI boundary-push forces are applied the same way
//!    in both modes.
//! 4. `relax_iterations` Gauss-Seidel passes over the edges pull each edge toward its length
//!    in the input mesh. Flagged vertices (and vertices moved this iteration) are fully mobile;
//!    the rest move `far_mobility` as much, so cloth far from any intersection barely moves.
//!
//! A hard tangle (at least [`ResolveSettings::flip_paths`] paths in the first analysis: a
//! garment fallen flat through itself) is resolved by the layer flip instead of steps 2-4:
//! inside vertices go through to the other side of the other layer and the corners of
//! intersecting triangles to their side of each other's planes, along the normals, by distances
//! measured against the local gap and edge lengths, followed by a few Jacobi edge passes.
//!
//! The mesh with the fewest intersecting pairs seen is kept and returned (the last one wins
//! ties, since it has been relaxed more).
//!
//! Once the analysis finds the mesh clean, the polish relaxes it further (each round kept where
//! it leaves the mesh clean: the vertices of triangles it would make intersect stay put), then
//! moves apart the vertices the resolve touched that sit exactly on another vertex (the exact
//! analysis breaks such ties symbolically, so a touching contact is no intersection; a
//! tolerance-based checker counts them), and last returns the vertices the relaxation moved
//! only by vanishing amounts to their exact input positions.
//!
//! With [`ResolveOptions::thickness`], the clean mesh is last pushed apart until every pair of
//! triangles sharing no vertex is at least that far apart (see [`ThicknessReport`]), each push
//! checked by the exact analysis so that it makes no intersection.
//!
//! [`resolve`] runs it all; a [`Resolver`] runs it one iteration at a time. The parameters are
//! [`ResolveSettings`] (with the response's gains in its `response` field).

mod cleanup;
pub mod distance;
mod layers;
mod relax;
mod settings;
mod thickness;

pub use settings::{ResolveSettings, ResolveSettingsError};
pub use thickness::{ThicknessReport, THICKNESS_ROUNDS, THICKNESS_STALL};

use crate::gia::{Analysis, Analyzer, GiaError};
use crate::mesh::{validate, Mesh, MeshError, Topology};
use crate::response::{Location, Responder, ResponseError};
use crate::vec3::Vec3;
use relax::{apply_correction, spread_mobility, MoveLimits, MoveMarks, RingScratch};
use serde::Serialize;

/// How corrections are applied.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Move vertices along the eq. 4 penalty forces.
    #[default]
    Forces,
    /// Direct separation: move inside vertices a bit more than half-way to their targets.
    Displace,
}

/// What to run.
#[derive(Clone, Debug, PartialEq)]
pub struct ResolveOptions {
    /// Most analyse/correct/relax iterations.
    pub max_iters: usize,
    pub mode: Mode,
    /// The resolve's parameters and the response's gains.
    pub settings: ResolveSettings,
    /// Once clean, push apart triangles sharing no vertex to at least this distance (world
    /// units); `None` leaves the clean mesh as it is.
    pub thickness: Option<f64>,
}

impl Default for ResolveOptions {
    fn default() -> Self {
        ResolveOptions {
            max_iters: 1000,
            mode: Mode::Forces,
            settings: ResolveSettings::default(),
            thickness: None,
        }
    }
}

/// Path counts by kind, named as the paper names them (the report's).
pub use crate::io::KindCounts;

/// One iteration, as `--json` prints it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct IterationReport {
    /// 0-based; iteration `i` reports the analysis of the mesh after `i` corrections.
    pub iteration: usize,
    pub intersecting_pairs: usize,
    pub paths: KindCounts,
    /// Inside vertices that got a target.
    pub targets: usize,
    /// Paths the response had to skip (with reasons in `issues`).
    pub skipped_paths: usize,
    pub issues: Vec<String>,
    /// Largest vertex move of this iteration's correction (world units).
    pub max_move: f64,
    /// Milliseconds spent analysing and responding.
    pub analysis_ms: f64,
    pub response_ms: f64,
}

/// A path the returned mesh still has, and where: vertices and triangles are those of the
/// analysed mesh, counted from 0 (the command line says them as the file counts them).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LeftPath {
    /// Its id in the analysis of the returned mesh.
    pub id: usize,
    pub kind: &'static str,
    pub partner: usize,
    /// How many inside vertices its region holds (0: only the corners of its intersecting
    /// triangles can correct it).
    pub inside_vertices: usize,
    /// Its loop vertices (vertices shared by two of its intersecting triangles).
    pub loop_vertices: Vec<u32>,
    /// Two triangles of it that intersect (its first segment's).
    pub pair: Option<[u32; 2]>,
}

/// The result of [`resolve`].
#[derive(Clone, Debug, PartialEq)]
pub struct ResolveOutcome {
    /// The best mesh seen (fewest intersecting pairs); same topology and uvs as the input.
    pub mesh: Mesh,
    pub summary: ResolveSummary,
}

/// The final summary line of `--json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ResolveSummary {
    /// Whether the returned mesh is free of intersections.
    pub clean: bool,
    /// Iterations run (analyses made).
    pub iterations: usize,
    /// The iteration whose mesh is returned.
    pub best_iteration: usize,
    pub initial_pairs: usize,
    pub final_pairs: usize,
    /// RMS of the relative edge-length change against the input.
    pub rms_edge_change: f64,
    /// RMS vertex displacement against the input, as a fraction of the bounding-box diagonal.
    pub rms_displacement: f64,
    /// Largest vertex displacement against the input, same units.
    pub max_displacement: f64,
    pub mode: Mode,
    /// Why the iterations stopped before `max_iters` without a clean mesh, if they did.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stopped: Option<String>,
    /// When the mesh did not come clean: how many paths the returned mesh still has, by kind,
    /// and the first of them (id, kind, partner, inside vertices).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub left: Option<String>,
    /// The same first paths, each with where it is (empty when the mesh came clean).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub left_paths: Vec<LeftPath>,
    /// The separation to a thickness, when one was asked for (`None` in `--json` when the mesh
    /// did not come clean, so there was nothing to separate, or none was asked for).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub thickness: Option<ThicknessReport>,
}

/// Iterations in a row whose intersecting pairs grew, above the best count seen, after which
/// `resolve` stops (the best mesh is kept): a correction that keeps making things worse does not
/// turn around by itself.
pub const GROWTH_STOP: usize = 5;

/// Iterations in a row with no fewer intersecting pairs than the best mesh's, after which
/// `resolve` stops (the best mesh is kept); in the layer flip its `flip_stall` decides instead
/// when the flip hands over (unless that is 0: then this stops the flip too). The iteration
/// cap (`max_iters`) is a safety net; this and [`GROWTH_STOP`] are what end a resolve that no
/// longer makes progress.
pub const STALL_STOP: usize = 50;

/// Iterations in a row in which the correction moved no vertex and the pairs did not go down,
/// after which `resolve` stops and says why the response gave nothing to move.
pub const IDLE_STOP: usize = 3;

/// Why `resolve` could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ResolveError {
    #[error(transparent)]
    Mesh(#[from] MeshError),
    #[error(transparent)]
    Analysis(#[from] GiaError),
    #[error(transparent)]
    Response(#[from] ResponseError),
    /// The settings are out of range (the message names the field).
    #[error("{0}")]
    Settings(String),
    /// The thickness asked for is not a finite number > 0.
    #[error("the thickness must be a finite number > 0, got {0}")]
    Thickness(f64),
}

/// Untangles `mesh`; `on_iteration` sees each iteration's report (progress bars, JSON lines).
pub fn resolve(
    mesh: &Mesh,
    opts: &ResolveOptions,
    mut on_iteration: impl FnMut(&IterationReport),
) -> Result<ResolveOutcome, ResolveError> {
    let mut resolver = Resolver::new(mesh, opts)?;
    while resolver.step(&mut on_iteration)? {}
    Ok(resolver.finish())
}

/// The resolve, one iteration at a time: [`Resolver::new`] checks the input and analyses it,
/// each [`Resolver::step`] reports one iteration (and, unless it was the last, corrects and
/// relaxes the mesh), [`Resolver::finish`] gives the best mesh seen and the summary.
/// [`resolve`] is the loop over the steps.
pub struct Resolver<'a> {
    input: &'a Mesh,
    opts: &'a ResolveOptions,
    topo: Topology,
    /// The input's edge lengths, which the relaxation pulls toward.
    rest: Vec<f64>,
    mean_edge: f64,
    /// The current mesh, and a second one for trial moves.
    cur: Mesh,
    trial: Mesh,
    /// The positions with the fewest intersecting pairs seen.
    best: Vec<[f64; 3]>,
    /// This iteration's positions after the correction, before the relaxation.
    corrected: Vec<[f64; 3]>,
    analyzer: Analyzer,
    responder: Responder,
    /// The analysis of `cur`, and the milliseconds it took.
    analysis: Analysis,
    analysis_ms: f64,
    mobility: Vec<f64>,
    ring: RingScratch,
    ever_moved: Vec<bool>,
    /// Moved or flagged in some iteration: where the resolve may have left an exact contact.
    involved: Vec<bool>,
    /// Each inside vertex's latest target location on the other side (for the polish).
    last_target: Vec<Option<Location>>,
    relax_passes: u32,
    /// Each vertex's mean input edge length.
    local_edge: Vec<f64>,
    /// Whether this resolve uses the layer flip (decided on the first analysis).
    flipping: bool,
    /// The settings the response's corrections use: the options', with the fine step sizes
    /// once a stalled flip has handed over.
    settings: ResolveSettings,
    flip: layers::FlipScratch,
    progress: Progress,
    thickness: Option<ThicknessReport>,
    /// The next iteration's number; `done` once the last has been reported.
    next: usize,
    done: bool,
}

/// The counts the stopping rules and the summary are made from.
struct Progress {
    iterations: usize,
    initial_pairs: usize,
    best_pairs: usize,
    best_iteration: usize,
    /// Iterations since the pairs last went below the best count.
    since_best: usize,
    /// Iterations in a row whose pairs grew above the best count.
    growing: usize,
    /// Iterations in a row whose correction moved nothing.
    idle: usize,
    previous_pairs: usize,
    stopped: Option<String>,
    /// The paths of the best mesh: how many, at which iteration, by kind; and the first few.
    best_paths: String,
    best_path_list: String,
    best_left: Vec<LeftPath>,
}

impl<'a> Resolver<'a> {
    /// Checks the mesh and the settings and analyses the mesh.
    pub fn new(mesh: &'a Mesh, opts: &'a ResolveOptions) -> Result<Self, ResolveError> {
        validate(mesh)?;
        opts.settings
            .check()
            .map_err(|e| ResolveError::Settings(e.to_string()))?;
        if let Some(h) = opts.thickness.filter(|h| !(h.is_finite() && *h > 0.0)) {
            return Err(ResolveError::Thickness(h));
        }
        let topo = Topology::build(mesh)?;
        let rest: Vec<f64> = topo
            .edges
            .iter()
            .map(|&[a, b]| Vec3(mesh.positions[a as usize]).dist(Vec3(mesh.positions[b as usize])))
            .collect();
        let mean_edge = rest.iter().sum::<f64>() / rest.len().max(1) as f64;
        let mut local_edge = vec![0.0; mesh.vertex_count()];
        let mut degree = vec![0u32; mesh.vertex_count()];
        for (&[a, b], &l) in topo.edges.iter().zip(&rest) {
            for v in [a as usize, b as usize] {
                local_edge[v] += l;
                degree[v] += 1;
            }
        }
        for (l, &d) in local_edge.iter_mut().zip(&degree) {
            *l = if d > 0 { *l / d as f64 } else { mean_edge };
        }
        let mut analyzer = Analyzer::default();
        let t0 = std::time::Instant::now();
        let analysis = analyzer.run(mesh, &topo)?;
        let analysis_ms = t0.elapsed().as_secs_f64() * 1e3;
        let nv = mesh.vertex_count();
        let flipping =
            opts.settings.flip_paths > 0 && analysis.paths.len() >= opts.settings.flip_paths;
        Ok(Resolver {
            input: mesh,
            opts,
            topo,
            rest,
            mean_edge,
            cur: mesh.clone(),
            trial: mesh.clone(),
            best: mesh.positions.clone(),
            corrected: Vec::new(),
            analyzer,
            responder: Responder::default(),
            analysis,
            analysis_ms,
            mobility: vec![0.0; nv],
            ring: RingScratch::default(),
            ever_moved: vec![false; nv],
            involved: vec![false; nv],
            last_target: vec![None; nv],
            relax_passes: opts.settings.relax_iterations,
            local_edge,
            flipping,
            settings: opts.settings.clone(),
            flip: layers::FlipScratch::default(),
            progress: Progress {
                iterations: 0,
                initial_pairs: 0,
                best_pairs: usize::MAX,
                best_iteration: 0,
                since_best: 0,
                growing: 0,
                idle: 0,
                previous_pairs: usize::MAX,
                stopped: None,
                best_paths: String::new(),
                best_path_list: String::new(),
                best_left: Vec::new(),
            },
            thickness: None,
            next: 0,
            done: false,
        })
    }

    /// Runs one iteration: reports the current analysis to `on_iteration`; then, when the mesh
    /// is clean (polishing it first), the iterations ran out or a stopping rule fired, returns
    /// `false`; else corrects and relaxes the mesh, analyses it again and returns `true`.
    pub fn step(
        &mut self,
        mut on_iteration: impl FnMut(&IterationReport),
    ) -> Result<bool, ResolveError> {
        if self.done {
            return Ok(false);
        }
        let it = self.next;
        self.next += 1;
        let pairs = self.analysis.intersecting_pairs.len();
        self.record(it, pairs);
        let mut report = IterationReport {
            iteration: it,
            intersecting_pairs: pairs,
            paths: KindCounts::of(&self.analysis),
            targets: 0,
            skipped_paths: 0,
            issues: vec![],
            max_move: 0.0,
            analysis_ms: self.analysis_ms,
            response_ms: 0.0,
        };
        let last = it + 1 >= self.opts.max_iters.max(1);
        if pairs == 0 || last || self.progress.stopped.is_some() {
            on_iteration(&report);
            if pairs == 0 && it > 0 {
                self.polish()?;
            }
            if pairs == 0 {
                if let Some(h) = self.opts.thickness {
                    self.thickness = Some(thickness::separate(
                        &mut self.cur,
                        &self.topo,
                        h,
                        &mut self.analyzer,
                    )?);
                }
                self.best.clone_from(&self.cur.positions);
            }
            self.done = true;
            return Ok(false);
        }
        if self.flipping && flip_stalled(self.opts, self.progress.since_best) {
            self.leave_flip()?;
            report.intersecting_pairs = self.analysis.intersecting_pairs.len();
            report.paths = KindCounts::of(&self.analysis);
        }
        if self.flipping {
            self.flip_step(&mut report);
            if self.idle_stop(&report) {
                on_iteration(&report);
                self.done = true;
                return Ok(false);
            }
            on_iteration(&report);
            let t0 = std::time::Instant::now();
            match self.analyzer.run(&self.cur, &self.topo) {
                Ok(a) => self.analysis = a,
                Err(e) => {
                    // A flipped mesh the analysis cannot take: keep the best mesh seen.
                    let p = &mut self.progress;
                    p.stopped = Some(format!(
                        "the analysis failed on the mesh of iteration {} ({e}); kept the best mesh, {} pairs at iteration {}",
                        it + 1,
                        p.best_pairs,
                        p.best_iteration
                    ));
                    self.done = true;
                    return Ok(false);
                }
            }
            self.analysis_ms = t0.elapsed().as_secs_f64() * 1e3;
            return Ok(true);
        }
        self.correct(&mut report)?;
        if self.idle_stop(&report) {
            on_iteration(&report);
            self.done = true;
            return Ok(false);
        }
        self.widen_band(report.max_move);
        on_iteration(&report);
        self.relax_and_reanalyse(pairs)?;
        Ok(true)
    }

    /// The mesh as it stands: before the next [`Resolver::step`], the one its report analyses.
    pub fn mesh(&self) -> &Mesh {
        &self.cur
    }

    /// The analysis of [`Resolver::mesh`].
    pub fn analysis(&self) -> &Analysis {
        &self.analysis
    }

    /// The number of the iteration the next [`Resolver::step`] reports.
    pub fn next_iteration(&self) -> usize {
        self.next
    }

    /// The best mesh seen (the polished one, if the mesh came clean) and the summary.
    pub fn finish(mut self) -> ResolveOutcome {
        let mut out = std::mem::take(&mut self.cur);
        out.positions = std::mem::take(&mut self.best);
        let summary = self.summarize(&out);
        ResolveOutcome { mesh: out, summary }
    }

    /// Counts iteration `it`, whose analysis found `pairs` intersecting pairs, toward the
    /// stopping rules, and keeps its mesh if it is the best yet.
    fn record(&mut self, it: usize, pairs: usize) {
        let p = &mut self.progress;
        p.iterations = it + 1;
        if it == 0 {
            p.initial_pairs = pairs;
        }
        if pairs < p.best_pairs {
            p.since_best = 0;
        } else {
            p.since_best += 1;
        }
        p.growing = if pairs > p.previous_pairs && pairs > p.best_pairs {
            p.growing + 1
        } else {
            0
        };
        if pairs < p.previous_pairs {
            p.idle = 0;
        }
        p.previous_pairs = pairs;
        if pairs <= p.best_pairs {
            p.best_pairs = pairs;
            self.best.clone_from(&self.cur.positions);
            p.best_iteration = it;
            p.best_paths = format!(
                "{} paths left at iteration {it} ({})",
                self.analysis.paths.len(),
                self.analysis.kinds_text()
            );
            p.best_path_list = path_list(&self.analysis);
            p.best_left = left_paths(&self.analysis);
        }
        if p.growing >= GROWTH_STOP {
            p.stopped = Some(format!(
                "the intersecting pairs grew for {} iterations in a row (to {pairs}); kept the best mesh, {} pairs at iteration {}",
                p.growing, p.best_pairs, p.best_iteration
            ));
        } else if p.since_best >= STALL_STOP
            && !(self.flipping && self.opts.settings.flip_stall > 0)
        {
            p.stopped = Some(format!(
                "no fewer intersecting pairs than {} for {} iterations; kept the best mesh, from iteration {}",
                p.best_pairs, p.since_best, p.best_iteration
            ));
        }
    }

    /// Goes back to the best mesh seen and on with the response's corrections, with the fine
    /// step sizes (the flip has stalled there).
    fn leave_flip(&mut self) -> Result<(), ResolveError> {
        self.flipping = false;
        self.settings.min_step = self.opts.settings.flip_fine_min_step;
        self.settings.response.overshoot = self.opts.settings.flip_fine_overshoot;
        self.cur.positions.clone_from(&self.best);
        self.analysis = self.analyzer.run(&self.cur, &self.topo)?;
        let p = &mut self.progress;
        p.since_best = 0;
        p.growing = 0;
        p.previous_pairs = self.analysis.intersecting_pairs.len();
        for m in &mut self.mobility {
            *m = self.opts.settings.far_mobility;
        }
        Ok(())
    }

    /// One layer flip (see the `layers` module) and its relaxation.
    fn flip_step(&mut self, report: &mut IterationReport) {
        let s = &self.opts.settings;
        let t0 = std::time::Instant::now();
        let f = layers::flip(
            &mut self.cur,
            &self.topo,
            &self.analysis,
            &self.local_edge,
            self.mean_edge,
            s,
            &mut self.flip,
        );
        let moved = std::mem::take(&mut self.flip.moved);
        report.targets = f.targets;
        report.max_move = f.max_move;
        for (v, &m) in moved.iter().enumerate() {
            self.ever_moved[v] |= m;
            self.involved[v] |= m;
            self.mobility[v] = if m { s.flip_moved_mobility } else { 1.0 };
        }
        layers::relax_jacobi(
            &mut self.cur.positions,
            &self.topo,
            &self.rest,
            &self.mobility,
            s.flip_relax_passes,
            &mut self.flip,
        );
        // The polish relaxes the moved vertices fully and the rest as little as elsewhere.
        for (m, &moved) in self.mobility.iter_mut().zip(&moved) {
            if !moved {
                *m = s.far_mobility;
            }
        }
        self.flip.moved = moved;
        report.response_ms = t0.elapsed().as_secs_f64() * 1e3;
    }

    /// Runs the response on the current analysis and moves the vertices by it.
    fn correct(&mut self, report: &mut IterationReport) -> Result<(), ResolveError> {
        let s = &self.settings;
        let resp = self
            .responder
            .run(&self.cur, &self.topo, &self.analysis, &s.response)?;
        report.targets = resp.targets;
        report.skipped_paths = resp.issues.len();
        report.issues = resp.issues.iter().map(|i| i.error.to_string()).collect();
        report.response_ms = resp.timings.total;
        let limits = MoveLimits {
            min_move: s.min_step * self.mean_edge,
            max_step: s.max_step * self.mean_edge,
            // Stalled for `stall_iterations`: pin the corrected vertices during relaxation, so
            // the relaxation cannot undo what the corrections do.
            moved_mobility: if self.progress.since_best >= s.stall_iterations {
                0.0
            } else {
                s.moved_mobility
            },
        };
        let marks = MoveMarks {
            mobility: &mut self.mobility,
            ever_moved: &mut self.ever_moved,
            involved: &mut self.involved,
        };
        self.trial.positions.clone_from(&self.cur.positions);
        report.max_move = apply_correction(
            &mut self.cur.positions,
            resp,
            self.opts.mode,
            s,
            limits,
            marks,
        );
        let loose = relax::loose_pieces(&self.analysis, &self.topo);
        if s.loose_piece_share > 0.0 && loose.iter().any(|&l| l) {
            relax::move_loose_pieces(
                &mut self.cur.positions,
                &self.trial.positions,
                &self.topo,
                &loose,
                s.loose_piece_share,
                &mut self.ever_moved,
            );
        }
        for t in self.responder.targets() {
            self.last_target[t.vertex as usize] = Some(t.at);
        }
        Ok(())
    }

    /// Whether the correction has moved nothing for [`IDLE_STOP`] iterations (then it says why).
    fn idle_stop(&mut self, report: &IterationReport) -> bool {
        let p = &mut self.progress;
        if report.max_move > 0.0 {
            p.idle = 0;
            return false;
        }
        p.idle += 1;
        if p.idle < IDLE_STOP {
            return false;
        }
        let why = match report.issues.first() {
            Some(issue) => format!(
                "{} of {} paths could not be corrected, first: {issue}",
                report.skipped_paths,
                self.analysis.paths.len()
            ),
            None => format!("the response found {} targets", report.targets),
        };
        p.stopped = Some(format!(
            "the correction moved no vertex for {} iterations ({why}); kept the best mesh, {} pairs at iteration {}",
            p.idle, p.best_pairs, p.best_iteration
        ));
        true
    }

    /// Makes the band around the correction mobile for the relaxation. It grows with the
    /// penetration depth (in edge lengths), so a deep intersection on a fine mesh spreads its
    /// correction over as many rings as it needs.
    fn widen_band(&mut self, max_move: f64) {
        let s = &self.opts.settings;
        let depth = self
            .responder
            .targets()
            .iter()
            .map(|t| Vec3(t.world).dist(Vec3(self.cur.positions[t.vertex as usize])))
            .fold(max_move, f64::max);
        let rings = s
            .relax_rings
            .max((s.depth_rings * depth / self.mean_edge).ceil().min(1e4) as u32);
        self.relax_passes = s.relax_iterations.max(2 * rings);
        spread_mobility(
            &self.topo,
            &mut self.mobility,
            s.far_mobility,
            rings,
            &mut self.ring,
        );
    }

    /// Relaxes the corrected mesh and analyses it again. If the relaxed mesh made no progress,
    /// looks at the unrelaxed one: keeps it if it is better, and if it is clean, keeps the most
    /// relaxed blend that stays clean.
    fn relax_and_reanalyse(&mut self, pairs: usize) -> Result<(), ResolveError> {
        self.corrected.clone_from(&self.cur.positions);
        relax::relax(
            &mut self.cur.positions,
            &self.topo,
            &self.rest,
            &self.mobility,
            self.relax_passes,
        );
        let t0 = std::time::Instant::now();
        let relaxed = self.analyzer.run(&self.cur, &self.topo)?;
        if relaxed.is_clean() || relaxed.intersecting_pairs.len() < pairs {
            // Clean, or still progressing: keep the relaxed mesh.
            self.analysis = relaxed;
        } else {
            self.trial.positions.clone_from(&self.corrected);
            let unrelaxed = self.analyzer.run(&self.trial, &self.topo)?;
            if unrelaxed.is_clean() {
                self.analysis = self.clean_blend(unrelaxed)?;
            } else if unrelaxed.intersecting_pairs.len() < relaxed.intersecting_pairs.len() {
                self.cur.positions.clone_from(&self.corrected);
                self.analysis = unrelaxed;
            } else {
                self.analysis = relaxed;
            }
        }
        self.analysis_ms = t0.elapsed().as_secs_f64() * 1e3;
        Ok(())
    }

    /// The corrected mesh (`trial`, analysed clean as `unrelaxed`) blended toward the relaxed
    /// one (`cur`) as far as it stays clean, into `cur`; returns its analysis.
    fn clean_blend(&mut self, unrelaxed: Analysis) -> Result<Analysis, ResolveError> {
        let mut accepted = unrelaxed;
        for t in [0.5, 0.25, 0.125] {
            for ((p, c), r) in self
                .trial
                .positions
                .iter_mut()
                .zip(&self.corrected)
                .zip(&self.cur.positions)
            {
                for k in 0..3 {
                    p[k] = c[k] + t * (r[k] - c[k]);
                }
            }
            let a = self.analyzer.run(&self.trial, &self.topo)?;
            if a.is_clean() {
                accepted = a;
                break;
            }
            self.trial.positions.clone_from(&self.corrected);
        }
        std::mem::swap(&mut self.cur.positions, &mut self.trial.positions);
        Ok(accepted)
    }

    /// The summary of the returned mesh `out`.
    fn summarize(&self, out: &Mesh) -> ResolveSummary {
        let (input, topo, rest) = (self.input, &self.topo, &self.rest);
        let mut e2 = 0.0;
        for (e, &[a, b]) in topo.edges.iter().enumerate() {
            let l = Vec3(out.positions[a as usize]).dist(Vec3(out.positions[b as usize]));
            if rest[e] > 0.0 {
                e2 += ((l - rest[e]) / rest[e]).powi(2);
            }
        }
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in &input.positions {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let diag = Vec3(lo).dist(Vec3(hi)).max(f64::MIN_POSITIVE);
        let (mut d2, mut dmax) = (0.0, 0.0f64);
        for (p, q) in input.positions.iter().zip(&out.positions) {
            let d = Vec3(*p).dist(Vec3(*q));
            d2 += d * d;
            dmax = dmax.max(d);
        }
        let nv = input.vertex_count().max(1) as f64;
        let p = &self.progress;
        let clean = p.best_pairs == 0;
        ResolveSummary {
            clean,
            iterations: p.iterations,
            best_iteration: p.best_iteration,
            initial_pairs: p.initial_pairs,
            final_pairs: p.best_pairs,
            rms_edge_change: (e2 / topo.edges.len().max(1) as f64).sqrt(),
            rms_displacement: (d2 / nv).sqrt() / diag,
            max_displacement: dmax / diag,
            mode: self.opts.mode,
            stopped: p.stopped.clone().filter(|_| !clean),
            left: (!clean).then(|| {
                format!(
                    "{}{}: {}",
                    p.best_paths,
                    if p.stopped.is_some() {
                        ""
                    } else {
                        " when the iterations ran out"
                    },
                    p.best_path_list
                )
            }),
            left_paths: if clean {
                Vec::new()
            } else {
                p.best_left.clone()
            },
            thickness: self.thickness.clone(),
        }
    }
}

/// Whether the flip has gone `since_best` iterations without a new best mesh, as many as
/// [`ResolveSettings::flip_stall`] allows.
fn flip_stalled(opts: &ResolveOptions, since_best: usize) -> bool {
    let stall = opts.settings.flip_stall;
    stall > 0 && since_best >= stall
}

/// Paths listed in the summary of a mesh that did not come clean.
const SHOWN_PATHS: usize = 8;

/// The first paths of `a` with where they are, for the summary of a mesh that did not come
/// clean.
fn left_paths(a: &Analysis) -> Vec<LeftPath> {
    a.paths
        .iter()
        .take(SHOWN_PATHS)
        .map(|p| LeftPath {
            id: p.id,
            kind: p.kind.name(),
            partner: p.partner,
            inside_vertices: p.inside_vertices.len(),
            loop_vertices: p.loop_vertices.clone(),
            pair: p
                .segments
                .first()
                .and_then(|&s| a.segments.get(s as usize))
                .map(|s| s.tris),
        })
        .collect()
}

/// The first paths of `a`, for the summary of a mesh that did not come clean: id, kind, and
/// inside vertices (`no inside vertex` for a region that holds none, which only the corners of
/// its intersecting triangles can correct).
fn path_list(a: &Analysis) -> String {
    let mut out: Vec<String> = a
        .paths
        .iter()
        .take(SHOWN_PATHS)
        .map(|p| {
            let inside = match p.inside_vertices.len() {
                0 => "no inside vertex".to_string(),
                n => format!("{n} inside vertices"),
            };
            format!(
                "path {} {} partner {} ({inside})",
                p.id,
                p.kind.name(),
                p.partner
            )
        })
        .collect();
    if a.paths.len() > SHOWN_PATHS {
        out.push(format!("and {} more", a.paths.len() - SHOWN_PATHS));
    }
    out.join("; ")
}

#[cfg(test)]
mod tests {
    use super::cleanup::snap_back;
    use super::relax::relax;
    use super::*;
    use crate::response::test_meshes::two_sheets;

    #[test]
    fn relax_restores_rest_lengths_and_respects_mobility() {
        let mut m = two_sheets(5, 0.0);
        let topo = Topology::build(&m).unwrap();
        let rest: Vec<f64> = topo
            .edges
            .iter()
            .map(|&[a, b]| Vec3(m.positions[a as usize]).dist(Vec3(m.positions[b as usize])))
            .collect();
        let orig = m.positions.clone();
        m.positions[12][0] += 0.1;
        m.positions[12][1] -= 0.05;
        let mut mob = vec![0.0; m.vertex_count()];
        mob[12] = 1.0;
        relax(&mut m.positions, &topo, &rest, &mob, 50);
        assert!(
            Vec3(m.positions[12]).dist(Vec3(orig[12])) < 1e-6,
            "{:?}",
            m.positions[12]
        );
        for v in (0..m.vertex_count()).filter(|&v| v != 12) {
            assert_eq!(m.positions[v], orig[v]);
        }
    }

    #[test]
    fn snap_back_restores_vanishing_moves_only() {
        let input = two_sheets(9, 0.0);
        let topo = Topology::build(&input).unwrap();
        let mut cur = input.clone();
        cur.positions[0][2] = 1e-140;
        cur.positions[1][0] += 1e-12;
        cur.positions[2][2] = 0.01;
        let mut trial = cur.clone();
        let mut analyzer = Analyzer::default();
        snap_back(&mut cur, &mut trial, &input, &topo, 1e-7, &mut analyzer).unwrap();
        assert_eq!(cur.positions[0], input.positions[0]);
        assert_eq!(cur.positions[1], input.positions[1]);
        assert_eq!(cur.positions[2][2], 0.01, "a real move stays");

        // (Separating touching vertices is checked on every scene by tests/it/resolve_scenes.rs:
        // no two vertices are left on one point, `two_layers_same_grid` included.)
    }

    #[test]
    fn bump_through_a_sheet_is_resolved_in_both_modes() {
        for mode in [Mode::Displace, Mode::Forces] {
            let mesh = two_sheets(17, 1.25);
            let opts = ResolveOptions {
                max_iters: 60,
                mode,
                ..Default::default()
            };
            let mut seen = vec![];
            let out = resolve(&mesh, &opts, |r| seen.push(r.intersecting_pairs)).unwrap();
            eprintln!("{mode:?}: {seen:?} {:?}", out.summary);
            assert!(seen[0] > 0);
            assert!(out.summary.clean, "{mode:?}: {:?}", out.summary);
            let again = crate::gia::analyze(&out.mesh).unwrap();
            assert!(again.is_clean());
            assert_eq!(out.mesh.triangles, mesh.triangles);
            assert_eq!(out.mesh.uvs, mesh.uvs);
            // The corners of both sheets (far from the bump) stay within 1% of the diagonal
            // (3 world units); the bump goes 2 edge lengths through the sheet.
            for v in [0, 16, 17 * 17 - 1, 17 * 17, 2 * 17 * 17 - 1] {
                let d = Vec3(out.mesh.positions[v]).dist(Vec3(mesh.positions[v]));
                assert!(d < 0.03, "vertex {v} moved {d}");
            }
            assert!(out.summary.rms_edge_change < 0.05, "{:?}", out.summary);
        }
    }
}
