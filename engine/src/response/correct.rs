//! Corrections in physical units: what the response's pulls ask for, as one position change per
//! vertex for the next step, bounded and momentum-conserving by construction, and given as a
//! force, a velocity change and a position change (the three forms of one correction).
//!
//! Every correction of the response is a *pull* between two points of the cloth: an inside
//! point `a` (a vertex, or a sample point of a triangle) and a point `b` on the partner side (a
//! target, given by a triangle and barycentric weights), with the relative displacement `goal`
//! that would carry `a` to its aim past the partner surface. Each pull is a constraint solved
//! the way position-based dynamics solves one, with the vertices' inverse masses `w`:
//!
//! - the pull's correction `c` is the share of `gain * goal` the two points are not already
//!   moving by: the relative motion of `a` and `b` over the last step, measured from the last
//!   two frames, is subtracted along the pull's direction, so a correction the simulator
//!   carries as velocity is not given again (and one that overshoots is braked);
//! - `lambda = c / W`, `W = sum_a alpha_i^2 w_i + sum_b beta_j^2 w_j` (a vertex among both
//!   points' corners counts in each sum); corner `i` of `a` moves
//!   `alpha_i w_i lambda`, corner `j` of `b` moves `-beta_j w_j lambda`. Without pinned corners
//!   the mass-weighted sum of the moves is `lambda - lambda = 0`: momentum is conserved. A pinned
//!   vertex (`w = 0`) never moves, its partner takes the whole correction, and the momentum the
//!   pinned vertex would have taken is not given to anyone.
//! - Spreading: each pull's moves are spread over [`ResponseSettings::spread_rings`] edge rings
//!   (see `spread_moves`): the momentum of every vertex it moves is handed on in equal shares
//!   to the vertex and its free neighbours, once a ring, and the result is scaled back to the
//!   pull's largest move. A pull whose moves sum to zero momentum still does, pinned vertices
//!   take nothing, and the two sides of the pull move as patches instead of single vertices
//!   against their neighbours (which asks the cloth to stretch, and stiff edges undo it within
//!   the step).
//! - The step bound: with `G_v` the sum of the magnitudes of every pull's (spread) move of
//!   vertex `v` and `B_v = min(step_bound, max_speed dt) * h_v` (`h_v` its local edge length),
//!   every pull is scaled by `min(1, min over its vertices of B_v / G_v)`. By the triangle inequality no vertex moves
//!   more than `B_v`, whatever the masses, the time step and the number of pulls on it; and a
//!   pull scaled as a whole still conserves momentum.
//!
//! The move `dx` of each vertex is then given as `displacement = dx`, `velocity = dx / dt` and
//! `force = m dx / dt^2`.

use super::keep_apart::Keeper;
use super::track::Tracker;
use super::vertex_map::VertexMap;
use super::{Location, Physics, ResponseSettings, Touched};
use crate::mesh::{Mesh, Topology};
use crate::vec3::Vec3;
use rustc_hash::FxHashMap;

/// Up to three weighted vertices: a vertex (one corner of weight 1) or a point of a triangle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Corners {
    pub(crate) v: [u32; 3],
    pub(crate) w: [f64; 3],
    pub(crate) n: u8,
}

impl Corners {
    pub(crate) fn vertex(v: u32) -> Self {
        Corners {
            v: [v, 0, 0],
            w: [1.0, 0.0, 0.0],
            n: 1,
        }
    }

    pub(crate) fn on_triangle(mesh: &Mesh, tri: u32, bary: [f64; 3]) -> Self {
        Corners {
            v: mesh.triangles[tri as usize],
            w: bary,
            n: 3,
        }
    }

    /// The point at `s` along edge `e` (`e[0]` at 0).
    pub(crate) fn on_edge(e: [u32; 2], s: f64) -> Self {
        Corners {
            v: [e[0], e[1], 0],
            w: [1.0 - s, s, 0.0],
            n: 2,
        }
    }

    pub(crate) fn of_location(mesh: &Mesh, at: &Location) -> Self {
        Self::on_triangle(mesh, at.tri, at.bary)
    }

    pub(crate) fn iter(&self) -> impl Iterator<Item = (u32, f64)> + '_ {
        (0..self.n as usize).map(|k| (self.v[k], self.w[k]))
    }

    /// The weighted point in `positions`.
    fn point(&self, positions: impl Fn(u32) -> [f64; 3]) -> [f64; 3] {
        let mut p = [0.0; 3];
        for (v, w) in self.iter() {
            let x = positions(v);
            for k in 0..3 {
                p[k] += w * x[k];
            }
        }
        p
    }
}

/// One pull: move point `a` by `goal` relative to point `b`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Pull {
    pub(crate) a: Corners,
    pub(crate) b: Corners,
    /// The relative displacement of `a` against `b` that reaches the aim (world units).
    pub(crate) goal: [f64; 3],
    /// The path the pull belongs to (its id in the analysis), `u32::MAX` for a settling pull,
    /// [`super::keep_apart::KEEP_PATH`] for a keeper's.
    pub(crate) path: u32,
    /// Whether `goal` already counts the motion of the last step (a prediction): the solve does
    /// not subtract it again.
    pub(crate) predicted: bool,
}

impl Pull {
    /// The relative position `a - b` as weighted corners: `+alpha` for `a`'s, `-beta` for `b`'s.
    /// A vertex among both points' corners is listed twice, on purpose: merged, a pull between
    /// two points made of nearly the same corners (adjacent triangles meeting at a loop vertex)
    /// would have a vanishing `W` and ask every step for the largest move the bound allows; kept
    /// apart, `W` is that of two independent points.
    fn coefficients(&self) -> ([(u32, f64); 6], usize) {
        let mut out = [(0u32, 0.0f64); 6];
        let mut n = 0;
        let mut add = |v: u32, c: f64| {
            out[n] = (v, c);
            n += 1;
        };
        for (v, w) in self.a.iter() {
            add(v, w);
        }
        for (v, w) in self.b.iter() {
            add(v, -w);
        }
        (out, n)
    }
}

/// The report numbers of one physical frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CouplingReport {
    /// Paths that continue a path of an earlier frame.
    pub tracked_paths: u32,
    /// Paths smaller than when last seen.
    pub shrinking_paths: u32,
    /// Paths not smaller than when last seen.
    pub stalled_paths: u32,
    /// Frames the oldest path has lived.
    pub oldest_path_frames: u32,
    /// Vertices of cleared paths still held apart.
    pub settling_vertices: u32,
    /// The largest move, in local edge lengths.
    pub max_step: f32,
    /// Vertices pushed apart this frame because they were about to come closer than the gap to
    /// a triangle (only with [`super::SelfContact::Daemon`]).
    pub kept_apart: u32,
}

/// The state of the physical corrections kept between frames: the positions of the vertices
/// moved last frame (for the relative motion) and the path tracker.
#[derive(Default)]
pub(crate) struct Corrector {
    /// Positions, at the last frame, of the vertices its pulls involved.
    prev: FxHashMap<u32, [f64; 3]>,
    next_prev: FxHashMap<u32, [f64; 3]>,
    pub(crate) tracker: Tracker,
    pub(crate) keeper: Keeper,
    /// Per vertex: the sum of the magnitudes of its (spread) moves over all pulls.
    gross: VertexMap<f64>,
    /// Per vertex: its move, the pulls' scaled moves summed.
    moves: VertexMap<[f64; 3]>,
    /// Per vertex: its local edge length, computed when first needed.
    h: VertexMap<f64>,
    /// Per pull: its unscaled, spread moves (`ranges[i]` of `spread` for pull `i`).
    spread: Vec<(u32, [f64; 3])>,
    ranges: Vec<std::ops::Range<usize>>,
    /// Scratch of one pull's spreading: its own moves, and the momentum of the ring being
    /// handed on and of the next.
    own: VertexMap<[f64; 3]>,
    share: VertexMap<[f64; 6]>,
    next_share: VertexMap<[f64; 6]>,
}

impl Corrector {
    /// Forgets the motion measured so far (a frame without the physical solve passed, or frames
    /// were skipped: the last positions are not one step old).
    pub(crate) fn forget_motion(&mut self) {
        self.prev.clear();
        self.keeper.forget_motion();
    }

    /// Forgets everything (a new mesh).
    pub(crate) fn reset(&mut self) {
        *self = Corrector::default();
    }

    /// The mean length of the edges at `v` in the current positions.
    fn local_edge(&mut self, mesh: &Mesh, topo: &Topology, v: u32) -> f64 {
        if let Some(h) = self.h.get(v) {
            return h;
        }
        let edges = topo.vertex_edges(v);
        let sum: f64 = edges
            .iter()
            .map(|&e| {
                let [a, b] = topo.edges[e as usize];
                (Vec3(mesh.positions[a as usize]) - Vec3(mesh.positions[b as usize])).norm()
            })
            .sum();
        let h = if edges.is_empty() {
            0.0
        } else {
            sum / edges.len() as f64
        };
        *self.h.entry(v) = h;
        h
    }

    /// Solves `pulls` into one move per vertex and writes the three forms of it for every
    /// vertex moved (touching it). Returns the largest move in local edge lengths.
    pub(crate) fn solve(
        &mut self,
        mesh: &Mesh,
        topo: &Topology,
        pulls: &[Pull],
        physics: &Physics,
        settings: &ResponseSettings,
        out: &mut Outputs,
    ) -> f64 {
        let nv = mesh.vertex_count();
        self.gross.clear(nv);
        self.moves.clear(nv);
        self.h.clear(nv);
        self.spread.clear();
        self.ranges.clear();
        self.next_prev.clear();
        let pos = |v: u32| mesh.positions[v as usize];
        for p in pulls {
            let (coef, n) = p.coefficients();
            let coef = &coef[..n];
            // The relative motion of the two points over the last step: known only when every
            // corner was involved last frame (else taken as none).
            let mut rel = [0.0; 3];
            if !p.predicted && coef.iter().all(|(v, _)| self.prev.contains_key(v)) {
                for &(v, c) in coef {
                    let (x, x0) = (pos(v), self.prev[&v]);
                    for k in 0..3 {
                        rel[k] += c * (x[k] - x0[k]);
                    }
                }
            }
            let gl = Vec3(p.goal).norm();
            let mut c = [0.0; 3];
            if gl > 0.0 && gl.is_finite() {
                let along = (rel[0] * p.goal[0] + rel[1] * p.goal[1] + rel[2] * p.goal[2]) / gl;
                let s = (gl - along) / gl;
                c = p.goal.map(|g| g * s);
            }
            let wsum: f64 = coef
                .iter()
                .map(|&(v, c)| c * c * physics.inv_mass(v as usize))
                .sum();
            let lambda = if wsum > 0.0 && c.iter().all(|x| x.is_finite()) {
                c.map(|x| x / wsum)
            } else {
                [0.0; 3]
            };
            // The pull's own moves (a vertex among both points' corners merged), spread.
            let start = self.spread.len();
            self.own.clear(nv);
            for &(v, c) in coef {
                let wi = c * physics.inv_mass(v as usize);
                let m = self.own.entry(v);
                for k in 0..3 {
                    m[k] += wi * lambda[k];
                }
            }
            spread_moves(
                topo,
                physics,
                settings.spread_rings,
                &self.own,
                &mut self.share,
                &mut self.next_share,
                &mut self.spread,
            );
            for &(v, dx) in &self.spread[start..] {
                *self.gross.entry(v) += Vec3(dx).norm();
            }
            self.ranges.push(start..self.spread.len());
            for &(v, _) in coef {
                self.next_prev.insert(v, pos(v));
            }
        }
        // Scale each pull so that no vertex's moves add up past its bound.
        let limit = settings.step_limit(physics.dt);
        for i in 0..self.ranges.len() {
            let range = self.ranges[i].clone();
            let mut scale: f64 = 1.0;
            for j in range.clone() {
                let v = self.spread[j].0;
                let g = self.gross.get(v).unwrap_or(0.0);
                if g > 0.0 {
                    let bound = limit * self.local_edge(mesh, topo, v);
                    scale = scale.min(bound / g);
                }
            }
            for &(v, dx) in &self.spread[range] {
                let m = self.moves.entry(v);
                for k in 0..3 {
                    m[k] += scale * dx[k];
                }
            }
        }
        let dt = physics.dt;
        let mut max_step: f64 = 0.0;
        for (v, dx) in self.moves.iter() {
            let i = v as usize;
            out.touched.touch(v);
            let h = self.h.get(v).unwrap_or(0.0);
            let len = Vec3(dx).norm();
            if h > 0.0 {
                max_step = max_step.max(len / h);
            }
            let m = physics.mass(i);
            // (Clamped to the largest f32: only absurd positions, 1e20 and up, reach it.)
            let f32_of = |x: f64| x.clamp(-(f32::MAX as f64), f32::MAX as f64) as f32;
            out.displacements[i] = dx.map(f32_of);
            out.velocities[i] = dx.map(|x| f32_of(x / dt));
            out.forces[i] = dx.map(|x| f32_of(m * x / (dt * dt)));
        }
        std::mem::swap(&mut self.prev, &mut self.next_prev);
        max_step
    }
}

/// Appends to `out` the moves `own` (one pull's, unscaled) spread over `rings` edge rings: the
/// momentum `m dx` of each moved vertex is handed on, `rings` times, in equal shares to the
/// vertex and its neighbours that can move (pinned ones take none), which keeps the sum of
/// `m dx`; the spread moves are then scaled so that the largest is the largest of `own`. With a
/// uniform mass the result does not depend on the mass.
///
/// Where the two sides of a pull share their neighbourhood (two triangles at a vertex, pulled
/// apart), their spread momenta cancel. When the largest spread move is not known to 10 bits
/// (from a bound on the spreading's rounding error, itself from the spread of the momenta's
/// magnitudes), there is no spread form of the pull, and its own moves are given unspread.
///
/// A pull that conserves momentum still does; one with a pinned corner (whose share nobody
/// takes) has its momentum scaled with its moves.
fn spread_moves(
    topo: &Topology,
    physics: &Physics,
    rings: u32,
    own: &VertexMap<[f64; 3]>,
    share: &mut VertexMap<[f64; 6]>,
    next: &mut VertexMap<[f64; 6]>,
    out: &mut Vec<(u32, [f64; 3])>,
) {
    let unspread = |out: &mut Vec<(u32, [f64; 3])>| {
        out.extend(own.iter().filter(|(_, d)| *d != [0.0; 3]));
    };
    let peak = own.iter().map(|(_, d)| Vec3(d).norm()).fold(0.0, f64::max);
    if rings == 0 || !(peak > 0.0 && peak.is_finite()) {
        unspread(out);
        return;
    }
    let nv = topo.vertex_count();
    // Per vertex: the momentum handed on (3) and the sum of its magnitudes (3), which bounds
    // the rounding error of the first.
    share.clear(nv);
    let mut p0 = [0.0; 3];
    for (v, d) in own.iter() {
        let m = physics.mass(v as usize);
        if physics.inv_mass(v as usize) > 0.0 {
            let p = d.map(|x| x * m);
            for c in 0..3 {
                p0[c] += p[c];
            }
            *share.entry(v) = [p[0], p[1], p[2], p[0].abs(), p[1].abs(), p[2].abs()];
        }
    }
    let free = |v: u32| physics.inv_mass(v as usize) > 0.0;
    let mut most = 1usize;
    for _ in 0..rings {
        next.clear(nv);
        for (v, p) in share.iter() {
            let edges = topo.vertex_edges(v);
            let n = 1 + edges
                .iter()
                .filter(|&&e| free(topo.other_vertex(e, v)))
                .count();
            most = most.max(n);
            let q = p.map(|x| x / n as f64);
            let mut give = |u: u32| {
                let t = next.entry(u);
                for k in 0..6 {
                    t[k] += q[k];
                }
            };
            give(v);
            for &e in edges {
                let u = topo.other_vertex(e, v);
                if free(u) {
                    give(u);
                }
            }
        }
        std::mem::swap(share, next);
    }
    // A vertex of the last ring takes at most its degree + 1 shares.
    for &v in share.keys() {
        most = most.max(1 + topo.vertex_edges(v).len());
    }
    // Each ring divides once and adds at most `most` shares into a vertex (and the shares of
    // the magnitudes bound every partial sum), after the one product `m dx`: the error of a
    // momentum component is at most `(rings (most + 2) + 1) eps` times its magnitude share,
    // doubled for safety.
    let gamma = 2.0 * (f64::from(rings) * (most as f64 + 2.0) + 1.0) * f64::EPSILON;
    let start = out.len();
    let (mut spread_peak, mut error): (f64, f64) = (0.0, 0.0);
    for (v, p) in share.iter() {
        let w = physics.inv_mass(v as usize);
        let d = [p[0] * w, p[1] * w, p[2] * w];
        spread_peak = spread_peak.max(Vec3(d).norm());
        error = error.max(gamma * w * Vec3([p[3], p[4], p[5]]).norm());
        out.push((v, d));
    }
    // The spread form is used only when its largest move is known to 10 bits (its error at most
    // 1/1024 of it), so scaling it back to the pull's largest move cannot blow rounding up into
    // a move of its own.
    if !(spread_peak > 1024.0 * error && spread_peak.is_finite()) {
        out.truncate(start);
        unspread(out);
        return;
    }
    // Scaled back to the pull's largest move, and the momentum the rounding added (which the
    // scaling grows where the sides nearly cancelled) taken out evenly by mass.
    let k = peak / spread_peak;
    let (mut p, mut mass) = ([0.0; 3], 0.0);
    for (v, d) in out[start..].iter_mut() {
        let m = physics.mass(*v as usize);
        for c in 0..3 {
            d[c] *= k;
            p[c] += m * d[c];
        }
        mass += m;
    }
    let drift = if mass > 0.0 {
        [0, 1, 2].map(|c| (p[c] - k * p0[c]) / mass)
    } else {
        [0.0; 3]
    };
    // The drift taken out, and only the nonzero moves of `out[start..]` kept, in order.
    let mut kept = start;
    for j in start..out.len() {
        let (v, d) = out[j];
        let d = [d[0] - drift[0], d[1] - drift[1], d[2] - drift[2]];
        if d != [0.0; 3] {
            out[kept] = (v, d);
            kept += 1;
        }
    }
    out.truncate(kept);
}

/// The per-vertex output buffers the corrector writes, and the list of vertices written.
pub(crate) struct Outputs<'a> {
    pub(crate) touched: &'a mut Touched,
    pub(crate) forces: &'a mut [[f32; 3]],
    pub(crate) velocities: &'a mut [[f32; 3]],
    pub(crate) displacements: &'a mut [[f32; 3]],
}

/// The unit normal of triangle `tri` (zero for a degenerate one).
pub(crate) fn unit_normal(mesh: &Mesh, tri: u32) -> [f64; 3] {
    let [a, b, c] = mesh.triangle_points(tri as usize);
    Vec3::unit_normal(Vec3(a), Vec3(b), Vec3(c)).0
}

/// The weighted point of `c` in the current positions.
pub(crate) fn point(mesh: &Mesh, c: &Corners) -> [f64; 3] {
    c.point(|v| mesh.positions[v as usize])
}

#[cfg(test)]
mod tests {
    use crate::mesh::Topology;
    use crate::response::test_meshes::two_sheets;
    use crate::response::{Masses, Physics, Responder, ResponseSettings};
    use crate::vec3::Vec3;

    /// A bump of sheet A through sheet B, analysed for real.
    fn tangled() -> (crate::mesh::Mesh, Topology, crate::gia::Analysis) {
        let mesh = two_sheets(17, 2.0);
        let topo = Topology::build(&mesh).unwrap();
        let a = crate::gia::analyze_with_topology(&mesh, &topo).unwrap();
        assert!(!a.paths.is_empty());
        (mesh, topo, a)
    }

    fn local_edge(mesh: &crate::mesh::Mesh, topo: &Topology, v: usize) -> f64 {
        let e = topo.vertex_edges(v as u32);
        e.iter()
            .map(|&e| {
                let [a, b] = topo.edges[e as usize];
                (Vec3(mesh.positions[a as usize]) - Vec3(mesh.positions[b as usize])).norm()
            })
            .sum::<f64>()
            / e.len() as f64
    }

    /// `own` spread over `rings` rings, with fresh scratch maps.
    fn spread(
        topo: &Topology,
        physics: &Physics,
        rings: u32,
        own: &[(u32, [f64; 3])],
    ) -> Vec<(u32, [f64; 3])> {
        let mut map = super::VertexMap::default();
        map.clear(topo.vertex_count());
        for &(v, d) in own {
            *map.entry(v) = d;
        }
        let mut out = Vec::new();
        super::spread_moves(
            topo,
            physics,
            rings,
            &map,
            &mut Default::default(),
            &mut Default::default(),
            &mut out,
        );
        out
    }

    /// Vertices within `rings` edge rings of `v`, along edges between vertices other than
    /// `pinned`.
    fn ring(topo: &Topology, v: u32, rings: u32, pinned: u32) -> Vec<u32> {
        let mut seen = vec![v];
        for _ in 0..rings {
            let mut next = seen.clone();
            for &u in &seen {
                for &e in topo.vertex_edges(u) {
                    let w = topo.other_vertex(e, u);
                    if w != pinned {
                        next.push(w);
                    }
                }
            }
            next.sort_unstable();
            next.dedup();
            seen = next;
        }
        seen
    }

    #[test]
    fn a_spread_pull_moves_a_patch_keeps_its_momentum_and_spares_pinned_vertices() {
        let mesh = two_sheets(9, 0.0);
        let topo = Topology::build(&mesh).unwrap();
        let (a, b) = (4 * 9 + 4, 9 * 9 + 4 * 9 + 4);
        let pinned = topo.other_vertex(topo.vertex_edges(a)[0], a);
        let mut masses = vec![2e-3; mesh.vertex_count()];
        masses[a as usize] = 1e-3;
        masses[pinned as usize] = 0.0;
        let physics = Physics {
            masses: Masses::PerVertex(masses.clone()),
            dt: 2e-3,
            thickness: 0.0,
            self_contact: crate::response::SelfContact::Simulator,
        };
        // One pull's own moves: `a` up, `b` (on the other sheet) down, momentum balanced.
        let own = [(a, [0.0, 0.0, 4e-3]), (b, [0.0, 0.0, -2e-3])];
        for rings in 0..=4 {
            let out = spread(&topo, &physics, rings, &own);
            let inside_a = ring(&topo, a, rings, pinned);
            let inside_b = ring(&topo, b, rings, pinned);
            let mut p = [0.0; 3];
            let mut peak: f64 = 0.0;
            for &(v, d) in &out {
                assert!(
                    inside_a.contains(&v) || inside_b.contains(&v),
                    "rings {rings}: {v} moved, farther than {rings} rings or pinned"
                );
                for k in 0..3 {
                    p[k] += masses[v as usize] * d[k];
                }
                peak = peak.max(Vec3(d).norm());
                // Each sheet moves the way its own vertex was asked to.
                let up = inside_a.contains(&v);
                assert!(
                    if up { d[2] > 0.0 } else { d[2] < 0.0 },
                    "rings {rings}: {v} {d:?}"
                );
            }
            assert!(
                p.iter().all(|x| x.abs() < 1e-15),
                "rings {rings}: momentum {p:?}"
            );
            assert!(
                (peak - 4e-3).abs() < 1e-15,
                "rings {rings}: largest move {peak}"
            );
            let moved = |of: &[u32]| out.iter().filter(|(v, _)| of.contains(v)).count();
            // Every free vertex within the rings moves (momentum does not pass a pinned one).
            assert_eq!(moved(&inside_a), inside_a.len());
            assert_eq!(moved(&inside_b), inside_b.len());
        }
    }

    #[test]
    fn a_pull_whose_spread_cancels_is_given_unspread() {
        // One triangle: its corners share one neighbourhood, so two of them pulled apart
        // spread to exactly nothing.
        let mesh = crate::mesh::Mesh {
            positions: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            uvs: vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
            triangles: vec![[0, 1, 2]],
            tri_uvs: vec![[0, 1, 2]],
        };
        let topo = Topology::build(&mesh).unwrap();
        let physics = Physics {
            masses: Masses::Uniform(1e-3),
            dt: 2e-3,
            thickness: 0.0,
            self_contact: crate::response::SelfContact::Simulator,
        };
        let own = [(0, [0.0, 0.0, 1e-3]), (1, [0.0, 0.0, -1e-3])];
        for rings in 1..=3 {
            let out = spread(&topo, &physics, rings, &own);
            assert_eq!(
                out,
                vec![(0, [0.0, 0.0, 1e-3]), (1, [0.0, 0.0, -1e-3])],
                "rings {rings}"
            );
        }
    }

    #[test]
    fn step_bound_and_momentum_hold_for_any_mass_and_step() {
        let (mesh, topo, a) = tangled();
        let s = ResponseSettings::default();
        for mass in [1e-4, 1e-3, 1e-2, 1.0, 10.0] {
            for dt in [5e-4, 2e-3, 1.0 / 120.0, 8e-3] {
                let physics = Physics {
                    masses: Masses::Uniform(mass),
                    dt,
                    thickness: 0.0,
                    self_contact: crate::response::SelfContact::Simulator,
                };
                let r = Responder::default()
                    .run_with(&mesh, &topo, &a, &s, &physics)
                    .unwrap()
                    .clone();
                assert!(r.physical);
                let mut p = [0.0f64; 3];
                let mut scale = 0.0f64;
                let mut moved = 0;
                for v in 0..mesh.vertex_count() {
                    let d = r.displacements[v].map(f64::from);
                    let len = Vec3(d).norm();
                    let bound = s.step_limit(dt) * local_edge(&mesh, &topo, v);
                    assert!(
                        len <= bound * (1.0 + 1e-6),
                        "m {mass} dt {dt} v {v}: {len} > {bound}"
                    );
                    if len > 0.0 {
                        moved += 1;
                    }
                    // The three forms are one correction.
                    for k in 0..3 {
                        let vel = r.velocities[v][k] as f64;
                        assert!((vel * dt - d[k]).abs() <= 1e-5 * d[k].abs().max(1e-12));
                        let f = r.forces[v][k] as f64;
                        assert!((f - mass * vel / dt).abs() <= 1e-5 * f.abs().max(1e-20));
                        p[k] += mass * vel;
                        scale += (mass * vel).abs();
                    }
                }
                assert!(moved > 10, "{moved}");
                for k in 0..3 {
                    assert!(p[k].abs() <= 1e-5 * scale, "momentum {p:?} of {scale}");
                }
            }
        }
    }

    #[test]
    fn the_move_does_not_depend_on_a_uniform_mass() {
        let (mesh, topo, a) = tangled();
        let s = ResponseSettings::default();
        let run = |mass| {
            let physics = Physics {
                masses: Masses::Uniform(mass),
                dt: 2e-3,
                thickness: 0.0,
                self_contact: crate::response::SelfContact::Simulator,
            };
            Responder::default()
                .run_with(&mesh, &topo, &a, &s, &physics)
                .unwrap()
                .displacements
                .clone()
        };
        let (heavy, light) = (run(1e-3), run(1e-4));
        for (h, l) in heavy.iter().zip(&light) {
            for k in 0..3 {
                assert!(
                    (h[k] - l[k]).abs() <= 1e-6 * h[k].abs().max(1e-9),
                    "{h:?} {l:?}"
                );
            }
        }
    }

    #[test]
    fn pinned_vertices_never_move_and_their_partners_take_the_correction() {
        let (mesh, topo, a) = tangled();
        let nb = 17 * 17;
        let s = ResponseSettings::default();
        let free = Physics {
            masses: Masses::Uniform(1e-3),
            dt: 2e-3,
            thickness: 0.0,
            self_contact: crate::response::SelfContact::Simulator,
        };
        let mut masses = vec![1e-3; mesh.vertex_count()];
        masses[nb..].iter_mut().for_each(|m| *m = 0.0);
        let pinned = Physics {
            masses: Masses::PerVertex(masses),
            ..free.clone()
        };
        let r_free = Responder::default()
            .run_with(&mesh, &topo, &a, &s, &free)
            .unwrap()
            .clone();
        let r_pin = Responder::default()
            .run_with(&mesh, &topo, &a, &s, &pinned)
            .unwrap()
            .clone();
        assert!(r_pin.displacements[nb..].iter().all(|d| *d == [0.0; 3]));
        assert!(r_pin.forces[nb..].iter().all(|d| *d == [0.0; 3]));
        let sum = |r: &crate::response::Response| -> f64 {
            r.displacements[..nb]
                .iter()
                .map(|d| Vec3(d.map(f64::from)).norm())
                .sum()
        };
        assert!(
            sum(&r_pin) > sum(&r_free),
            "A moves more when B is pinned: {} vs {}",
            sum(&r_pin),
            sum(&r_free)
        );
    }

    #[test]
    fn without_masses_or_a_step_the_response_is_in_response_units() {
        let (mesh, topo, a) = tangled();
        let s = ResponseSettings::default();
        let plain = Responder::default()
            .run(&mesh, &topo, &a, &s)
            .unwrap()
            .clone();
        assert!(!plain.physical);
        assert!(plain.velocities.iter().all(|v| *v == [0.0; 3]));
        let no_dt = Physics {
            masses: Masses::Uniform(1e-3),
            dt: 0.0,
            thickness: 0.0,
            self_contact: crate::response::SelfContact::Simulator,
        };
        let r = Responder::default()
            .run_with(&mesh, &topo, &a, &s, &no_dt)
            .unwrap()
            .clone();
        assert_eq!(r.forces, plain.forces);
        assert_eq!(r.displacements, plain.displacements);
        assert!(!r.physical);
    }

    /// The closed loop: a path that does not shrink is tracked and its gain rises; when it
    /// clears, its vertices are held apart (flagged) while the sheets are closer than the gap.
    #[test]
    fn a_stalled_path_gains_and_a_cleared_one_settles() {
        let (mesh, topo, a) = tangled();
        let s = ResponseSettings::default();
        let physics = Physics {
            masses: Masses::Uniform(1e-3),
            dt: 2e-3,
            thickness: 0.0,
            self_contact: crate::response::SelfContact::Simulator,
        };
        let mut r = Responder::default();
        r.run_with(&mesh, &topo, &a, &s, &physics).unwrap();
        let first: Vec<f64> = r.path_tracks().iter().map(|t| t.gain).collect();
        assert!(r.path_tracks().iter().all(|t| !t.tracked && t.age == 1));
        let resp = r.run_with(&mesh, &topo, &a, &s, &physics).unwrap().clone();
        assert_eq!(resp.coupling.tracked_paths as usize, a.paths.len());
        assert_eq!(resp.coupling.stalled_paths as usize, a.paths.len());
        assert_eq!(resp.coupling.oldest_path_frames, 2);
        for (t, g0) in r.path_tracks().iter().zip(first) {
            assert!(t.gain > g0 && t.tracked && !t.shrinking, "{t:?}");
        }
        // The tangle clears: A's bump now lies just below B (a hundredth of a unit), no path.
        let mut clear = mesh.clone();
        let nb = 17 * 17;
        for p in &mut clear.positions[..nb] {
            if p[2] > 0.5 {
                p[2] = 0.99;
            }
        }
        let ca = crate::gia::analyze_with_topology(&clear, &topo).unwrap();
        assert!(ca.paths.is_empty(), "{:?}", ca.kind_counts());
        // The first clear frame also brakes the jump the test made (the bump moved a whole unit
        // in one step); the second sees the vertices at rest.
        r.run_with(&clear, &topo, &ca, &s, &physics).unwrap();
        let resp = r
            .run_with(&clear, &topo, &ca, &s, &physics)
            .unwrap()
            .clone();
        assert!(resp.coupling.settling_vertices > 0);
        let held: Vec<usize> = (0..clear.vertex_count())
            .filter(|&v| resp.flags[v] & crate::response::SETTLING != 0)
            .collect();
        assert_eq!(held.len() as u32, resp.coupling.settling_vertices);
        // Held apart on the side each is on now: A's bump pushed down, B's region up.
        let dz = |vs: &mut dyn Iterator<Item = &usize>| -> f64 {
            vs.map(|&v| resp.displacements[v][2] as f64).sum()
        };
        let (a_dz, b_dz) = (
            dz(&mut held.iter().filter(|&&v| v < nb)),
            dz(&mut held.iter().filter(|&&v| v >= nb)),
        );
        assert!(a_dz < 0.0 && b_dz > 0.0, "{a_dz} {b_dz}");
        assert!(r.is_settling());
    }
}
