//! The world view: an orthographic projection from a fixed oblique direction (azimuth 35°,
//! elevation 30°), triangles painted back to front with Lambert shading (inside regions
//! tinted), then the intersection curves in their kinds' colours and the loop vertices.
//!
//! The up axis is read off the mesh ([`up_axis`]): cloth lying flat (most of its area facing
//! one axis) is seen from above that axis; other cloth (a garment, standing cards) stands on the
//! axis its surface faces least, so a garment exported y-up stands upright.

use super::{disc, fill_tri, kind_color, polyline, Fit, INSIDE_COLOR, LOOP_COLOR};
use crate::gia::{Analysis, Feature};
use crate::mesh::Mesh;
use tiny_skia::Pixmap;

const AZIMUTH: f64 = 35.0;
const ELEVATION: f64 = 30.0;

/// The share of the cloth's area facing one axis from which it counts as lying flat.
const FLAT_SHARE: f64 = 0.6;

/// The world axis (0, 1, 2 for x, y, z) drawn upward for `mesh`: with `s_k` the cloth's area
/// projected along axis `k` (the sum over triangles of their normal's `k` component, unsigned),
/// the axis holding at least [`FLAT_SHARE`] of the total if there is one (cloth lying flat,
/// seen from above), else the axis with the least (the one the surface faces least). Ties and an
/// empty mesh give z.
pub(crate) fn up_axis(mesh: &Mesh) -> usize {
    let mut s = [0.0f64; 3];
    for t in 0..mesh.triangle_count() {
        let [a, b, c] = mesh.triangle_points(t);
        let e1 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let e2 = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        let n = [
            e1[1] * e2[2] - e1[2] * e2[1],
            e1[2] * e2[0] - e1[0] * e2[2],
            e1[0] * e2[1] - e1[1] * e2[0],
        ];
        for k in 0..3 {
            if n[k].is_finite() {
                s[k] += n[k].abs();
            }
        }
    }
    let total = s[0] + s[1] + s[2];
    if !(total.is_finite() && total > 0.0) {
        return 2;
    }
    if let Some(k) = (0..3).rev().find(|&k| s[k] >= FLAT_SHARE * total) {
        return k;
    }
    // The least-faced axis; z wins ties, then y.
    [2, 1, 0]
        .into_iter()
        .min_by(|&i, &j| s[i].total_cmp(&s[j]))
        .unwrap_or(2)
}

/// `p` turned so that axis `up` becomes z (a rotation, so the view is not mirrored).
fn upright(p: [f64; 3], up: usize) -> [f64; 3] {
    match up {
        0 => [p[1], p[2], p[0]],
        1 => [-p[0], p[2], p[1]],
        _ => p,
    }
}

/// Screen coordinates (right, up) and depth (toward the viewer) of a world point, with axis
/// `up` drawn upward.
fn project(p: [f64; 3], up: usize) -> [f64; 3] {
    let p = upright(p, up);
    let (sa, ca) = AZIMUTH.to_radians().sin_cos();
    let (se, ce) = ELEVATION.to_radians().sin_cos();
    let x = ca * p[0] - sa * p[1];
    let y0 = sa * p[0] + ca * p[1];
    [x, -se * y0 + ce * p[2], ce * y0 + se * p[2]]
}

/// Draws the world view into `panel = [x, y, w, h]`.
pub fn draw(pm: &mut Pixmap, mesh: &Mesh, analysis: &Analysis, inside: &[bool], panel: [f32; 4]) {
    let up = up_axis(mesh);
    let proj: Vec<[f64; 3]> = mesh.positions.iter().map(|&p| project(p, up)).collect();
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for p in &proj {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    if !lo[0].is_finite() {
        return;
    }
    let fit = Fit::new(lo, hi, panel, 24.0);
    let at = |p: [f64; 3]| fit.map([p[0], p[1]]);
    // Back to front: farthest (smallest depth) first.
    let mut order: Vec<(f64, u32)> = mesh
        .triangles
        .iter()
        .enumerate()
        .map(|(t, tri)| {
            let d = tri.iter().map(|&v| proj[v as usize][2]).sum::<f64>() / 3.0;
            (d, t as u32)
        })
        .collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0));
    let light = {
        let l: [f64; 3] = [0.3, -0.5, 0.8];
        let n = (l[0] * l[0] + l[1] * l[1] + l[2] * l[2]).sqrt();
        [l[0] / n, l[1] / n, l[2] / n]
    };
    for &(_, t) in &order {
        let tri = mesh.triangles[t as usize];
        let [a, b, c] = tri.map(|v| proj[v as usize]);
        let e1 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let e2 = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        let n = [
            e1[1] * e2[2] - e1[2] * e2[1],
            e1[2] * e2[0] - e1[0] * e2[2],
            e1[0] * e2[1] - e1[1] * e2[0],
        ];
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt().max(1e-300);
        // Two-sided: cloth has no inside.
        let lambert = ((n[0] * light[0] + n[1] * light[1] + n[2] * light[2]) / len).abs();
        let shade = 0.35 + 0.65 * lambert;
        let base = if tri.iter().any(|&v| inside[v as usize]) {
            INSIDE_COLOR
        } else {
            [200, 210, 225]
        };
        let rgb = base.map(|x| (x as f64 * shade).round().clamp(0.0, 255.0) as u8);
        let pts = [a, b, c].map(at);
        fill_tri(pm, pts, rgb, 255);
        polyline(pm, &pts, true, rgb.map(|x| (x as f64 * 0.8) as u8), 0.5);
    }
    let mut pts = Vec::new();
    for p in &analysis.paths {
        pts.clear();
        pts.extend(p.points.iter().map(|q| at(project(q.world, up))));
        polyline(pm, &pts, p.closed, kind_color(p.kind), 3.0);
    }
    for p in &analysis.paths {
        for q in &p.points {
            if let Feature::Vertex(_) = q.feature {
                disc(
                    pm,
                    at(project(q.world, up)),
                    5.0,
                    [255, 255, 255],
                    LOOP_COLOR,
                );
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn garments_stand_on_y_and_flat_or_standing_cloth_on_z() {
        let g = crate::io::read_mesh(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/fixtures/garments/polo.obj"
        ))
        .unwrap();
        assert_eq!(up_axis(&g), 1, "the polo is exported y-up");
        for (name, up) in [("default", 2), ("flat_floor", 2), ("slotted_cards", 2)] {
            let m = crate::scenes::build(name, None).unwrap();
            assert_eq!(up_axis(&m), up, "{name}");
        }
        // The polo turned z-up stands on z.
        let mut z = g.clone();
        for p in &mut z.positions {
            *p = [p[0], -p[2], p[1]];
        }
        assert_eq!(up_axis(&z), 2);
        assert_eq!(up_axis(&Mesh::default()), 2);
    }
}
