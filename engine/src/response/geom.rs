//! Small parameter-space geometry shared by the response stages: exact point-in-triangle and
//! point-in-polygon (via `robust::orient2d`), barycentric coordinates, the 3x2 Jacobian.

use crate::vec3::Vec3;
use robust::{orient2d, Coord};

#[inline]
fn c(p: [f64; 2]) -> Coord<f64> {
    Coord { x: p[0], y: p[1] }
}

/// Exact: does `p` lie in the closed triangle `t` (either orientation)? A zero-area triangle
/// contains nothing.
pub(crate) fn tri_contains(t: &[[f64; 2]; 3], p: [f64; 2]) -> bool {
    let o = orient2d(c(t[0]), c(t[1]), c(t[2]));
    if o == 0.0 {
        return false;
    }
    let s = o.signum();
    (0..3).all(|k| orient2d(c(t[k]), c(t[(k + 1) % 3]), c(p)) * s >= 0.0)
}

/// Barycentric coordinates of `p` in `t` (not clamped); `None` for a zero-area triangle.
pub(crate) fn barycentric(t: &[[f64; 2]; 3], p: [f64; 2]) -> Option<[f64; 3]> {
    let (a, b, cc) = (t[0], t[1], t[2]);
    let det = (b[0] - a[0]) * (cc[1] - a[1]) - (cc[0] - a[0]) * (b[1] - a[1]);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let l1 = ((p[0] - a[0]) * (cc[1] - a[1]) - (cc[0] - a[0]) * (p[1] - a[1])) / det;
    let l2 = ((b[0] - a[0]) * (p[1] - a[1]) - (p[0] - a[0]) * (b[1] - a[1])) / det;
    Some([1.0 - l1 - l2, l1, l2])
}

/// The closest point to `p` on segment `ab`: its parameter in `[0, 1]` and squared distance.
pub(crate) fn closest_on_segment(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> (f64, f64) {
    let d = [b[0] - a[0], b[1] - a[1]];
    let l2 = d[0] * d[0] + d[1] * d[1];
    let t = if l2 > 0.0 {
        (((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let q = [a[0] + t * d[0] - p[0], a[1] + t * d[1] - p[1]];
    (t, q[0] * q[0] + q[1] * q[1])
}

/// Squared uv distance from `p` to triangle `t` (0 inside) and the barycentric weights of the
/// closest point of the triangle.
pub(crate) fn closest_in_tri(t: &[[f64; 2]; 3], p: [f64; 2]) -> (f64, [f64; 3]) {
    if tri_contains(t, p) {
        if let Some(b) = barycentric(t, p) {
            let b = b.map(|x| x.clamp(0.0, 1.0));
            let s = b[0] + b[1] + b[2];
            return (0.0, [b[0] / s, b[1] / s, b[2] / s]);
        }
    }
    let mut best = (f64::INFINITY, [1.0, 0.0, 0.0]);
    for k in 0..3 {
        let (s, d2) = closest_on_segment(t[k], t[(k + 1) % 3], p);
        if d2 < best.0 {
            let mut w = [0.0; 3];
            w[k] = 1.0 - s;
            w[(k + 1) % 3] = s;
            best = (d2, w);
        }
    }
    best
}

/// Exact crossing-number test: is `p` inside the closed polygon `poly` (even-odd rule)? Points
/// on the polygon count as outside.
pub(crate) fn polygon_contains(poly: impl Iterator<Item = [f64; 2]> + Clone, p: [f64; 2]) -> bool {
    let mut inside = false;
    let mut it = poly.clone();
    let Some(first) = it.next() else {
        return false;
    };
    let mut prev = first;
    for q in it.chain(std::iter::once(first)) {
        let (a, b) = (prev, q);
        prev = q;
        // Edge crosses the horizontal line through p (half-open rule on y)?
        if (a[1] > p[1]) != (b[1] > p[1]) {
            // Crossing is to the right of p iff orient(a, b, p) has the sign of (b.y - a.y).
            let o = orient2d(c(a), c(b), c(p));
            if o == 0.0 {
                return false;
            }
            if (o > 0.0) == (b[1] > a[1]) {
                inside = !inside;
            }
        }
    }
    inside
}

/// `J = [dx/du dx/dv]`, the 3x2 Jacobian of a triangle's map from uv to world, as two columns.
/// `None` for a triangle of zero uv area.
pub(crate) fn jacobian(x: &[[f64; 3]; 3], uv: &[[f64; 2]; 3]) -> Option<[[f64; 3]; 2]> {
    let du1 = [uv[1][0] - uv[0][0], uv[1][1] - uv[0][1]];
    let du2 = [uv[2][0] - uv[0][0], uv[2][1] - uv[0][1]];
    let det = du1[0] * du2[1] - du2[0] * du1[1];
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let e1 = (Vec3(x[1]) - Vec3(x[0])).0;
    let e2 = (Vec3(x[2]) - Vec3(x[0])).0;
    // [e1 e2] = J [du1 du2]  =>  J = [e1 e2] [du1 du2]^-1.
    let inv = [[du2[1] / det, -du2[0] / det], [-du1[1] / det, du1[0] / det]];
    let mut ju = [0.0; 3];
    let mut jv = [0.0; 3];
    for k in 0..3 {
        ju[k] = e1[k] * inv[0][0] + e2[k] * inv[1][0];
        jv[k] = e1[k] * inv[0][1] + e2[k] * inv[1][1];
    }
    Some([ju, jv])
}

/// `sum_k w_k p_k`.
#[inline]
pub(crate) fn blend3(p: &[[f64; 3]; 3], w: [f64; 3]) -> [f64; 3] {
    let mut o = [0.0; 3];
    for k in 0..3 {
        for (i, oi) in o.iter_mut().enumerate() {
            *oi += w[k] * p[k][i];
        }
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn containment_is_exact_on_edges() {
        let t = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
        assert!(tri_contains(&t, [0.5, 0.5]));
        assert!(tri_contains(&t, [0.0, 0.0]));
        assert!(!tri_contains(&t, [0.5000000000000001, 0.5]));
        let flipped = [t[0], t[2], t[1]];
        assert!(tri_contains(&flipped, [0.25, 0.25]));
        let sq = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        assert!(polygon_contains(sq.iter().copied(), [0.5, 0.5]));
        assert!(!polygon_contains(sq.iter().copied(), [1.5, 0.5]));
        assert!(!polygon_contains(sq.iter().copied(), [-0.5, 0.5]));
    }

    #[test]
    fn jacobian_maps_uv_edges_to_world_edges() {
        let x = [[0.0, 0.0, 0.0], [2.0, 0.0, 1.0], [0.0, 3.0, 0.0]];
        let uv = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
        let j = jacobian(&x, &uv).unwrap();
        assert_eq!(j[0], [2.0, 0.0, 1.0]);
        assert_eq!(j[1], [0.0, 3.0, 0.0]);
        let (d2, w) = closest_in_tri(&uv, [1.0, 1.0]);
        assert!((d2 - 0.5).abs() < 1e-12);
        assert!((w[1] - 0.5).abs() < 1e-12 && (w[2] - 0.5).abs() < 1e-12);
    }
}
