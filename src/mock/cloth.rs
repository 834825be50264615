//! A small position-based cloth simulator: a grid sheet with distance constraints, gravity, a
//! sphere obstacle and self-collision handling that switches on after the drop, like a user's
//! simulator in which the cloth has already tangled. The daemon's corrections are applied every
//! frame.
//!
//! # Self-collision
//!
//! Vertex-triangle proximity with a thickness (`ClothSettings::thickness`, in grid spacings, so
//! a scene's collision scales with its resolution; the world value is
//! [`Cloth::thickness_world`], the one declared to the daemon): every substep, a spatial hash
//! of the predicted positions finds, for each triangle, the vertices near it (not its own);
//! inside the constraint iterations each such pair whose vertex projects into the triangle is
//! pushed apart to `thickness` along the triangle's normal, the vertex kept on the side it was
//! on at the start of the substep (a discrete "don't cross" check: a vertex that passed through
//! the triangle during the substep is put back on its side, not pushed further through). A
//! vertex that enters the triangle's prism from the side keeps the side it entered on. Standing
//! in for CCD, an unflagged vertex moves at most `motion_limit` thicknesses per substep, and the
//! hash searches as far as two such moves plus the thickness, so no crossing is missed.
//!
//! Edge-edge proximity the same way: two edges sharing no vertex whose closest points are inner
//! points of both and within that reach are pushed apart to `thickness` along the normal of the
//! two edges (their cross product), kept on the side they were on at the start of the substep.
//! Without it, two edges in grazing contact could slip through each other between vertices (two
//! creases crossing), where no vertex ever comes over a triangle.
//!
//! The daemon's mask is honoured per pair exactly as `proto/PROTOCOL.md` ("Contact per pair")
//! says: a vertex-triangle pair is dropped for the frame when any of its four vertices has
//! nonzero flags, an edge-edge pair when any of its four has, and a flagged vertex is not held to
//! the motion limit (its CCD is off).
//!
//! # The drop, then collision
//!
//! With collision on from the start the sheet would not tangle. So the cloth falls and drapes
//! with it off (`ClothSettings::collision_after` seconds of simulated time, 1.5 s by default,
//! well after the tangle has formed on both scenes), its only self-interaction the weak
//! vertex/vertex repulsion of before; then collision switches on, like a user turning CCD on
//! after a tangle. From then on the tangle is locked in as in any simulator with collision
//! handling: only the daemon's flags (and its corrections) let the cloth cross back, and once
//! it has, collision keeps it apart. `ClothSettings::self_collision = false` (`--no-collision`)
//! keeps the cloth as it was before collision existed: the repulsion for the whole run.
//!
//! # Corrections
//!
//! [`External::Velocities`] (physical units, the default): the daemon's `velocity` is added to
//! the vertex velocity at the start of the frame, exactly as sent, with no gain.
//! [`External::Forces`] (response units, `--no-physics`: no masses declared): the old path, the
//! force times `force_gain` as an acceleration (unit mass, as before), clamped to
//! `max_external_accel`, applied every substep.

use rustc_hash::FxHashMap;

/// Simulation parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct ClothSettings {
    /// Time step of one frame, seconds.
    pub dt: f32,
    /// Substeps per frame.
    pub substeps: u32,
    /// Constraint iterations per substep.
    pub iterations: u32,
    /// Gravity (z is up).
    pub gravity: [f32; 3],
    /// Mass of each vertex, kg (declared to the daemon; the constraints are mass-independent).
    pub vertex_mass: f32,
    /// Velocity kept per substep (1 = no damping).
    pub damping: f32,
    /// Proximity repulsion radius as a fraction of the grid spacing (0 disables it), while
    /// self-collision is off (before `collision_after`, or for the whole run without it).
    pub repulsion_radius: f32,
    /// Sphere obstacle: center and radius.
    pub sphere: ([f32; 3], f32),
    /// Response units only ([`External::Forces`]): largest external acceleration applied.
    pub max_external_accel: f32,
    /// Response units only ([`External::Forces`]): a vertex is accelerated by
    /// `force_gain * force` (the unit mass of before: response units know no masses).
    pub force_gain: f32,
    /// Vertex-triangle self-collision (after `collision_after`). False: `--no-collision`.
    pub self_collision: bool,
    /// Seconds of simulated time before self-collision switches on (the drop that tangles).
    pub collision_after: f32,
    /// Collision thickness, in grid spacings.
    pub thickness: f32,
    /// Largest motion of an unflagged vertex in one substep while collision is on, in
    /// thicknesses (the CCD stand-in).
    pub motion_limit: f32,
}

impl Default for ClothSettings {
    fn default() -> Self {
        ClothSettings {
            dt: 1.0 / 60.0,
            substeps: 4,
            iterations: 4,
            gravity: [0.0, 0.0, -9.81],
            vertex_mass: 0.001,
            damping: 0.995,
            repulsion_radius: 0.25,
            sphere: ([0.0, 0.0, 0.0], 0.45),
            max_external_accel: 200.0,
            force_gain: 2.0,
            self_collision: true,
            collision_after: 1.5,
            thickness: 0.2,
            motion_limit: 1.0,
        }
    }
}

/// The daemon's corrections for one frame, with the CCD flags (`flags != 0`: no collision
/// response, no motion limit).
#[derive(Clone, Copy, Debug, Default)]
pub enum External<'a> {
    /// Nothing applied.
    #[default]
    None,
    /// Response-unit forces (`units = 0`), times `force_gain` as accelerations.
    Forces {
        forces: &'a [[f32; 3]],
        flags: &'a [u32],
    },
    /// Physical velocity changes (`units = 1`), added as sent at the start of the frame.
    Velocities {
        velocities: &'a [[f32; 3]],
        flags: &'a [u32],
    },
}

impl<'a> External<'a> {
    /// What a frame applies: nothing unless `untangle`, else the velocities when the answer is
    /// in physical units, the forces when it is in response units.
    pub fn of(
        untangle: bool,
        physical: bool,
        forces: &'a [[f32; 3]],
        velocities: &'a [[f32; 3]],
        flags: &'a [u32],
    ) -> Self {
        match (untangle, physical) {
            (false, _) => External::None,
            (true, true) => External::Velocities { velocities, flags },
            (true, false) => External::Forces { forces, flags },
        }
    }

    fn flags(&self) -> Option<&'a [u32]> {
        match *self {
            External::None => None,
            External::Forces { flags, .. } | External::Velocities { flags, .. } => Some(flags),
        }
    }
}

/// A distance constraint between two vertices.
#[derive(Clone, Copy, Debug)]
struct Link {
    a: u32,
    b: u32,
    rest: f32,
}

/// A vertex-triangle pair near each other this substep, and the side of the triangle the vertex
/// is kept on (0: not yet known).
#[derive(Clone, Copy, Debug)]
struct Contact {
    v: u32,
    t: u32,
    side: f32,
}

/// An edge-edge pair (two links) near each other this substep, and the side (along the cross
/// product of the two edges, `a`'s direction first) `a` is kept on against `b` (0: not yet
/// known).
#[derive(Clone, Copy, Debug)]
struct EdgeContact {
    a: u32,
    b: u32,
    side: f32,
}

/// The cloth state.
pub struct Cloth {
    pub settings: ClothSettings,
    pub positions: Vec<[f32; 3]>,
    velocities: Vec<[f32; 3]>,
    predicted: Vec<[f32; 3]>,
    links: Vec<Link>,
    triangles: Vec<[u32; 3]>,
    /// Grid coordinates of each vertex, to skip grid neighbours in the repulsion.
    grid: Vec<[i32; 2]>,
    spacing: f32,
    /// Simulated seconds so far.
    time: f32,
    hash: FxHashMap<(i32, i32, i32), Vec<u32>>,
    contacts: Vec<Contact>,
    edge_hash: FxHashMap<(i32, i32, i32), Vec<u32>>,
    edge_contacts: Vec<EdgeContact>,
    /// Scratch: link midpoints.
    mids: Vec<[f32; 3]>,
}

fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
/// `p += c * d`, componentwise.
fn add_scaled(p: &mut [f32; 3], c: f32, d: [f32; 3]) {
    for (x, y) in p.iter_mut().zip(d) {
        *x += c * y;
    }
}
fn dot(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn len(a: [f32; 3]) -> f32 {
    dot(a, a).sqrt()
}

/// Where `p` lies against triangle `(a, b, c)`: its signed distance along the unit normal, and
/// the barycentric coordinates of its projection; `None` for a degenerate triangle.
fn project(
    p: [f32; 3],
    a: [f32; 3],
    b: [f32; 3],
    c: [f32; 3],
) -> Option<([f32; 3], f32, [f32; 3])> {
    let (e1, e2) = (sub(b, a), sub(c, a));
    let n = cross(e1, e2);
    let nl = len(n);
    if nl <= 1e-20 {
        return None;
    }
    let n = [n[0] / nl, n[1] / nl, n[2] / nl];
    let w = sub(p, a);
    let d = dot(w, n);
    // Barycentric coordinates of the projection (the areas against the normal).
    let b1 = dot(cross(w, e2), n) / nl;
    let b2 = dot(cross(e1, w), n) / nl;
    Some((n, d, [1.0 - b1 - b2, b1, b2]))
}

/// Slack on the barycentric coordinates when deciding a vertex projects into a triangle (so a
/// vertex over a shared edge is held by both triangles).
const BARY_TOLERANCE: f32 = 0.05;

fn inside(bary: [f32; 3]) -> bool {
    bary.iter()
        .all(|&x| (-BARY_TOLERANCE..=1.0 + BARY_TOLERANCE).contains(&x))
}

impl Cloth {
    /// A cloth with the given rest positions, triangles (for the links and the collision) and
    /// grid coordinates; `spacing` is the grid spacing (world units).
    pub fn new(
        settings: ClothSettings,
        positions: Vec<[f32; 3]>,
        triangles: &[[u32; 3]],
        grid: Vec<[i32; 2]>,
        spacing: f32,
    ) -> Self {
        let mut seen = rustc_hash::FxHashSet::default();
        let mut links = Vec::new();
        for t in triangles {
            for k in 0..3 {
                let (a, b) = (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]));
                if seen.insert((a, b)) {
                    let rest = len(sub(positions[a as usize], positions[b as usize]));
                    links.push(Link { a, b, rest });
                }
            }
        }
        let n = positions.len();
        Cloth {
            settings,
            velocities: vec![[0.0; 3]; n],
            predicted: positions.clone(),
            positions,
            links,
            triangles: triangles.to_vec(),
            grid,
            spacing,
            time: 0.0,
            hash: FxHashMap::default(),
            contacts: Vec::new(),
            edge_hash: FxHashMap::default(),
            edge_contacts: Vec::new(),
            mids: Vec::new(),
        }
    }

    /// The grid spacing (world units).
    pub fn spacing(&self) -> f32 {
        self.spacing
    }

    /// The collision thickness in world units (0 without self-collision): what the mock
    /// declares to the daemon.
    pub fn thickness_world(&self) -> f32 {
        if self.settings.self_collision {
            self.settings.thickness * self.spacing
        } else {
            0.0
        }
    }

    /// Simulated seconds so far.
    pub fn time(&self) -> f32 {
        self.time
    }

    /// Whether self-collision is handled in the next step.
    pub fn collision_active(&self) -> bool {
        self.settings.self_collision
            && self.settings.thickness > 0.0
            && self.time + 0.5 * self.settings.dt >= self.settings.collision_after
    }

    /// Advances one frame with response-unit forces and flags per vertex (or nothing):
    /// [`External::Forces`].
    pub fn step(&mut self, external: Option<(&[[f32; 3]], &[u32])>) {
        self.step_with(match external {
            Some((forces, flags)) => External::Forces { forces, flags },
            None => External::None,
        });
    }

    /// Advances one frame with the daemon's corrections.
    pub fn step_with(&mut self, external: External<'_>) {
        let s = self.settings.clone();
        let h = s.dt / s.substeps.max(1) as f32;
        let flags = external.flags();
        let collide = self.collision_active();
        if let External::Velocities { velocities, .. } = external {
            for (v, dv) in self.velocities.iter_mut().zip(velocities) {
                if dv.iter().all(|x| x.is_finite()) {
                    for k in 0..3 {
                        v[k] += dv[k];
                    }
                }
            }
        }
        let flagged = |i: usize| flags.is_some_and(|f| f.get(i).is_some_and(|&x| x != 0));
        let thickness = s.thickness * self.spacing;
        let limit = s.motion_limit * thickness;
        for _ in 0..s.substeps.max(1) {
            for i in 0..self.positions.len() {
                let mut a = s.gravity;
                if let External::Forces { forces, .. } = external {
                    if let Some(f) = forces.get(i) {
                        for k in 0..3 {
                            let x = s.force_gain * f[k];
                            a[k] += if x.is_finite() {
                                x.clamp(-s.max_external_accel, s.max_external_accel)
                            } else {
                                0.0
                            };
                        }
                    }
                }
                let v = &mut self.velocities[i];
                for k in 0..3 {
                    v[k] += a[k] * h;
                    self.predicted[i][k] = self.positions[i][k] + v[k] * h;
                }
                if collide && limit > 0.0 && !flagged(i) {
                    let d = sub(self.predicted[i], self.positions[i]);
                    let dl = len(d);
                    if dl > limit {
                        self.predicted[i] = self.positions[i];
                        add_scaled(&mut self.predicted[i], limit / dl, d);
                    }
                }
            }
            let reach = if collide {
                // How far a vertex and a triangle can have come towards each other this substep
                // (the largest motion of an unflagged vertex, twice), plus the thickness.
                let mut motion = 0.0f32;
                for i in 0..self.positions.len() {
                    if !flagged(i) {
                        motion = motion.max(len(sub(self.predicted[i], self.positions[i])));
                    }
                }
                let reach = thickness + 2.0 * motion;
                self.find_contacts(reach, flags);
                self.find_edge_contacts(reach, flags);
                reach
            } else {
                0.0
            };
            for _ in 0..s.iterations {
                for l in &self.links {
                    let (a, b) = (l.a as usize, l.b as usize);
                    let d = sub(self.predicted[b], self.predicted[a]);
                    let dl = len(d);
                    if dl <= 1e-12 {
                        continue;
                    }
                    let c = 0.5 * (dl - l.rest) / dl;
                    add_scaled(&mut self.predicted[a], c, d);
                    add_scaled(&mut self.predicted[b], -c, d);
                }
                self.collide_sphere();
                if collide {
                    self.resolve_contacts(thickness, reach);
                    self.resolve_edge_contacts(thickness, reach);
                }
            }
            for i in 0..self.positions.len() {
                for k in 0..3 {
                    self.velocities[i][k] =
                        (self.predicted[i][k] - self.positions[i][k]) / h * s.damping;
                }
                self.positions[i] = self.predicted[i];
            }
        }
        if !collide {
            self.repel(flags);
        }
        self.time += s.dt;
    }

    fn collide_sphere(&mut self) {
        let (c, r) = self.settings.sphere;
        let r = r * 1.02;
        for p in &mut self.predicted {
            let d = sub(*p, c);
            let dl = len(d);
            if dl < r && dl > 1e-12 {
                *p = c;
                add_scaled(p, r / dl, d);
            }
        }
    }

    /// Empties the hash (dropping the cells no vertex was in last time, so a moving cloth does
    /// not grow it without bound) and fills it with `points` in cells of `cell`.
    fn fill_hash(hash: &mut FxHashMap<(i32, i32, i32), Vec<u32>>, points: &[[f32; 3]], cell: f32) {
        hash.retain(|_, v| {
            let used = !v.is_empty();
            v.clear();
            used
        });
        for (i, p) in points.iter().enumerate() {
            hash.entry(cell_of(*p, cell)).or_default().push(i as u32);
        }
    }

    /// The vertex-triangle pairs within `reach` of each other (predicted positions), none of
    /// the four vertices flagged; each pair's side from the substep's start positions.
    fn find_contacts(&mut self, reach: f32, flags: Option<&[u32]>) {
        let flagged = |i: usize| flags.is_some_and(|f| f.get(i).is_some_and(|&x| x != 0));
        // Cells about a triangle's reach across: each triangle looks into a few.
        let cell = self.spacing + 2.0 * reach;
        Self::fill_hash(&mut self.hash, &self.predicted, cell);
        self.contacts.clear();
        for (t, tri) in self.triangles.iter().enumerate() {
            if tri.iter().any(|&v| flagged(v as usize)) {
                continue;
            }
            let [a, b, c] = tri.map(|v| self.predicted[v as usize]);
            let mut lo = [0.0f32; 3];
            let mut hi = [0.0f32; 3];
            for k in 0..3 {
                lo[k] = a[k].min(b[k]).min(c[k]) - reach;
                hi[k] = a[k].max(b[k]).max(c[k]) + reach;
            }
            let (l, u) = (cell_of(lo, cell), cell_of(hi, cell));
            for x in l.0..=u.0 {
                for y in l.1..=u.1 {
                    for z in l.2..=u.2 {
                        let Some(list) = self.hash.get(&(x, y, z)) else {
                            continue;
                        };
                        for &v in list {
                            if tri.contains(&v) || flagged(v as usize) {
                                continue;
                            }
                            let p = self.predicted[v as usize];
                            if (0..3).any(|k| p[k] < lo[k] || p[k] > hi[k]) {
                                continue;
                            }
                            let Some((_, d, bary)) = project(p, a, b, c) else {
                                continue;
                            };
                            if d.abs() > reach || !inside(bary) {
                                continue;
                            }
                            // The side at the start of the substep, when the vertex was over
                            // the triangle then (else it came in from the side: the side it is
                            // on when first held).
                            let [a0, b0, c0] = tri.map(|w| self.positions[w as usize]);
                            let side = match project(self.positions[v as usize], a0, b0, c0) {
                                Some((_, d0, bary0)) if inside(bary0) && d0 != 0.0 => d0.signum(),
                                _ => 0.0,
                            };
                            self.contacts.push(Contact {
                                v,
                                t: t as u32,
                                side,
                            });
                        }
                    }
                }
            }
        }
    }

    /// Pushes every contact's vertex to `thickness` on its side of its triangle (the triangle's
    /// vertices take their barycentric shares, equal masses).
    fn resolve_contacts(&mut self, thickness: f32, reach: f32) {
        for c in &mut self.contacts {
            let tri = self.triangles[c.t as usize];
            let [a, b, cc] = tri.map(|v| self.predicted[v as usize]);
            let p = self.predicted[c.v as usize];
            let Some((n, d, bary)) = project(p, a, b, cc) else {
                continue;
            };
            if d.abs() > reach || !inside(bary) {
                continue;
            }
            if c.side == 0.0 {
                c.side = if d >= 0.0 { 1.0 } else { -1.0 };
            }
            let gap = thickness - c.side * d;
            if gap <= 0.0 {
                continue;
            }
            let w = bary.map(|x| x.clamp(0.0, 1.0));
            let ws = w[0] + w[1] + w[2];
            let w = if ws > 0.0 {
                w.map(|x| x / ws)
            } else {
                [1.0 / 3.0; 3]
            };
            let lambda = gap / (1.0 + w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
            add_scaled(&mut self.predicted[c.v as usize], c.side * lambda, n);
            for (k, &v) in tri.iter().enumerate() {
                add_scaled(&mut self.predicted[v as usize], -c.side * lambda * w[k], n);
            }
        }
    }

    /// The edge-edge pairs (links sharing no vertex, none of the four flagged) whose closest
    /// points, inner points of both, are within `reach` (predicted positions); each pair's side
    /// from the substep's start positions.
    fn find_edge_contacts(&mut self, reach: f32, flags: Option<&[u32]>) {
        let flagged = |i: u32| flags.is_some_and(|f| f.get(i as usize).is_some_and(|&x| x != 0));
        self.edge_contacts.clear();
        self.mids.clear();
        let mut half = 0.0f32;
        for l in &self.links {
            let (p, q) = (self.predicted[l.a as usize], self.predicted[l.b as usize]);
            self.mids.push([
                0.5 * (p[0] + q[0]),
                0.5 * (p[1] + q[1]),
                0.5 * (p[2] + q[2]),
            ]);
            half = half.max(0.5 * len(sub(q, p)));
        }
        if !half.is_finite() {
            return;
        }
        let cell = self.spacing + 2.0 * reach;
        Self::fill_hash(&mut self.edge_hash, &self.mids, cell);
        // A link whose closest point to another is within `reach` has its midpoint within
        // `reach + 2 half` of that link's midpoint, per axis.
        let r = reach + 2.0 * half;
        for (i, la) in self.links.iter().enumerate() {
            if flagged(la.a) || flagged(la.b) {
                continue;
            }
            let m = self.mids[i];
            let (l, u) = (
                cell_of([m[0] - r, m[1] - r, m[2] - r], cell),
                cell_of([m[0] + r, m[1] + r, m[2] + r], cell),
            );
            for x in l.0..=u.0 {
                for y in l.1..=u.1 {
                    for z in l.2..=u.2 {
                        let Some(list) = self.edge_hash.get(&(x, y, z)) else {
                            continue;
                        };
                        for &j in list {
                            if j as usize <= i {
                                continue;
                            }
                            let lb = self.links[j as usize];
                            if lb.a == la.a || lb.a == la.b || lb.b == la.a || lb.b == la.b {
                                continue;
                            }
                            if flagged(lb.a) || flagged(lb.b) {
                                continue;
                            }
                            let p = &self.predicted;
                            let Some((_, d, _, _)) = edge_gap(
                                [p[la.a as usize], p[la.b as usize]],
                                [p[lb.a as usize], p[lb.b as usize]],
                            ) else {
                                continue;
                            };
                            if d.abs() > reach {
                                continue;
                            }
                            let p0 = &self.positions;
                            let side = match edge_gap(
                                [p0[la.a as usize], p0[la.b as usize]],
                                [p0[lb.a as usize], p0[lb.b as usize]],
                            ) {
                                Some((_, d0, _, _)) if d0 != 0.0 => d0.signum(),
                                _ => 0.0,
                            };
                            self.edge_contacts.push(EdgeContact {
                                a: i as u32,
                                b: j,
                                side,
                            });
                        }
                    }
                }
            }
        }
    }

    /// Pushes every edge-edge pair's closest points to `thickness` apart on its side (the four
    /// vertices take their shares, equal masses).
    fn resolve_edge_contacts(&mut self, thickness: f32, reach: f32) {
        for c in &mut self.edge_contacts {
            let (la, lb) = (self.links[c.a as usize], self.links[c.b as usize]);
            let p = &self.predicted;
            let Some((n, d, s, t)) = edge_gap(
                [p[la.a as usize], p[la.b as usize]],
                [p[lb.a as usize], p[lb.b as usize]],
            ) else {
                continue;
            };
            if d.abs() > reach {
                continue;
            }
            if c.side == 0.0 {
                c.side = if d >= 0.0 { 1.0 } else { -1.0 };
            }
            let gap = thickness - c.side * d;
            if gap <= 0.0 {
                continue;
            }
            let (wa, wb) = ([1.0 - s, s], [1.0 - t, t]);
            let lambda = gap / (wa[0] * wa[0] + wa[1] * wa[1] + wb[0] * wb[0] + wb[1] * wb[1]);
            let k = c.side * lambda;
            add_scaled(&mut self.predicted[la.a as usize], k * wa[0], n);
            add_scaled(&mut self.predicted[la.b as usize], k * wa[1], n);
            add_scaled(&mut self.predicted[lb.a as usize], -k * wb[0], n);
            add_scaled(&mut self.predicted[lb.b as usize], -k * wb[1], n);
        }
    }

    /// Weak vertex/vertex repulsion (positions only), skipped on flagged vertices.
    fn repel(&mut self, flags: Option<&[u32]>) {
        let r = self.settings.repulsion_radius * self.spacing;
        if r <= 0.0 {
            return;
        }
        Self::fill_hash(&mut self.hash, &self.positions, r);
        let flagged = |i: usize| flags.is_some_and(|f| f.get(i).is_some_and(|&x| x != 0));
        for i in 0..self.positions.len() {
            if flagged(i) {
                continue;
            }
            let (cx, cy, cz) = cell_of(self.positions[i], r);
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        let Some(list) = self.hash.get(&(cx + dx, cy + dy, cz + dz)) else {
                            continue;
                        };
                        for &j in list {
                            let j = j as usize;
                            if j <= i || flagged(j) {
                                continue;
                            }
                            let (gi, gj) = (self.grid[i], self.grid[j]);
                            if (gi[0] - gj[0]).abs() <= 1 && (gi[1] - gj[1]).abs() <= 1 {
                                continue;
                            }
                            let d = sub(self.positions[j], self.positions[i]);
                            let dl = len(d);
                            if dl < r && dl > 1e-12 {
                                let c = 0.5 * (r - dl) / dl;
                                add_scaled(&mut self.positions[i], -c, d);
                                add_scaled(&mut self.positions[j], c, d);
                            }
                        }
                    }
                }
            }
        }
    }
}

/// Two edges `a` and `b` against each other: the unit normal `n` of both (`a`'s direction
/// crossed with `b`'s), the signed distance `(pa - pb) . n` of their closest points and those
/// points' parameters `s` on `a` and `t` on `b`; `None` when the edges are (nearly) parallel or
/// a closest point is an end (a vertex: the vertex-triangle test's case).
fn edge_gap(a: [[f32; 3]; 2], b: [[f32; 3]; 2]) -> Option<([f32; 3], f32, f32, f32)> {
    let (da, db) = (sub(a[1], a[0]), sub(b[1], b[0]));
    let n = cross(da, db);
    let nl = len(n);
    let (la, lb) = (len(da), len(db));
    // Below about 3 degrees apart the normal is ill-defined (and a NaN is no pair).
    let apart = nl > 0.05 * la * lb;
    if !apart {
        return None;
    }
    let r = sub(a[0], b[0]);
    let (aa, bb, ab) = (dot(da, da), dot(db, db), dot(da, db));
    let (ar, br) = (dot(da, r), dot(db, r));
    let den = aa * bb - ab * ab;
    let s = (ab * br - bb * ar) / den;
    let t = (aa * br - ab * ar) / den;
    let inner = |x: f32| x > 0.0 && x < 1.0;
    if !(inner(s) && inner(t)) {
        return None;
    }
    let n = [n[0] / nl, n[1] / nl, n[2] / nl];
    let mut pa = a[0];
    add_scaled(&mut pa, s, da);
    let mut pb = b[0];
    add_scaled(&mut pb, t, db);
    Some((n, dot(sub(pa, pb), n), s, t))
}

fn cell_of(p: [f32; 3], cell: f32) -> (i32, i32, i32) {
    (
        (p[0] / cell).floor() as i32,
        (p[1] / cell).floor() as i32,
        (p[2] / cell).floor() as i32,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A flat triangle at z = 0 and, above its middle, the tip of a second one falling onto
    /// it at 3 m/s (no gravity, no sphere, collision on from the start).
    fn falling(self_collision: bool) -> Cloth {
        falling_with(self_collision, [[2.0, 2.0, 0.1], [2.5, 2.0, 0.1]])
    }

    /// [`falling`] with the falling triangle's two other corners at `far`.
    fn falling_with(self_collision: bool, far: [[f32; 3]; 2]) -> Cloth {
        let settings = ClothSettings {
            gravity: [0.0; 3],
            sphere: ([0.0, 0.0, -100.0], 0.0),
            damping: 1.0,
            self_collision,
            collision_after: 0.0,
            ..ClothSettings::default()
        };
        let positions = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            // The falling triangle: its tip over the first, its other corners well outside.
            [0.25, 0.25, 0.1],
            far[0],
            far[1],
        ];
        let grid = vec![[0, 0], [10, 0], [0, 10], [20, 20], [30, 30], [40, 40]];
        Cloth::new(settings, positions, &[[0, 1, 2], [3, 4, 5]], grid, 0.1)
    }

    /// As [`falling`], with collision, but the second triangle standing steeply on its tip, its
    /// other corners high over the first: its edges cross the first triangle's face, never its
    /// edges, so the tip's vertex-triangle pairs are the only pairs in play.
    fn falling_steeply() -> Cloth {
        falling_with(true, [[0.35, 0.2, 2.1], [0.2, 0.35, 2.1]])
    }

    /// The tip's signed distance above the first triangle's plane.
    fn height(c: &Cloth) -> f32 {
        let p = &c.positions;
        project(p[3], p[0], p[1], p[2]).unwrap().1
    }

    fn run(cloth: &mut Cloth, flags: &[u32]) {
        run_at(cloth, flags, 3.0)
    }

    fn run_at(cloth: &mut Cloth, flags: &[u32], speed: f32) {
        let push = [[0.0, 0.0, 0.0]; 3]
            .into_iter()
            .chain([[0.0, 0.0, -speed]; 3])
            .collect::<Vec<_>>();
        cloth.step_with(External::Velocities {
            velocities: &push,
            flags,
        });
        let zero = vec![[0.0; 3]; 6];
        for _ in 0..30 {
            cloth.step_with(External::Velocities {
                velocities: &zero,
                flags,
            });
        }
    }

    #[test]
    fn a_vertex_does_not_pass_through_a_triangle() {
        let mut c = falling(true);
        run(&mut c, &[0; 6]);
        assert!(
            height(&c) >= 0.9 * c.thickness_world(),
            "tip {:?} at {} over the triangle, thickness {}",
            c.positions[3],
            height(&c),
            c.thickness_world()
        );
    }

    /// 60 m/s: a substep's motion would be 12 thicknesses; the motion limit still keeps it on
    /// its side (pulled by the rest of its triangle, within the thickness).
    #[test]
    fn nor_a_fast_one() {
        let mut c = falling(true);
        run_at(&mut c, &[0; 6], 60.0);
        assert!(height(&c) > 0.0, "{}", height(&c));
    }

    #[test]
    fn without_collision_it_passes_through() {
        let mut c = falling(false);
        run(&mut c, &[0; 6]);
        assert!(height(&c) < -0.5, "{}", height(&c));
    }

    /// PROTOCOL.md, "Contact per pair": a pair with any flagged vertex is dropped, whichever of
    /// the four it is.
    #[test]
    fn a_flag_on_any_of_the_four_vertices_lets_it_pass() {
        for v in [0, 1, 2, 3] {
            let mut flags = [0u32; 6];
            flags[v] = 2;
            let mut c = falling_steeply();
            run(&mut c, &flags);
            assert!(height(&c) < -0.5, "flag on vertex {v}: {}", height(&c));
        }
    }

    #[test]
    fn a_flag_elsewhere_does_not() {
        let mut flags = [0u32; 6];
        flags[4] = 1;
        let mut c = falling(true);
        run(&mut c, &flags);
        assert!(height(&c) >= 0.9 * c.thickness_world(), "{}", height(&c));
    }

    /// Two vertical triangles crossed like an X seen from above: the lower's top edge along x,
    /// the upper's bottom edge along y just above it, falling. No vertex ever comes over the
    /// other triangle: only the edge-edge test holds them apart.
    fn crossed(self_collision: bool) -> Cloth {
        let settings = ClothSettings {
            gravity: [0.0; 3],
            sphere: ([0.0, 0.0, -100.0], 0.0),
            damping: 1.0,
            self_collision,
            collision_after: 0.0,
            ..ClothSettings::default()
        };
        let positions = vec![
            [-1.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 0.0, -1.0],
            [0.0, -1.0, 0.1],
            [0.0, 1.0, 0.1],
            [0.0, 0.0, 1.1],
        ];
        let grid = vec![[0, 0], [10, 0], [0, 10], [20, 20], [30, 30], [40, 40]];
        Cloth::new(settings, positions, &[[0, 1, 2], [3, 4, 5]], grid, 0.1)
    }

    /// How far the upper triangle's bottom edge is above the lower's top edge where they cross.
    fn edge_height(c: &Cloth) -> f32 {
        let p = &c.positions;
        // The upper edge's z where it passes x = 0 minus the lower edge's z at y = 0, which is
        // what the edges' closest points measure while they stay crossed.
        let z_up = p[3][2] + (p[4][2] - p[3][2]) * -p[3][1] / (p[4][1] - p[3][1]);
        let z_lo = p[0][2] + (p[1][2] - p[0][2]) * -p[0][0] / (p[1][0] - p[0][0]);
        z_up - z_lo
    }

    #[test]
    fn an_edge_does_not_pass_through_an_edge() {
        let mut c = crossed(true);
        run(&mut c, &[0; 6]);
        assert!(
            edge_height(&c) >= 0.9 * c.thickness_world(),
            "{} (thickness {})",
            edge_height(&c),
            c.thickness_world()
        );
        let mut c = crossed(false);
        run(&mut c, &[0; 6]);
        assert!(edge_height(&c) < -0.5, "{}", edge_height(&c));
        // A flag on any of the four edge vertices drops the pair.
        for v in [0, 1, 3, 4] {
            let mut flags = [0u32; 6];
            flags[v] = 2;
            let mut c = crossed(true);
            run(&mut c, &flags);
            assert!(edge_height(&c) < -0.5, "flag on {v}: {}", edge_height(&c));
        }
    }

    #[test]
    fn collision_waits_for_the_drop() {
        let mut c = falling(true);
        c.settings.collision_after = 0.1;
        assert!(!c.collision_active());
        for _ in 0..6 {
            c.step(None);
        }
        assert!(c.collision_active(), "{}", c.time());
    }
}
