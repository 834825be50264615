//! Flat fans: vertices around which no two triangles can cross, found exactly and cheaply.
//!
//! Most of the cloth is locally flat: the triangles around a vertex `v` project along some
//! coordinate axis to counter-clockwise sectors that wind around `v` exactly once. Then the
//! projections of two fan triangles meet only in `v`, so the closed triangles meet only in `v`
//! and, since the perturbation is infinitesimal, they do not cross either. Such a vertex is
//! *flat* and the narrow phase skips every pair that shares only it: the bulk of all candidate
//! pairs. The test uses exact `orient2d` signs and coordinate comparisons only; a vertex that fails
//! it (a tangled, folded or boundary fan, or one
//! whose triangles are not all oriented alike) is simply tested pair by pair.

use crate::mesh::{Mesh, Topology};
use rayon::prelude::*;
use robust::{orient2d, Coord};

/// Flags kept between frames: a flat vertex also gets a *radius*, how far (in every coordinate)
/// each vertex of its fan may move from where it was when the flag was found, with the fan
/// staying flat. While they stay that close, the flag is kept without a new test: every sector
/// keeps a positive orientation, so no rim edge passes over the vertex and the winding number,
/// an integer that changes continuously, stays one.
#[derive(Default)]
pub(crate) struct FlatFans {
    /// One flag a vertex: `true` when no two triangles sharing only that vertex can intersect.
    pub(crate) flat: Vec<bool>,
    /// Per vertex, the radius (0 when the flag is not kept).
    radius: Vec<f64>,
    /// Per vertex, where the two rim vertices of each of its sectors (see [`Fans`]) were when
    /// its flag was found, and where it was.
    sector_ref: Vec<Vec<[[f64; 3]; 2]>>,
    vertex_ref: Vec<[f64; 3]>,
    fans: Fans,
}

/// The fans as the mesh's topology makes them, built once per mesh generation (like the broad
/// phase's clusters; [`FlatFans::reset`] forgets them): each vertex's sectors (for each triangle
/// at the vertex, in [`Topology::vertex_tris`] order, its other two corners `(a, b)` in the
/// triangle's order), and whether the fan can be flat at all (at least three triangles, no
/// boundary edge, oriented alike).
#[derive(Default)]
struct Fans {
    /// What the fans were built for: the vertex and triangle counts.
    key: Option<(usize, usize)>,
    /// CSR offsets into `sectors`, `vertex_count + 1` long.
    start: Vec<u32>,
    sectors: Vec<[u32; 2]>,
    eligible: Vec<bool>,
}

impl Fans {
    /// Builds the fans unless they were built for this topology; returns whether it built them.
    fn build(&mut self, mesh: &Mesh, topo: &Topology) -> bool {
        let key = (mesh.vertex_count(), mesh.triangle_count());
        if self.key == Some(key) {
            return false;
        }
        let nv = mesh.vertex_count();
        // One sector per triangle at the vertex, in the topology's order (its offsets are ours).
        self.start.clone_from(&topo.vertex_tris_start);
        self.sectors.clear();
        self.sectors.par_extend(
            (0..nv as u32)
                .into_par_iter()
                .with_min_len(1024)
                .flat_map_iter(|v| {
                    topo.vertex_tris(v).iter().map(move |&t| {
                        let tri = mesh.triangles[t as usize];
                        let r = tri.iter().position(|&x| x == v).unwrap_or(0);
                        [tri[(r + 1) % 3], tri[(r + 2) % 3]]
                    })
                }),
        );
        let (start, sectors) = (&self.start, &self.sectors);
        self.eligible.clear();
        self.eligible
            .par_extend((0..nv as u32).into_par_iter().with_min_len(1024).map(|v| {
                let fan = &sectors[start[v as usize] as usize..start[v as usize + 1] as usize];
                fan.len() >= 3
                    && !topo
                        .vertex_edges(v)
                        .iter()
                        .any(|&e| topo.is_boundary_edge(e))
                    && consistently_oriented(fan)
            }));
        self.key = Some(key);
        true
    }

    /// The sectors of `v`'s fan.
    #[inline]
    fn of(&self, v: u32) -> &[[u32; 2]] {
        &self.sectors[self.start[v as usize] as usize..self.start[v as usize + 1] as usize]
    }
}

impl FlatFans {
    /// Forgets the fans (for a new mesh generation).
    pub(crate) fn reset(&mut self) {
        *self = FlatFans::default();
    }

    /// Builds the fans unless they were built for this topology, dropping the references made
    /// for the old ones (rebuilt at the next update); returns whether it built them.
    fn build_fans(&mut self, mesh: &Mesh, topo: &Topology) -> bool {
        let built = self.fans.build(mesh, topo);
        if built {
            self.sector_ref.clear();
        }
        built
    }

    /// Every vertex's flag, from scratch (no flag is kept for the next frame).
    pub(crate) fn compute(&mut self, mesh: &Mesh, topo: &Topology) {
        self.build_fans(mesh, topo);
        let nv = mesh.vertex_count();
        let fans = &self.fans;
        self.flat.clear();
        self.flat.par_extend(
            (0..nv as u32)
                .into_par_iter()
                .with_min_len(1024)
                .map(|v| flat_axes(mesh, fans, v).is_some()),
        );
        self.radius.clear();
        self.radius.resize(nv, 0.0);
    }

    /// Recomputes the flags of the vertices marked in `touched` (a triangle of their fan moved),
    /// keeping those whose fan stayed within its radius; a flag found anew gets its radius.
    pub(crate) fn update(&mut self, mesh: &Mesh, topo: &Topology, touched: &[bool]) {
        let nv = mesh.vertex_count();
        // Radii of another topology's fans are not kept.
        if self.build_fans(mesh, topo) || self.flat.len() != nv || self.radius.len() != nv {
            return self.compute(mesh, topo);
        }
        let fans = &self.fans;
        if self.sector_ref.len() != nv {
            self.sector_ref = (0..nv as u32)
                .map(|v| vec![[[0.0; 3]; 2]; fans.of(v).len()])
                .collect();
        }
        self.vertex_ref.resize(nv, [0.0; 3]);
        let pos = &mesh.positions;
        self.flat
            .par_iter_mut()
            .zip(self.radius.par_iter_mut())
            .zip(
                self.sector_ref
                    .par_iter_mut()
                    .zip(self.vertex_ref.par_iter_mut()),
            )
            .enumerate()
            .with_min_len(512)
            .filter(|(v, _)| touched[*v])
            .for_each(|(v, ((f, r), (sref, vref)))| {
                let fan = fans.of(v as u32);
                if *r > 0.0 {
                    // |p - q| computed is within u of the true one: compare with room for it.
                    let lim = *r * (1.0 - 4.0 * f64::EPSILON);
                    let near_to = |w: u32, q: &[f64; 3]| {
                        let p = pos[w as usize];
                        (p[0] - q[0]).abs() <= lim
                            && (p[1] - q[1]).abs() <= lim
                            && (p[2] - q[2]).abs() <= lim
                    };
                    let near = near_to(v as u32, vref)
                        && fan
                            .iter()
                            .zip(sref.iter())
                            .all(|(&[a, b], [qa, qb])| near_to(a, qa) && near_to(b, qb));
                    if near {
                        return;
                    }
                }
                match flat_axes(mesh, fans, v as u32) {
                    Some(axes) => {
                        *f = true;
                        *r = flat_radius(mesh, fan, v as u32, axes);
                        *vref = pos[v];
                        for (&[a, b], q) in fan.iter().zip(sref.iter_mut()) {
                            *q = [pos[a as usize], pos[b as usize]];
                        }
                    }
                    None => (*f, *r) = (false, 0.0),
                }
            });
    }
}

/// How far every vertex of the flat fan of `v` may move (in each coordinate) with every sector
/// keeping a positive orientation in the projection `axes`: for a sector with `u = a - v`,
/// `w = b - v` and orientation `D`, moving each point by at most `r` changes `D` by at most
/// `2 r S + 8 r^2` with `S = |u_x| + |u_y| + |w_x| + |w_y|`, which stays below `D` for
/// `r <= min(D / 4S, sqrt(D / 32))`. `D` and `S` are bounded with their rounding errors.
fn flat_radius(mesh: &Mesh, fan: &[[u32; 2]], v: u32, (i, j): (usize, usize)) -> f64 {
    let pos = &mesh.positions;
    let pv = pos[v as usize];
    let mut radius = f64::INFINITY;
    for &[a, b] in fan {
        let (a, b) = (pos[a as usize], pos[b as usize]);
        let (ux, uy) = (a[i] - pv[i], a[j] - pv[j]);
        let (wx, wy) = (b[i] - pv[i], b[j] - pv[j]);
        let (p, q) = (ux * wy, uy * wx);
        // Two differences, two products and a difference: within 4 u of |p| + |q|.
        let d = (p - q) - 8.0 * f64::EPSILON * (p.abs() + q.abs());
        let sum = (ux.abs() + uy.abs() + wx.abs() + wy.abs()) * (1.0 + 8.0 * f64::EPSILON);
        if d.is_nan() || d <= 1e-280 || !sum.is_finite() {
            return 0.0;
        }
        let rad = (d / (4.0 * sum)).min((d / 32.0).sqrt()) * (1.0 - 8.0 * f64::EPSILON);
        radius = radius.min(rad);
    }
    if radius.is_finite() {
        radius
    } else {
        0.0
    }
}

/// The projection axes in which `v`'s fan is flat, if it is.
fn flat_axes(mesh: &Mesh, fans: &Fans, v: u32) -> Option<(usize, usize)> {
    if !fans.eligible[v as usize] {
        return None;
    }
    let fan = fans.of(v);
    // Projection axis: the dominant component of the fan's summed normal (any axis would be
    // correct; this one is the most likely to pass).
    let pos = &mesh.positions;
    let pv = pos[v as usize];
    let mut n = [0.0f64; 3];
    for &[a, b] in fan {
        let (a, b) = (pos[a as usize], pos[b as usize]);
        let u = [a[0] - pv[0], a[1] - pv[1], a[2] - pv[2]];
        let w = [b[0] - pv[0], b[1] - pv[1], b[2] - pv[2]];
        n[0] += u[1] * w[2] - u[2] * w[1];
        n[1] += u[2] * w[0] - u[0] * w[2];
        n[2] += u[0] * w[1] - u[1] * w[0];
    }
    let k = (0..3)
        .max_by(|&i, &j| n[i].abs().total_cmp(&n[j].abs()))
        .unwrap_or(2);
    let (i, j) = if n[k] >= 0.0 {
        ((k + 1) % 3, (k + 2) % 3)
    } else {
        ((k + 2) % 3, (k + 1) % 3)
    };
    flat_in(mesh, fan, v, (i, j)).then_some((i, j))
}

/// Whether the fan's triangles are oriented alike (every edge at `v` run in opposite directions
/// by its two triangles), so that its sectors `(v, a, b)` follow each other around `v`. The
/// winding test in [`flat_in`] proves a fan flat only then: a triangle of the fan turned the
/// other way round is a counter-clockwise sector too, and it can overlap its neighbours while the
/// sectors still wind once in all.
fn consistently_oriented(fan: &[[u32; 2]]) -> bool {
    // The map from each sector's `a` to its `b` must be a permutation of the rim: the `a`s are
    // distinct, the `b`s are distinct, and every `b` is an `a`. Its cycles are chains of
    // sectors, each winding at least once, so a winding of one in all is one cycle turning once.
    fan.iter().enumerate().all(|(i, &[a, b])| {
        fan[..i].iter().all(|&[c, d]| c != a && d != b) && fan.iter().any(|&[c, _]| c == b)
    })
}

/// Whether `v`'s fan projects to counter-clockwise sectors winding once in `axes`.
fn flat_in(mesh: &Mesh, fan: &[[u32; 2]], v: u32, (i, j): (usize, usize)) -> bool {
    let pos = &mesh.positions;
    let pr = |x: u32| {
        let p = pos[x as usize];
        Coord { x: p[i], y: p[j] }
    };
    let pv = pr(v);
    let mut winding = 0;
    for &[a, b] in fan {
        let (a, b) = (pr(a), pr(b));
        if orient2d(pv, a, b) <= 0.0 {
            return false;
        }
        // A counter-clockwise sector (v, a, b) contains the ray from v along +i (half-open).
        if a.y <= pv.y && pv.y < b.y {
            winding += 1;
        }
    }
    winding == 1
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A kept flag holds wherever the fan's vertices go within its radius.
    #[test]
    fn flags_hold_for_every_placement_within_their_radius() {
        let mesh = crate::scenes::build("tangled_sheet", Some(36)).unwrap();
        let topo = Topology::build(&mesh).unwrap();
        let mut rng = crate::test_rng::XorShift(0x9e37_79b9_7f4a_7c15);
        let mut rand = move || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        let nv = mesh.vertex_count();
        let mut fans = FlatFans::default();
        fans.compute(&mesh, &topo);
        fans.update(&mesh, &topo, &vec![true; nv]);
        let kept: Vec<u32> = (0..nv as u32)
            .filter(|&v| fans.radius[v as usize] > 0.0)
            .collect();
        assert!(kept.len() > nv / 2, "{} of {nv}", kept.len());
        assert!(kept.iter().all(|&v| fans.flat[v as usize]));
        for _ in 0..20 {
            // Every vertex moves by up to the smallest radius around it (as far as every fan it
            // belongs to allows), at random.
            let mut limit = vec![f64::INFINITY; nv];
            for &v in &kept {
                for &w in fans.fans.of(v).iter().flatten().chain([&v]) {
                    limit[w as usize] = limit[w as usize].min(fans.radius[v as usize]);
                }
            }
            let mut moved = mesh.clone();
            for (w, p) in moved.positions.iter_mut().enumerate() {
                if limit[w].is_finite() {
                    for x in p.iter_mut() {
                        *x += (2.0 * rand() - 1.0) * limit[w];
                    }
                }
            }
            for &v in &kept {
                // In the projection the flag was found in (any projection proves it).
                let axes = flat_axes(&mesh, &fans.fans, v).unwrap();
                assert!(flat_in(&moved, fans.fans.of(v), v, axes), "vertex {v}");
            }
        }
    }
}
