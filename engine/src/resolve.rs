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
//! The mesh with the fewest intersecting pairs seen is kept and returned (the last one wins
//! ties, since it has been relaxed more).
//!
//! Once the analysis finds the mesh clean, [`polish`] relaxes it further (each round kept only
//! if it stays clean), and [`separate_contacts`] moves apart the vertices the resolve touched
//! that sit exactly on another vertex: the exact analysis breaks such ties symbolically (a
//! touching contact is no intersection), a tolerance-based checker counts them. Last,
//! [`snap_back`] returns the vertices the relaxation moved only by vanishing amounts to their
//! exact input positions.

use crate::gia::{Analyzer, GiaError};
use crate::mesh::{validate, Mesh, MeshError, Topology};
use crate::response::{Location, Responder, ResponseError, ResponseSettings, BOUNDARY_PUSH};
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
    pub settings: ResponseSettings,
}

impl Default for ResolveOptions {
    fn default() -> Self {
        ResolveOptions {
            max_iters: 100,
            mode: Mode::Forces,
            settings: ResponseSettings::default(),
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
}

/// Iterations in a row whose intersecting pairs grew, above the best count seen, after which
/// `resolve` stops (the best mesh is kept): a correction that keeps making things worse does not
/// turn around by itself.
pub const GROWTH_STOP: usize = 5;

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
    #[error("bad response settings: {0}")]
    Settings(String),
}

/// Untangles `mesh`; `on_iteration` sees each iteration's report (progress bars, JSON lines).
pub fn resolve(
    mesh: &Mesh,
    opts: &ResolveOptions,
    mut on_iteration: impl FnMut(&IterationReport),
) -> Result<ResolveOutcome, ResolveError> {
    validate(mesh)?;
    opts.settings
        .check()
        .map_err(|e| ResolveError::Settings(e.to_string()))?;
    let topo = Topology::build(mesh)?;
    let rest: Vec<f64> = topo
        .edges
        .iter()
        .map(|&[a, b]| dist(mesh.positions[a as usize], mesh.positions[b as usize]))
        .collect();
    let mean_edge = rest.iter().sum::<f64>() / rest.len().max(1) as f64;
    let min_move = opts.settings.min_step * mean_edge;
    let max_move = opts.settings.max_step * mean_edge;
    let mut cur = mesh.clone();
    let mut best = mesh.positions.clone();
    let mut best_pairs = usize::MAX;
    let mut best_iteration = 0;
    let mut initial_pairs = 0;
    let mut analyzer = Analyzer::default();
    let mut responder = Responder::default();
    let mut mobility = vec![0.0f64; mesh.vertex_count()];
    let mut ring = RingScratch::default();
    let mut ever_moved = vec![false; mesh.vertex_count()];
    // Moved or flagged in some iteration: where the resolve may have left an exact contact.
    let mut involved = vec![false; mesh.vertex_count()];
    // Each inside vertex's latest target location on the other side (for `polish`).
    let mut last_target: Vec<Option<Location>> = vec![None; mesh.vertex_count()];
    let mut relax_passes = opts.settings.relax_iterations;
    let mut since_best = 0usize;
    let mut growing = 0usize;
    let mut idle = 0usize;
    let mut previous_pairs = usize::MAX;
    let mut stopped: Option<String> = None;
    let mut iterations = 0;
    let s = &opts.settings;
    let max_iters = opts.max_iters.max(1);
    let t0 = std::time::Instant::now();
    let mut analysis = analyzer.run(&cur, &topo)?;
    let mut analysis_ms = t0.elapsed().as_secs_f64() * 1e3;
    let mut corrected: Vec<[f64; 3]> = Vec::new();
    let mut trial = cur.clone();
    for it in 0..max_iters {
        iterations = it + 1;
        let pairs = analysis.intersecting_pairs.len();
        if it == 0 {
            initial_pairs = pairs;
        }
        if pairs < best_pairs {
            since_best = 0;
        } else {
            since_best += 1;
        }
        growing = if pairs > previous_pairs && pairs > best_pairs {
            growing + 1
        } else {
            0
        };
        if pairs < previous_pairs {
            idle = 0;
        }
        previous_pairs = pairs;
        if pairs <= best_pairs {
            best_pairs = pairs;
            best.clone_from(&cur.positions);
            best_iteration = it;
        }
        if growing >= GROWTH_STOP {
            stopped = Some(format!(
                "the intersecting pairs grew for {growing} iterations in a row (to {pairs}); kept the best mesh, {best_pairs} pairs at iteration {best_iteration}"
            ));
        }
        let mut report = IterationReport {
            iteration: it,
            intersecting_pairs: pairs,
            paths: KindCounts::of(&analysis),
            targets: 0,
            skipped_paths: 0,
            issues: vec![],
            max_move: 0.0,
            analysis_ms,
            response_ms: 0.0,
        };
        if pairs == 0 || it + 1 == max_iters || stopped.is_some() {
            on_iteration(&report);
            if pairs == 0 && it > 0 {
                polish(
                    &mut cur,
                    &mut trial,
                    mesh,
                    &topo,
                    &rest,
                    &mobility,
                    &ever_moved,
                    &last_target,
                    s,
                    relax_passes,
                    &mut analyzer,
                )?;
                separate_contacts(
                    &mut cur,
                    &topo,
                    &involved,
                    s.contact_step * mean_edge,
                    &mut analyzer,
                )?;
                snap_back(
                    &mut cur,
                    &mut trial,
                    mesh,
                    &topo,
                    s.snap_back * mean_edge,
                    &mut analyzer,
                )?;
                best.clone_from(&cur.positions);
            }
            break;
        }
        let resp = responder.run(&cur, &topo, &analysis, s)?;
        report.targets = resp.targets;
        report.skipped_paths = resp.issues.len();
        report.issues = resp.issues.iter().map(|i| i.error.to_string()).collect();
        report.response_ms = resp.timings.total;
        report.max_move = apply_correction(
            &mut cur.positions,
            resp,
            opts.mode,
            s,
            // Stalled for `stall_iterations`: pin the corrected vertices during relaxation, so
            // the relaxation cannot undo what the corrections do.
            [
                min_move,
                max_move,
                if since_best >= s.stall_iterations {
                    0.0
                } else {
                    s.moved_mobility
                },
            ],
            &mut mobility,
            [&mut ever_moved, &mut involved],
        );
        for t in responder.targets() {
            last_target[t.vertex as usize] = Some(t.at);
        }
        if report.max_move > 0.0 {
            idle = 0;
        } else {
            idle += 1;
            if idle >= IDLE_STOP {
                let why = match report.issues.first() {
                    Some(issue) => format!(
                        "{} of {} paths could not be corrected, first: {issue}",
                        report.skipped_paths,
                        analysis.paths.len()
                    ),
                    None => format!("the response found {} targets", report.targets),
                };
                stopped = Some(format!(
                    "the correction moved no vertex for {idle} iterations ({why}); kept the best mesh, {best_pairs} pairs at iteration {best_iteration}"
                ));
                on_iteration(&report);
                break;
            }
        }
        // The mobile band grows with the penetration depth (in edge lengths), so a deep
        // intersection on a fine mesh spreads its correction over as many rings as it needs.
        let depth = responder
            .targets()
            .iter()
            .map(|t| dist(t.world, cur.positions[t.vertex as usize]))
            .fold(report.max_move, f64::max);
        let rings = s
            .relax_rings
            .max((s.depth_rings * depth / mean_edge).ceil().min(1e4) as u32);
        relax_passes = s.relax_iterations.max(2 * rings);
        spread_mobility(&topo, &mut mobility, s.far_mobility, rings, &mut ring);
        on_iteration(&report);

        // Relax. If the relaxed mesh made no progress, look at the unrelaxed one: keep it if it
        // is better, and if it is clean, keep the most relaxed blend that stays clean.
        corrected.clone_from(&cur.positions);
        relax(&mut cur.positions, &topo, &rest, &mobility, relax_passes);
        let t0 = std::time::Instant::now();
        let relaxed = analyzer.run(&cur, &topo)?;
        if relaxed.is_clean() || relaxed.intersecting_pairs.len() < pairs {
            // Clean, or still progressing: keep the relaxed mesh.
            analysis = relaxed;
        } else {
            trial.positions.clone_from(&corrected);
            let unrelaxed = analyzer.run(&trial, &topo)?;
            if unrelaxed.is_clean() {
                // Keep the most relaxed blend that stays clean.
                let mut accepted = unrelaxed;
                for t in [0.5, 0.25, 0.125] {
                    for ((p, c), r) in trial
                        .positions
                        .iter_mut()
                        .zip(&corrected)
                        .zip(&cur.positions)
                    {
                        for k in 0..3 {
                            p[k] = c[k] + t * (r[k] - c[k]);
                        }
                    }
                    let a = analyzer.run(&trial, &topo)?;
                    if a.is_clean() {
                        accepted = a;
                        break;
                    }
                    trial.positions.clone_from(&corrected);
                }
                std::mem::swap(&mut cur.positions, &mut trial.positions);
                analysis = accepted;
            } else if unrelaxed.intersecting_pairs.len() < relaxed.intersecting_pairs.len() {
                cur.positions.clone_from(&corrected);
                analysis = unrelaxed;
            } else {
                analysis = relaxed;
            }
        }
        analysis_ms = t0.elapsed().as_secs_f64() * 1e3;
    }
    let mut out = cur;
    out.positions = best;
    let summary = summarize(
        mesh,
        &out,
        &topo,
        &rest,
        iterations,
        best_iteration,
        initial_pairs,
        best_pairs,
        opts.mode,
    );
    let summary = ResolveSummary {
        stopped: stopped.filter(|_| !summary.clean),
        ..summary
    };
    Ok(ResolveOutcome { mesh: out, summary })
}

/// Once clean: further relaxation rounds over the region the corrections touched, to bring
/// edge lengths back toward the input's. A round is kept only if the mesh stays
/// intersection-free and its edge-length error goes down; otherwise the step is halved (and
/// doubled again, up to a full round, after a kept one).
///
/// The input's edge lengths describe the tangled shape, so plain relaxation pulls corrected
/// cloth back through. During polishing, every vertex a correction moved is held on the far
/// side of where the corrections brought it: along its total correction (its position in the
/// clean mesh minus its input position) it may not come closer to its last target (a point of
/// the other side's cloth, which moves with that cloth; the input position for a vertex that
/// never had a target) than the clean mesh has it. It stays free to slide sideways or go
/// further, and both sheets of a pair may move together.
#[allow(clippy::too_many_arguments)]
fn polish(
    cur: &mut Mesh,
    trial: &mut Mesh,
    input: &Mesh,
    topo: &Topology,
    rest: &[f64],
    mobility: &[f64],
    ever_moved: &[bool],
    last_target: &[Option<Location>],
    s: &ResponseSettings,
    passes: u32,
    analyzer: &mut Analyzer,
) -> Result<(), ResolveError> {
    let mob: Vec<f64> = mobility
        .iter()
        .zip(ever_moved)
        .map(|(&m, &moved)| if moved { 1.0 } else { m })
        .collect();
    // Each corrected vertex's floor: its unit correction direction, the point it is measured
    // from (its last target on the other side, which moves with that cloth, or else its input
    // position) and how far along the direction the clean mesh has it from that point.
    let world_at = |x: &[[f64; 3]], v: usize| -> [f64; 3] {
        match &last_target[v] {
            Some(at) => {
                let tri = input.triangles[at.tri as usize];
                let mut w = [0.0; 3];
                for (c, &b) in tri.iter().zip(&at.bary) {
                    for k in 0..3 {
                        w[k] += b * x[*c as usize][k];
                    }
                }
                w
            }
            None => input.positions[v],
        }
    };
    let floors: Vec<(u32, [f64; 3], f64)> = (0..cur.vertex_count())
        .filter(|&v| ever_moved[v])
        .filter_map(|v| {
            let d = [0, 1, 2].map(|k| cur.positions[v][k] - input.positions[v][k]);
            let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            if !(len > 0.0 && len.is_finite()) {
                return None;
            }
            let n = d.map(|c| c / len);
            let y = world_at(&cur.positions, v);
            let floor: f64 = (0..3).map(|k| (cur.positions[v][k] - y[k]) * n[k]).sum();
            Some((v as u32, n, floor))
        })
        .collect();
    let mut error = edge_error(&cur.positions, topo, rest);
    let mut t = 1.0f64;
    for _ in 0..s.polish_rounds {
        trial.positions.clone_from(&cur.positions);
        for _ in 0..passes.max(1) {
            relax(&mut trial.positions, topo, rest, &mob, 1);
            for &(v, n, floor) in &floors {
                let q = world_at(&trial.positions, v as usize);
                let p = &mut trial.positions[v as usize];
                let along: f64 = (0..3).map(|k| (p[k] - q[k]) * n[k]).sum();
                if along < floor {
                    for k in 0..3 {
                        p[k] += (floor - along) * n[k];
                    }
                }
            }
        }
        if t < 1.0 {
            for (p, c) in trial.positions.iter_mut().zip(&cur.positions) {
                for k in 0..3 {
                    p[k] = c[k] + t * (p[k] - c[k]);
                }
            }
        }
        let e = edge_error(&trial.positions, topo, rest);
        if e < error && analyzer.run(trial, topo)?.is_clean() {
            std::mem::swap(&mut cur.positions, &mut trial.positions);
            error = e;
            t = (2.0 * t).min(1.0);
        } else {
            t *= 0.5;
        }
    }
    Ok(())
}

/// Sum of squared relative edge-length changes against `rest`.
fn edge_error(x: &[[f64; 3]], topo: &Topology, rest: &[f64]) -> f64 {
    topo.edges
        .iter()
        .zip(rest)
        .filter(|(_, &r)| r > 0.0)
        .map(|(&[a, b], &r)| ((dist(x[a as usize], x[b as usize]) - r) / r).powi(2))
        .sum()
}

/// Moves apart the vertices in `involved` that sit exactly (bit for bit) on another vertex:
/// each moves `step` along its own area-weighted normal, to the side where the exact analysis
/// still finds the mesh clean (trying `+n`, then `-n`, halving the step up to three times); a
/// vertex for which no trial stays clean is left where it is.
fn separate_contacts(
    cur: &mut Mesh,
    topo: &Topology,
    involved: &[bool],
    step: f64,
    analyzer: &mut Analyzer,
) -> Result<(), ResolveError> {
    if !(step > 0.0 && step.is_finite()) {
        return Ok(());
    }
    let key = |p: [f64; 3]| p.map(|c| if c == 0.0 { 0u64 } else { c.to_bits() });
    let mut at: std::collections::HashMap<[u64; 3], Vec<u32>> = Default::default();
    for (v, p) in cur.positions.iter().enumerate() {
        at.entry(key(*p)).or_default().push(v as u32);
    }
    let mut contacts: Vec<u32> = at
        .into_values()
        .filter(|g| g.len() > 1 && g.iter().any(|&v| involved[v as usize]))
        .flatten()
        .collect();
    contacts.sort_unstable();
    for v in contacts {
        let n = vertex_normal(cur, topo, v);
        let p0 = cur.positions[v as usize];
        let mut moved = false;
        let mut h = step;
        for _ in 0..4 {
            for sign in [1.0, -1.0] {
                cur.positions[v as usize] = [0, 1, 2].map(|k| p0[k] + sign * h * n[k]);
                if analyzer.run(cur, topo)?.is_clean() {
                    moved = true;
                    break;
                }
            }
            if moved {
                break;
            }
            h *= 0.5;
        }
        if !moved {
            cur.positions[v as usize] = p0;
        }
    }
    Ok(())
}

/// Puts every vertex coordinate that moved less than `limit` back exactly where it was in
/// `input` (flat cloth the relaxation only slid within its plane stays exactly flat), if the
/// mesh stays clean that way.
fn snap_back(
    cur: &mut Mesh,
    trial: &mut Mesh,
    input: &Mesh,
    topo: &Topology,
    limit: f64,
    analyzer: &mut Analyzer,
) -> Result<(), ResolveError> {
    trial.positions.clone_from(&cur.positions);
    let mut changed = false;
    for (p, q) in trial.positions.iter_mut().zip(&input.positions) {
        for k in 0..3 {
            if p[k] != q[k] && (p[k] - q[k]).abs() < limit {
                p[k] = q[k];
                changed = true;
            }
        }
    }
    if changed && analyzer.run(trial, topo)?.is_clean() {
        std::mem::swap(&mut cur.positions, &mut trial.positions);
    }
    Ok(())
}

/// The area-weighted unit normal at vertex `v` (zero if its triangles have no area).
fn vertex_normal(mesh: &Mesh, topo: &Topology, v: u32) -> [f64; 3] {
    let mut n = [0.0f64; 3];
    for &t in topo.vertex_tris(v) {
        let [a, b, c] = mesh.triangle_points(t as usize);
        let (u, w) = (
            [b[0] - a[0], b[1] - a[1], b[2] - a[2]],
            [c[0] - a[0], c[1] - a[1], c[2] - a[2]],
        );
        n[0] += u[1] * w[2] - u[2] * w[1];
        n[1] += u[2] * w[0] - u[0] * w[2];
        n[2] += u[0] * w[1] - u[1] * w[0];
    }
    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    if len > 0.0 && len.is_finite() {
        n.map(|c| c / len)
    } else {
        [0.0; 3]
    }
}

/// Moves the vertices by the response; sets each vertex's relaxation mobility; returns the
/// largest move.
fn apply_correction(
    x: &mut [[f64; 3]],
    resp: &crate::response::Response,
    mode: Mode,
    s: &ResponseSettings,
    [min_move, max_step, moved_mobility]: [f64; 3],
    mobility: &mut [f64],
    [ever_moved, involved]: [&mut [bool]; 2],
) -> f64 {
    let force_gain = if s.stiffness > 0.0 {
        s.force_step / s.stiffness
    } else {
        0.0
    };
    let push_gain = if s.boundary_stiffness > 0.0 {
        s.force_step / s.boundary_stiffness
    } else {
        0.0
    };
    let mut max_move = 0.0f64;
    for (v, p) in x.iter_mut().enumerate() {
        let f = resp.forces[v].map(f64::from);
        let flags = resp.flags[v];
        // Force-driven moves are capped at `max_step`; direct-separation displacements are not
        // (they are the paper's one-step separation).
        let cap = |d: [f64; 3]| {
            let m = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            if m > max_step {
                d.map(|c| c * max_step / m)
            } else {
                d
            }
        };
        let mut d = match mode {
            Mode::Forces => cap(f.map(|c| c * force_gain)),
            Mode::Displace if flags & BOUNDARY_PUSH != 0 => {
                let d = resp.displacements[v].map(f64::from);
                let push = cap(f.map(|c| c * push_gain));
                [0, 1, 2].map(|k| d[k] + push[k])
            }
            Mode::Displace => resp.displacements[v].map(f64::from),
        };
        let mut m = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        if m > 0.0 && m < min_move {
            d = d.map(|c| c * min_move / m);
            m = min_move;
        }
        for k in 0..3 {
            p[k] += d[k];
        }
        max_move = max_move.max(m);
        ever_moved[v] |= m > 0.0;
        involved[v] |= m > 0.0 || flags != 0;
        mobility[v] = if m > 0.0 {
            moved_mobility
        } else if flags != 0 {
            1.0
        } else {
            s.far_mobility
        };
    }
    max_move
}

/// Scratch of [`spread_mobility`].
#[derive(Default)]
struct RingScratch {
    seen: Vec<bool>,
    ring: Vec<u32>,
    next: Vec<u32>,
}

/// Makes the `relax_rings` edge rings around the corrected and flagged vertices mobile, falling
/// off with the ring, so the cloth around a correction follows it instead of the correction
/// tearing it, while cloth farther away stays put.
fn spread_mobility(
    topo: &Topology,
    mobility: &mut [f64],
    far_mobility: f64,
    rings: u32,
    r: &mut RingScratch,
) {
    let n = mobility.len();
    r.seen.clear();
    r.seen.resize(n, false);
    r.ring.clear();
    for (v, &m) in mobility.iter().enumerate() {
        if m != far_mobility {
            r.seen[v] = true;
            r.ring.push(v as u32);
        }
    }
    for k in 0..rings {
        // Mobility falls off linearly from 1 next to the correction to `far_mobility`.
        let t = (k + 1) as f64 / (rings + 1) as f64;
        let m = 1.0 + t * (far_mobility - 1.0);
        r.next.clear();
        for &v in &r.ring {
            for &e in topo.vertex_edges(v) {
                let w = topo.other_vertex(e, v) as usize;
                if !r.seen[w] {
                    r.seen[w] = true;
                    mobility[w] = m;
                    r.next.push(w as u32);
                }
            }
        }
        std::mem::swap(&mut r.ring, &mut r.next);
    }
}

/// Gauss-Seidel passes over the edges toward their rest lengths, weighted by mobility.
pub(crate) fn relax(
    x: &mut [[f64; 3]],
    topo: &Topology,
    rest: &[f64],
    mobility: &[f64],
    passes: u32,
) {
    for _ in 0..passes {
        for (e, &[a, b]) in topo.edges.iter().enumerate() {
            let (a, b) = (a as usize, b as usize);
            let (wa, wb) = (mobility[a], mobility[b]);
            let w = wa + wb;
            if w <= 0.0 {
                continue;
            }
            let d = [x[b][0] - x[a][0], x[b][1] - x[a][1], x[b][2] - x[a][2]];
            let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            if !(len > 0.0 && len.is_finite()) {
                continue;
            }
            let c = (len - rest[e]) / len;
            for k in 0..3 {
                x[a][k] += wa / w * c * d[k];
                x[b][k] -= wb / w * c * d[k];
            }
        }
    }
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

#[allow(clippy::too_many_arguments)]
fn summarize(
    input: &Mesh,
    out: &Mesh,
    topo: &Topology,
    rest: &[f64],
    iterations: usize,
    best_iteration: usize,
    initial_pairs: usize,
    final_pairs: usize,
    mode: Mode,
) -> ResolveSummary {
    let mut e2 = 0.0;
    for (e, &[a, b]) in topo.edges.iter().enumerate() {
        let l = dist(out.positions[a as usize], out.positions[b as usize]);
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
    let diag = dist(lo, hi).max(f64::MIN_POSITIVE);
    let (mut d2, mut dmax) = (0.0, 0.0f64);
    for (p, q) in input.positions.iter().zip(&out.positions) {
        let d = dist(*p, *q);
        d2 += d * d;
        dmax = dmax.max(d);
    }
    let nv = input.vertex_count().max(1) as f64;
    ResolveSummary {
        clean: final_pairs == 0,
        iterations,
        best_iteration,
        initial_pairs,
        final_pairs,
        rms_edge_change: (e2 / topo.edges.len().max(1) as f64).sqrt(),
        rms_displacement: (d2 / nv).sqrt() / diag,
        max_displacement: dmax / diag,
        mode,
        stopped: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::response::test_meshes::two_sheets;

    #[test]
    fn relax_restores_rest_lengths_and_respects_mobility() {
        let mut m = two_sheets(5, 0.0);
        let topo = Topology::build(&m).unwrap();
        let rest: Vec<f64> = topo
            .edges
            .iter()
            .map(|&[a, b]| dist(m.positions[a as usize], m.positions[b as usize]))
            .collect();
        let orig = m.positions.clone();
        m.positions[12][0] += 0.1;
        m.positions[12][1] -= 0.05;
        let mut mob = vec![0.0; m.vertex_count()];
        mob[12] = 1.0;
        relax(&mut m.positions, &topo, &rest, &mob, 50);
        assert!(
            dist(m.positions[12], orig[12]) < 1e-6,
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

        // (Separating touching vertices is checked on every scene by tests/resolve_scenes.rs:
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
                let d = dist(out.mesh.positions[v], mesh.positions[v]);
                assert!(d < 0.03, "vertex {v} moved {d}");
            }
            assert!(out.summary.rms_edge_change < 0.05, "{:?}", out.summary);
        }
    }
}
