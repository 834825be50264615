//! Penalty forces, the paper's eq. 4: `F_i = min(k |p_i - x_i|, F_max) (p_i - x_i) / |p_i - x_i|`
//! on each inside point `x_i` toward its target `p_i`, and `-F_i` on the partner side at the
//! target (spread to the target triangle's corners by their barycentric weights), so the forces
//! of the mesh sum to zero and linear momentum is conserved. `p_i` is moved
//! [`ResponseSettings::overshoot`] mean edge lengths past the partner surface first
//! ([`aim_past`]), so that the force does not vanish where the sheets touch.
//!
//! An inside region with no vertex (a small loop inside a few triangles) gets sample points
//! instead: per triangle holding one of the path's segments, a deterministic pseudo-random
//! point of the triangle that lies inside the path (exact point-in-polygon in uv); its force is
//! spread to the triangle's corners by barycentric weights. For direct separation, the sample
//! point's displacement is spread to the corners as the least-norm corner displacements that
//! move the point that far.

use super::correct::{Corners, Pull};
use super::targets::Mapping;
use super::{geom, sampling::SplitMix64, Location, ResponseSettings, Target, Touched, UvLocator};
use crate::gia::Path;
use crate::mesh::Mesh;
use crate::vec3::Vec3;

/// Eq. 4: the force on a point at `x` toward its target `p` (zero when they coincide).
pub fn penalty_force(x: [f64; 3], p: [f64; 3], stiffness: f64, max_force: f64) -> [f64; 3] {
    let d = (Vec3(p) - Vec3(x)).0;
    let len = Vec3(d).norm();
    if !(len > 0.0 && len.is_finite()) {
        return [0.0; 3];
    }
    let m = (stiffness * len).min(max_force) / len;
    [d[0] * m, d[1] * m, d[2] * m]
}

/// The point the force on `x` aims at: its target `p` on the partner triangle `at`, moved
/// `overshoot` mean edge lengths of that triangle past the partner surface, along the triangle's
/// normal on the side away from `x` (so the force's fixed point is past contact, not at it).
/// `p` itself when `overshoot` is 0 or the side is undecided (`x` exactly in the triangle's
/// plane, or a degenerate triangle). With `at_least > 0` (a collision thickness, world units) the
/// aim is at least that far past the surface.
pub(crate) fn aim_past(
    mesh: &Mesh,
    at: &Location,
    x: [f64; 3],
    p: [f64; 3],
    overshoot: f64,
    at_least: f64,
) -> [f64; 3] {
    if overshoot <= 0.0 && at_least <= 0.0 {
        return p;
    }
    let [a, b, c] = mesh.triangle_points(at.tri as usize);
    let (e0, e1, e2) = (
        (Vec3(b) - Vec3(a)).0,
        (Vec3(c) - Vec3(b)).0,
        (Vec3(a) - Vec3(c)).0,
    );
    let n = [
        e0[1] * e2[2] - e0[2] * e2[1],
        e0[2] * e2[0] - e0[0] * e2[2],
        e0[0] * e2[1] - e0[1] * e2[0],
    ];
    let nl = Vec3(n).norm();
    let h = (Vec3(e0).norm() + Vec3(e1).norm() + Vec3(e2).norm()) / 3.0;
    let side = (Vec3(p) - Vec3(x)).0;
    let s = side[0] * n[0] + side[1] * n[1] + side[2] * n[2];
    if !(nl > 0.0 && nl.is_finite() && s != 0.0 && s.is_finite()) {
        return p;
    }
    let m = s.signum() * (overshoot * h).max(at_least) / nl;
    [p[0] + m * n[0], p[1] + m * n[1], p[2] + m * n[2]]
}

/// Per-vertex force sums and the list of vertices they touch (so a frame clears only those).
pub(crate) struct Accum<'a> {
    pub(crate) acc: &'a mut [[f64; 3]],
    pub(crate) touched: &'a mut Touched,
    /// Direct-separation displacement sums and counts (see [`super::displace`]).
    pub(crate) dsum: &'a mut [[f64; 3]],
    pub(crate) dcount: &'a mut [u32],
    /// The pulls of sample points, for corrections in physical units (see [`super::correct`]).
    pub(crate) pulls: &'a mut Vec<Pull>,
}

#[inline]
fn add(acc: &mut Accum, v: u32, f: [f64; 3], w: f64) {
    acc.touched.touch(v);
    if let Some(a) = acc.acc.get_mut(v as usize) {
        for k in 0..3 {
            a[k] += w * f[k];
        }
    }
}

/// Adds `f` on triangle `tri`'s corners with weights `bary`.
#[inline]
pub(crate) fn add_on_tri(acc: &mut Accum, mesh: &Mesh, tri: u32, bary: [f64; 3], f: [f64; 3]) {
    let t = mesh.triangles[tri as usize];
    for k in 0..3 {
        add(acc, t[k], f, bary[k]);
    }
}

/// Eq. 4 for each target: `F` on the inside vertex, `-F` at the target.
pub(crate) fn apply_target_forces(
    acc: &mut Accum,
    mesh: &Mesh,
    targets: &[Target],
    settings: &ResponseSettings,
) {
    for t in targets {
        let x = mesh.positions[t.vertex as usize];
        let aim = aim_past(mesh, &t.at, x, t.world, settings.overshoot, 0.0);
        let f = penalty_force(x, aim, settings.stiffness, settings.max_force);
        add(acc, t.vertex, f, 1.0);
        add_on_tri(acc, mesh, t.at.tri, t.at.bary, [-f[0], -f[1], -f[2]]);
    }
}

/// Forces of a vertex-free inside region of `path`: one sample point per triangle holding a
/// segment of the path. `tri_seen` is scratch (cleared before return).
pub(crate) fn apply_sample_forces(
    acc: &mut Accum,
    map: Mapping<'_>,
    path: &Path,
    settings: &ResponseSettings,
    tri_seen: &mut Vec<u32>,
) -> usize {
    let Mapping {
        mesh,
        topo,
        locator,
        fit,
        component,
    } = map;
    tri_seen.clear();
    tri_seen.extend(path.segment_tris.iter().copied());
    tri_seen.sort_unstable();
    tri_seen.dedup();
    let poly = path.points.iter().map(|p| p.uv);
    let mut samples = 0;
    for &t in tri_seen.iter() {
        if t as usize >= mesh.triangle_count() {
            continue;
        }
        let uv = mesh.triangle_uvs(t as usize);
        let mut rng = SplitMix64::new(settings.seed ^ ((path.id as u64) << 32) ^ t as u64);
        let np = path.points.len();
        for k in 0..settings.sample_tries {
            // First half of the tries: uniform in the triangle. Second half: a random convex
            // combination of three path points (the loop may be far smaller than the triangle).
            let s = if k < settings.sample_tries / 2 || np < 3 {
                let w = rng.barycentric();
                [
                    w[0] * uv[0][0] + w[1] * uv[1][0] + w[2] * uv[2][0],
                    w[0] * uv[0][1] + w[1] * uv[1][1] + w[2] * uv[2][1],
                ]
            } else {
                let w = rng.barycentric();
                let pick = |r: &mut SplitMix64| path.points[(r.next_u64() % np as u64) as usize].uv;
                let (a, b, c) = (pick(&mut rng), pick(&mut rng), pick(&mut rng));
                [
                    w[0] * a[0] + w[1] * b[0] + w[2] * c[0],
                    w[0] * a[1] + w[1] * b[1] + w[2] * c[1],
                ]
            };
            if !geom::tri_contains(&uv, s) || !geom::polygon_contains(poly.clone(), s) {
                continue;
            }
            let Some(w) = geom::barycentric(&uv, s) else {
                break;
            };
            let Some(at) = locator.locate(mesh, topo, fit.eval(s), component) else {
                break;
            };
            let x = geom::blend3(&mesh.triangle_points(t as usize), w);
            let p = UvLocator::world(mesh, &at);
            let aim = aim_past(mesh, &at, x, p, settings.overshoot, 0.0);
            let f = penalty_force(x, aim, settings.stiffness, settings.max_force);
            acc.pulls.push(Pull {
                a: Corners::on_triangle(mesh, t, w),
                b: Corners::of_location(mesh, &at),
                goal: (Vec3(aim) - Vec3(x)).0,
                path: path.id as u32,
                predicted: false,
            });
            add_on_tri(acc, mesh, t, w, f);
            add_on_tri(acc, mesh, at.tri, at.bary, [-f[0], -f[1], -f[2]]);
            // Direct separation of the sample point: the least-norm corner displacements
            // that move it `displacement_fraction` of the way to its target.
            let w2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
            let d = (Vec3(p) - Vec3(x))
                .0
                .map(|c| c * settings.displacement_fraction / w2);
            for (k, &v) in mesh.triangles[t as usize].iter().enumerate() {
                let v = v as usize;
                for (s, dc) in acc.dsum[v].iter_mut().zip(d) {
                    *s += w[k] * dc;
                }
                acc.dcount[v] += 1;
            }
            samples += 1;
            break;
        }
    }
    tri_seen.clear();
    samples
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq4_is_linear_then_capped() {
        let f = penalty_force([0.0; 3], [0.0, 0.0, 0.05], 100.0, 10.0);
        assert!((f[2] - 5.0).abs() < 1e-12 && f[0] == 0.0);
        let f = penalty_force([0.0; 3], [3.0, 4.0, 0.0], 100.0, 10.0);
        assert!((f[0] - 6.0).abs() < 1e-12 && (f[1] - 8.0).abs() < 1e-12);
        assert_eq!(penalty_force([1.0; 3], [1.0; 3], 100.0, 10.0), [0.0; 3]);
    }

    #[test]
    fn the_aim_is_past_the_partner_surface_on_the_far_side() {
        // Sheet B (component 1) is flat at z = 1; its grid spacing is 2 / 4, so its triangles'
        // mean edge length is (0.5 + 0.5 + 0.5 * 2^0.5) / 3.
        let mesh = crate::response::test_meshes::two_sheets(5, 0.0);
        let topo = crate::mesh::Topology::build(&mesh).unwrap();
        let at = UvLocator::build(&mesh)
            .locate(&mesh, &topo, [0.3, 0.55], 1)
            .unwrap();
        let p = UvLocator::world(&mesh, &at);
        let h = (1.0 + 0.5 * 2f64.sqrt()) / 3.0;
        for (x_z, aim_z) in [
            (0.5, 1.0 + 0.8 * h),
            (1.0 - 1e-9, 1.0 + 0.8 * h),
            (1.7, 1.0 - 0.8 * h),
        ] {
            let x = [0.1, 0.2, x_z];
            let aim = aim_past(&mesh, &at, x, p, 0.8, 0.0);
            assert!((aim[2] - aim_z).abs() < 1e-12, "{x:?}: {aim:?}");
            assert_eq!([aim[0], aim[1]], [p[0], p[1]]);
            assert_eq!(aim_past(&mesh, &at, x, p, 0.0, 0.0), p);
            // A thickness larger than the overshoot sets the distance past the surface.
            let far = aim_past(&mesh, &at, x, p, 0.8, 3.0);
            assert!(((far[2] - 1.0).abs() - 3.0).abs() < 1e-12, "{far:?}");
        }
        // Undecided side (the point in the partner's plane): the target itself.
        assert_eq!(aim_past(&mesh, &at, [0.1, 0.2, 1.0], p, 0.8, 0.0), p);
        // The root cause this fixes: as a point reaches its target, eq. 4 toward the target
        // itself vanishes; toward the aim past it, it stays `stiffness * overshoot * h`.
        let x = [p[0], p[1], 1.0 - 1e-9];
        assert!(penalty_force(x, p, 100.0, 10.0)[2] < 1e-6);
        let f = penalty_force(x, aim_past(&mesh, &at, x, p, 0.8, 0.0), 100.0, 1e9);
        assert!((f[2] - 100.0 * 0.8 * h).abs() < 1e-6, "{f:?}");
    }
}
