//! A small position-based cloth simulator: a grid sheet with distance constraints, gravity and a
//! sphere obstacle, and no self-collision, so it tangles by itself. External per-vertex forces
//! (the daemon's corrections) are applied every step.
//!
//! Its only self-interaction is a weak vertex/vertex proximity repulsion (vertices closer than a
//! fraction of the grid spacing are pushed apart). It is not a collision handler: triangles pass
//! through each other between vertices. It stands in for a simulator's CCD: on vertices the daemon
//! flags (any nonzero flags: CCD off), the repulsion is switched off for that step so the cloth can cross back.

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
    /// Mass of each vertex.
    pub vertex_mass: f32,
    /// Velocity kept per substep (1 = no damping).
    pub damping: f32,
    /// Proximity repulsion radius as a fraction of the grid spacing (0 disables it).
    pub repulsion_radius: f32,
    /// Sphere obstacle: center and radius.
    pub sphere: ([f32; 3], f32),
    /// Largest external acceleration applied, per unit of mass (clamps wild forces).
    pub max_external_accel: f32,
    /// The simulator's scale for the daemon's forces: a vertex is accelerated by
    /// `force_gain * force / vertex_mass`. The response promises forces of `stiffness` times a
    /// world distance (capped); how hard to push is the simulator's choice of units. 2 makes the
    /// default response (stiffness 100, cap 10) win against this cloth's gravity and stretch
    /// stiffness.
    pub force_gain: f32,
}

impl Default for ClothSettings {
    fn default() -> Self {
        ClothSettings {
            dt: 1.0 / 60.0,
            substeps: 4,
            iterations: 4,
            gravity: [0.0, 0.0, -9.81],
            vertex_mass: 1.0,
            damping: 0.995,
            repulsion_radius: 0.25,
            sphere: ([0.0, 0.0, 0.0], 0.45),
            max_external_accel: 200.0,
            force_gain: 2.0,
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

/// The cloth state.
pub struct Cloth {
    pub settings: ClothSettings,
    pub positions: Vec<[f32; 3]>,
    velocities: Vec<[f32; 3]>,
    predicted: Vec<[f32; 3]>,
    links: Vec<Link>,
    /// Grid coordinates of each vertex, to skip grid neighbours in the repulsion.
    grid: Vec<[i32; 2]>,
    spacing: f32,
    hash: FxHashMap<(i32, i32, i32), Vec<u32>>,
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
fn len(a: [f32; 3]) -> f32 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

impl Cloth {
    /// A cloth with the given rest positions, triangles (for the links) and grid coordinates.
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
            grid,
            spacing,
            hash: FxHashMap::default(),
        }
    }

    /// Advances one frame. `external` gives a force and flags per vertex (or nothing).
    pub fn step(&mut self, external: Option<(&[[f32; 3]], &[u32])>) {
        let s = self.settings.clone();
        let h = s.dt / s.substeps.max(1) as f32;
        let inv_m = 1.0 / s.vertex_mass;
        for _ in 0..s.substeps.max(1) {
            for i in 0..self.positions.len() {
                let mut a = s.gravity;
                if let Some((forces, _)) = external {
                    if let Some(f) = forces.get(i) {
                        for k in 0..3 {
                            let x = s.force_gain * f[k] * inv_m;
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
            }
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
            }
            for i in 0..self.positions.len() {
                for k in 0..3 {
                    self.velocities[i][k] =
                        (self.predicted[i][k] - self.positions[i][k]) / h * s.damping;
                }
                self.positions[i] = self.predicted[i];
            }
        }
        self.repel(external.map(|(_, f)| f));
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

    /// Weak vertex/vertex repulsion (positions only), skipped on flagged vertices.
    fn repel(&mut self, flags: Option<&[u32]>) {
        let r = self.settings.repulsion_radius * self.spacing;
        if r <= 0.0 {
            return;
        }
        // Drop the cells no vertex was in last frame (a falling cloth visits new cells every
        // frame: keeping every key ever used made the table, and this step, grow without bound),
        // and empty the others, keeping their buffers.
        self.hash.retain(|_, v| {
            let used = !v.is_empty();
            v.clear();
            used
        });
        let cell = |p: [f32; 3]| {
            (
                (p[0] / r).floor() as i32,
                (p[1] / r).floor() as i32,
                (p[2] / r).floor() as i32,
            )
        };
        for (i, p) in self.positions.iter().enumerate() {
            self.hash.entry(cell(*p)).or_default().push(i as u32);
        }
        let flagged = |i: usize| flags.is_some_and(|f| f.get(i).is_some_and(|&x| x != 0));
        for i in 0..self.positions.len() {
            if flagged(i) {
                continue;
            }
            let (cx, cy, cz) = cell(self.positions[i]);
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
