//! The parameter-domain view: each cloth piece's uv chart, laid out left to right (pieces
//! often share the unit square), its triangles as a wireframe, inside regions shaded, the paths
//! in their kinds' colours and loop vertices as discs.

use super::{disc, fill_tri, kind_color, polyline, Fit, INSIDE_COLOR, LOOP_COLOR};
use crate::gia::{Analysis, Feature};
use crate::mesh::{Mesh, Topology};
use tiny_skia::Pixmap;

/// Draws the uv view into `panel = [x, y, w, h]`.
pub fn draw(pm: &mut Pixmap, mesh: &Mesh, analysis: &Analysis, inside: &[bool], panel: [f32; 4]) {
    let Ok(topo) = Topology::build(mesh) else {
        return;
    };
    // Per piece: its uv box, then an x offset placing it right of the previous one.
    let nc = topo.component_count.max(1);
    let mut lo = vec![[f64::INFINITY; 2]; nc];
    let mut hi = vec![[f64::NEG_INFINITY; 2]; nc];
    for t in 0..mesh.triangle_count() {
        let c = topo.tri_component[t] as usize;
        for p in mesh.triangle_uvs(t) {
            for k in 0..2 {
                lo[c][k] = lo[c][k].min(p[k]);
                hi[c][k] = hi[c][k].max(p[k]);
            }
        }
    }
    let gap = (0..nc)
        .map(|c| (hi[c][0] - lo[c][0]).max(hi[c][1] - lo[c][1]))
        .fold(0.0, f64::max)
        * 0.08;
    let mut offset = vec![[0.0; 2]; nc];
    let mut x = 0.0;
    let (mut ylo, mut yhi) = (f64::INFINITY, f64::NEG_INFINITY);
    for c in 0..nc {
        if lo[c][0] > hi[c][0] {
            continue;
        }
        offset[c] = [x - lo[c][0], 0.0];
        x += hi[c][0] - lo[c][0] + gap;
        ylo = ylo.min(lo[c][1]);
        yhi = yhi.max(hi[c][1]);
    }
    if !ylo.is_finite() {
        return;
    }
    let fit = Fit::new([0.0, ylo], [(x - gap).max(1e-12), yhi], panel, 24.0);
    let at = |c: usize, p: [f64; 2]| fit.map([p[0] + offset[c][0], p[1] + offset[c][1]]);

    // Triangles: pieces white, inside regions shaded, then the wireframe.
    for t in 0..mesh.triangle_count() {
        let c = topo.tri_component[t] as usize;
        let uv = mesh.triangle_uvs(t).map(|p| at(c, p));
        let tri = mesh.triangles[t];
        let n_in = tri.iter().filter(|&&v| inside[v as usize]).count();
        let (rgb, a) = match n_in {
            3 => (INSIDE_COLOR, 255),
            0 => ([255, 255, 255], 255),
            _ => (INSIDE_COLOR, 110),
        };
        if n_in != 0 && n_in != 3 {
            fill_tri(pm, uv, [255, 255, 255], 255);
        }
        fill_tri(pm, uv, rgb, a);
    }
    for t in 0..mesh.triangle_count() {
        let c = topo.tri_component[t] as usize;
        let uv = mesh.triangle_uvs(t).map(|p| at(c, p));
        polyline(pm, &uv, true, [175, 175, 175], 0.6);
    }
    // Paths, then loop vertices on top. Each segment is drawn in the uv chart of the triangle
    // that holds it, so a path that crosses a uv seam (a sewn edge between two panels) is drawn
    // in both panels, never as a line across the layout between them.
    for p in &analysis.paths {
        let n = p.points.len();
        let segments = if p.closed { n } else { n.saturating_sub(1) };
        for i in 0..segments {
            let (a, b) = (&p.points[i], &p.points[(i + 1) % n]);
            let t = p.segment_tris.get(i).copied().unwrap_or(a.tri);
            let Some(&c) = topo.tri_component.get(t as usize) else {
                continue;
            };
            let ends = [a, b].map(|q| at(c as usize, uv_in(mesh, t, q.tri, q.uv, q.world)));
            polyline(pm, &ends, false, kind_color(p.kind), 3.0);
        }
    }
    for p in &analysis.paths {
        for q in &p.points {
            if let (Feature::Vertex(_), Some(&c)) =
                (q.feature, topo.tri_component.get(q.tri as usize))
            {
                disc(pm, at(c as usize, q.uv), 5.0, [255, 255, 255], LOOP_COLOR);
            }
        }
    }
}

/// The uv, in triangle `t`'s chart, of a point given as `uv` in triangle `held`'s chart at world
/// position `world`: the same when `held` is `t`, else interpolated from `t`'s corner uvs at the
/// point's barycentric coordinates (its projection onto `t`'s plane).
fn uv_in(mesh: &Mesh, t: u32, held: u32, uv: [f64; 2], world: [f64; 3]) -> [f64; 2] {
    if t == held || t as usize >= mesh.triangle_count() {
        return uv;
    }
    let [a, b, c] = mesh.triangle_points(t as usize);
    let sub = |p: [f64; 3], q: [f64; 3]| [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
    let dot = |p: [f64; 3], q: [f64; 3]| p[0] * q[0] + p[1] * q[1] + p[2] * q[2];
    let (e1, e2, d) = (sub(b, a), sub(c, a), sub(world, a));
    let (m11, m12, m22) = (dot(e1, e1), dot(e1, e2), dot(e2, e2));
    let det = m11 * m22 - m12 * m12;
    if det == 0.0 || !det.is_finite() {
        return uv;
    }
    let (r1, r2) = (dot(d, e1), dot(d, e2));
    let u = (m22 * r1 - m12 * r2) / det;
    let v = (m11 * r2 - m12 * r1) / det;
    let [ua, ub, uc] = mesh.triangle_uvs(t as usize);
    let w = 1.0 - u - v;
    let out = [
        w * ua[0] + u * ub[0] + v * uc[0],
        w * ua[1] + u * ub[1] + v * uc[1],
    ];
    if out.iter().all(|x| x.is_finite()) {
        out
    } else {
        uv
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_point_on_a_uv_seam_is_placed_in_each_triangles_own_chart() {
        // Two triangles on the edge (1, 2), each in its own chart: the second's uvs are the
        // first's moved by 10 in u.
        let mesh = Mesh {
            positions: vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [1.0, 1.0, 0.0],
            ],
            uvs: vec![
                [0.0, 0.0],
                [1.0, 0.0],
                [0.0, 1.0],
                [11.0, 0.0],
                [10.0, 1.0],
                [11.0, 1.0],
            ],
            triangles: vec![[0, 1, 2], [1, 3, 2]],
            tri_uvs: vec![[0, 1, 2], [3, 5, 4]],
        };
        // The middle of the shared edge, as seen from triangle 0.
        let (world, uv) = ([0.5, 0.5, 0.0], [0.5, 0.5]);
        assert_eq!(uv_in(&mesh, 0, 0, uv, world), uv);
        let there = uv_in(&mesh, 1, 0, uv, world);
        assert!(
            (there[0] - 10.5).abs() < 1e-12 && (there[1] - 0.5).abs() < 1e-12,
            "{there:?}"
        );
    }
}
