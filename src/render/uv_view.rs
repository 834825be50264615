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
    // Paths, then loop vertices on top.
    let mut pts = Vec::new();
    for p in &analysis.paths {
        let Some(&t0) = p.segment_tris.first().or(p.points.first().map(|q| &q.tri)) else {
            continue;
        };
        let Some(&c) = topo.tri_component.get(t0 as usize) else {
            continue;
        };
        pts.clear();
        pts.extend(p.points.iter().map(|q| at(c as usize, q.uv)));
        polyline(pm, &pts, p.closed, kind_color(p.kind), 3.0);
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
