//! Floating-point distances between triangles, and the triangle pairs closer than a radius.
//!
//! These distances only measure; whether anything intersects is decided by the exact analysis.

use crate::mesh::Mesh;
use crate::vec3::Vec3;

/// The closest points of two triangles that do not intersect: the distance, and each side's
/// point as barycentric weights over its triangle's corners.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Closest {
    pub distance: f64,
    pub weights_a: [f64; 3],
    pub weights_b: [f64; 3],
}

fn v(p: [f64; 3]) -> Vec3 {
    Vec3(p)
}

/// The point of triangle `abc` closest to `p`, as barycentric weights (after Ericson,
/// "Real-Time Collision Detection", 5.1.5).
pub fn point_triangle(p: [f64; 3], [a, b, c]: [[f64; 3]; 3]) -> [f64; 3] {
    let (p, a, b, c) = (v(p), v(a), v(b), v(c));
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return [1.0, 0.0, 0.0];
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return [0.0, 1.0, 0.0];
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let t = d1 / (d1 - d3);
        return [1.0 - t, t, 0.0];
    }
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return [0.0, 0.0, 1.0];
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let t = d2 / (d2 - d6);
        return [1.0 - t, 0.0, t];
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let t = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return [0.0, 1.0 - t, t];
    }
    let denom = va + vb + vc;
    if !(denom > 0.0 && denom.is_finite()) {
        // A sliver: the closest of its corners will do (the edges are tried too).
        return [1.0, 0.0, 0.0];
    }
    let (s, t) = (vb / denom, vc / denom);
    [1.0 - s - t, s, t]
}

/// The closest points of segments `p0 p1` and `q0 q1` as parameters `(s, t)` in `[0, 1]` (after
/// Ericson, 5.1.9).
pub fn segment_segment(p0: [f64; 3], p1: [f64; 3], q0: [f64; 3], q1: [f64; 3]) -> (f64, f64) {
    let (p0, p1, q0, q1) = (v(p0), v(p1), v(q0), v(q1));
    let d1 = p1 - p0;
    let d2 = q1 - q0;
    let r = p0 - q0;
    let a = d1.dot(d1);
    let e = d2.dot(d2);
    let f = d2.dot(r);
    let tiny = f64::MIN_POSITIVE;
    if a <= tiny && e <= tiny {
        return (0.0, 0.0);
    }
    if a <= tiny {
        return (0.0, (f / e).clamp(0.0, 1.0));
    }
    let c = d1.dot(r);
    if e <= tiny {
        return ((-c / a).clamp(0.0, 1.0), 0.0);
    }
    let b = d1.dot(d2);
    let denom = a * e - b * b;
    let mut s = if denom > 0.0 {
        ((b * f - c * e) / denom).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let mut t = (b * s + f) / e;
    if t < 0.0 {
        t = 0.0;
        s = (-c / a).clamp(0.0, 1.0);
    } else if t > 1.0 {
        t = 1.0;
        s = ((b - c) / a).clamp(0.0, 1.0);
    }
    (s, t)
}

fn at(w: [f64; 3], t: [[f64; 3]; 3]) -> Vec3 {
    v(t[0]) * w[0] + v(t[1]) * w[1] + v(t[2]) * w[2]
}

/// The closest points of triangles `a` and `b` (which must not intersect) that are not
/// incident: over their corners against the other triangle and their edges against the other's
/// edges, leaving out a corner that is also the other's corner and two edges that share one
/// (`ia`, `ib`: the triangles' vertex indices). `None` when nothing is left (the same
/// triangle).
///
/// For triangles sharing no vertex this is their distance. For neighbours it is the distance of
/// the IPC family's contact pairs between them: each vertex against each triangle not holding
/// it, each edge against each edge sharing no vertex with it.
pub fn triangle_pair(
    ia: [u32; 3],
    ib: [u32; 3],
    a: [[f64; 3]; 3],
    b: [[f64; 3]; 3],
) -> Option<Closest> {
    let mut best: Option<Closest> = None;
    let mut consider = |wa: [f64; 3], wb: [f64; 3]| {
        let d = at(wa, a).dist(at(wb, b));
        if best.is_none_or(|c| d < c.distance) {
            best = Some(Closest {
                distance: d,
                weights_a: wa,
                weights_b: wb,
            });
        }
    };
    for k in 0..3 {
        let mut corner = [0.0; 3];
        corner[k] = 1.0;
        if !ib.contains(&ia[k]) {
            consider(corner, point_triangle(a[k], b));
        }
        if !ia.contains(&ib[k]) {
            consider(point_triangle(b[k], a), corner);
        }
    }
    for i in 0..3 {
        let (i0, i1) = (i, (i + 1) % 3);
        for j in 0..3 {
            let (j0, j1) = (j, (j + 1) % 3);
            if [ia[i0], ia[i1]]
                .iter()
                .any(|x| *x == ib[j0] || *x == ib[j1])
            {
                continue;
            }
            let (s, t) = segment_segment(a[i0], a[i1], b[j0], b[j1]);
            let (mut wa, mut wb) = ([0.0; 3], [0.0; 3]);
            wa[i0] = 1.0 - s;
            wa[i1] = s;
            wb[j0] = 1.0 - t;
            wb[j1] = t;
            consider(wa, wb);
        }
    }
    best
}

/// The distance of triangles `a` and `b`, which must not intersect, and their closest points.
pub fn triangle_triangle(a: [[f64; 3]; 3], b: [[f64; 3]; 3]) -> Closest {
    // Distinct indices leave every pair to measure, so there is always an answer.
    triangle_pair([0, 1, 2], [3, 4, 5], a, b).unwrap_or(Closest {
        distance: f64::INFINITY,
        weights_a: [1.0, 0.0, 0.0],
        weights_b: [1.0, 0.0, 0.0],
    })
}

/// Whether triangles `a` and `b` share a corner.
pub fn share_vertex(a: [u32; 3], b: [u32; 3]) -> bool {
    a.iter().any(|x| b.contains(x))
}

/// Every pair `[s, t]` (`s < t`) of triangles whose bounding boxes come within `radius` of each
/// other (so every pair closer than `radius` is among them), sorted.
pub fn pairs_within(mesh: &Mesh, radius: f64) -> Vec<[u32; 2]> {
    let nt = mesh.triangle_count();
    if nt < 2 || !(radius >= 0.0 && radius.is_finite()) {
        return Vec::new();
    }
    let half = 0.5 * radius;
    let boxes: Vec<([f64; 3], [f64; 3])> = (0..nt)
        .map(|t| {
            let p = mesh.triangle_points(t);
            let lo = [0, 1, 2].map(|k| p[0][k].min(p[1][k]).min(p[2][k]) - half);
            let hi = [0, 1, 2].map(|k| p[0][k].max(p[1][k]).max(p[2][k]) + half);
            (lo, hi)
        })
        .collect();
    let extent: f64 = boxes
        .iter()
        .map(|(lo, hi)| (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max))
        .sum::<f64>()
        / nt as f64;
    let cell = extent.max(radius).max(f64::MIN_POSITIVE);
    let key = |x: f64| (x / cell).floor() as i64;
    let mut entries: Vec<([i64; 3], u32)> = Vec::new();
    for (t, (lo, hi)) in boxes.iter().enumerate() {
        let (l, h) = (lo.map(key), hi.map(key));
        // A box spanning very many cells (a triangle far larger than the mean) goes on a list of
        // its own, tested against every triangle.
        if (0..3).any(|k| h[k] - l[k] > 64) {
            entries.push(([i64::MIN, 0, 0], t as u32));
            continue;
        }
        for x in l[0]..=h[0] {
            for y in l[1]..=h[1] {
                for z in l[2]..=h[2] {
                    entries.push(([x, y, z], t as u32));
                }
            }
        }
    }
    entries.sort_unstable();
    let overlap = |s: usize, t: usize| {
        let (a, b) = (&boxes[s], &boxes[t]);
        (0..3).all(|k| a.0[k] <= b.1[k] && b.0[k] <= a.1[k])
    };
    let mut out: Vec<[u32; 2]> = Vec::new();
    let push = |s: u32, t: u32, out: &mut Vec<[u32; 2]>| {
        let (s, t) = (s.min(t), s.max(t));
        if s != t && overlap(s as usize, t as usize) {
            out.push([s, t]);
        }
    };
    let huge: Vec<u32> = entries
        .iter()
        .take_while(|e| e.0[0] == i64::MIN)
        .map(|e| e.1)
        .collect();
    for &h in &huge {
        for t in 0..nt as u32 {
            push(h, t, &mut out);
        }
    }
    let mut i = huge.len();
    while i < entries.len() {
        let mut j = i + 1;
        while j < entries.len() && entries[j].0 == entries[i].0 {
            j += 1;
        }
        for a in i..j {
            for b in a + 1..j {
                push(entries[a].1, entries[b].1, &mut out);
            }
        }
        i = j;
    }
    out.sort_unstable();
    out.dedup();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closest_points_of_parallel_and_crossed_triangles() {
        let a = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let b = [[0.2, 0.2, 0.5], [1.2, 0.2, 0.5], [0.2, 1.2, 0.5]];
        assert!((triangle_triangle(a, b).distance - 0.5).abs() < 1e-15);
        // Two skew edges: the x-axis segment and a segment over it along y at height 0.3.
        let c = [[0.5, -0.5, 0.3], [0.5, 0.5, 0.3], [0.5, 0.0, 2.0]];
        let cl = triangle_triangle(a, c);
        assert!((cl.distance - 0.3).abs() < 1e-12, "{cl:?}");
        // A corner over a face's inside.
        let d = [[0.25, 0.25, 0.1], [0.25, 0.25, 1.0], [0.5, 0.3, 1.0]];
        assert!((triangle_triangle(a, d).distance - 0.1).abs() < 1e-15);
    }

    #[test]
    fn pairs_within_finds_every_close_pair() {
        let mesh = crate::response::test_meshes::two_sheets(6, 0.0);
        let r = 0.3;
        let found = pairs_within(&mesh, r);
        for s in 0..mesh.triangle_count() {
            for t in s + 1..mesh.triangle_count() {
                let (ts, tt) = (mesh.triangles[s], mesh.triangles[t]);
                if share_vertex(ts, tt) {
                    continue;
                }
                let d =
                    triangle_triangle(mesh.triangle_points(s), mesh.triangle_points(t)).distance;
                if d < r {
                    assert!(
                        found.binary_search(&[s as u32, t as u32]).is_ok(),
                        "{s} {t}"
                    );
                }
            }
        }
    }
}
