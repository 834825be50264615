//! Correspondence between a path and its partner: a thin-plate RBF fit in parameter space
//! (the paper's section 5.1).
//!
//! `f(x) = sum_i w_i phi(|x - c_i|) + a0 + a1 u + a2 v`, `phi(r) = r^2 ln r`. The centers `c_i`
//! are equidistant (in uv arc length) on the path `P`; the values are the corresponding points
//! on the partner path `P'` (the same world point seen on the other side): a center on segment
//! `i` of `P` at fraction `t` corresponds to the point at fraction `t` on the partner's segment
//! between `partner_point[i]` and `partner_point[i + 1]`. One LU factorization of the symmetric
//! system `[Phi P; P^T 0] [w; a] = [y; 0]` serves both uv components.
//!
//! Collinear centers (a straight path) make the system singular: they are jittered,
//! deterministically, and the fit is retried with growing jitter; a system that stays singular
//! is reported as [`RbfError::Singular`].

use super::{sampling::SplitMix64, ResponseSettings};
use crate::gia::Path;
use nalgebra::DMatrix;

/// Why a path's correspondence could not be fitted. Each names the path (its index in
/// `Analysis::paths`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RbfError {
    /// The path has fewer than two points: there is no curve to sample.
    #[error(
        "path {path} has {points} point(s): a correspondence needs a curve of at least two points"
    )]
    TooFewPoints { path: usize, points: usize },
    /// All the path's points coincide in uv.
    #[error("path {path} has zero length in the parameter domain: check the mesh's uvs around its triangles")]
    ZeroLength { path: usize },
    /// The analysis is inconsistent (a partner index out of range). Cannot happen with analyses
    /// made by `gia::analyze`.
    #[error("path {path}: {what} (the analysis is inconsistent)")]
    BadPartner { path: usize, what: &'static str },
    /// Even jittered, the RBF system could not be solved.
    #[error("path {path}: the RBF system with {centers} centers stays singular after jittering; raise `jitter` or `min_centers` in the response settings")]
    Singular { path: usize, centers: usize },
}

/// The RBF kernel `phi(r) = r^2 ln r`, with `phi(0) = 0`, evaluated from `r^2`.
#[inline]
fn phi_sq(r2: f64) -> f64 {
    if r2 > 0.0 {
        0.5 * r2 * r2.ln()
    } else {
        0.0
    }
}

/// A fitted correspondence `f: uv on P -> uv on P'`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RbfFit {
    /// The centers, normalized: `(c - origin) / scale`.
    centers: Vec<[f64; 2]>,
    /// One weight per center and uv component.
    weights: Vec<[f64; 2]>,
    /// The degree-one polynomial `a0 + a1 u' + a2 v'` per component (in normalized coordinates).
    poly: [[f64; 2]; 3],
    origin: [f64; 2],
    scale: f64,
}

impl RbfFit {
    /// Fits `f` with `f(centers[i]) = values[i]`; `path` only names the path in errors.
    pub fn fit(
        path: usize,
        centers: &[[f64; 2]],
        values: &[[f64; 2]],
        settings: &ResponseSettings,
    ) -> Result<RbfFit, RbfError> {
        let n = centers.len().min(values.len());
        if n < 3 {
            return Err(RbfError::TooFewPoints { path, points: n });
        }
        let centers = &centers[..n];
        let values = &values[..n];
        let mut origin = [0.0; 2];
        for c in centers {
            origin[0] += c[0] / n as f64;
            origin[1] += c[1] / n as f64;
        }
        let scale = centers
            .iter()
            .map(|c| ((c[0] - origin[0]).powi(2) + (c[1] - origin[1]).powi(2)).sqrt())
            .fold(0.0, f64::max);
        if !(scale > 0.0 && scale.is_finite()) {
            return Err(RbfError::ZeroLength { path });
        }
        let mut norm: Vec<[f64; 2]> = centers
            .iter()
            .map(|c| [(c[0] - origin[0]) / scale, (c[1] - origin[1]) / scale])
            .collect();
        let mut rng = SplitMix64::new(settings.seed ^ (path as u64).wrapping_mul(0x9e37_79b9));
        let mut amplitude = settings.jitter.max(1e-9);
        for attempt in 0..=settings.jitter_attempts {
            if attempt > 0 || is_collinear(&norm, settings.collinear_ratio) {
                // Jitter relative to the original centers, each attempt twice as strong.
                for (m, c) in norm.iter_mut().zip(centers) {
                    m[0] = (c[0] - origin[0]) / scale + amplitude * rng.symmetric();
                    m[1] = (c[1] - origin[1]) / scale + amplitude * rng.symmetric();
                }
                amplitude *= 2.0;
                if is_collinear(&norm, settings.collinear_ratio) {
                    continue;
                }
            }
            if let Some((weights, poly)) = solve(&norm, values) {
                return Ok(RbfFit {
                    centers: norm,
                    weights,
                    poly,
                    origin,
                    scale,
                });
            }
        }
        Err(RbfError::Singular { path, centers: n })
    }

    /// Evaluates `f(uv)`.
    pub fn eval(&self, uv: [f64; 2]) -> [f64; 2] {
        let x = [
            (uv[0] - self.origin[0]) / self.scale,
            (uv[1] - self.origin[1]) / self.scale,
        ];
        let p = &self.poly;
        let mut out = [
            p[0][0] + p[1][0] * x[0] + p[2][0] * x[1],
            p[0][1] + p[1][1] * x[0] + p[2][1] * x[1],
        ];
        for (c, w) in self.centers.iter().zip(&self.weights) {
            let p = phi_sq((x[0] - c[0]).powi(2) + (x[1] - c[1]).powi(2));
            out[0] += w[0] * p;
            out[1] += w[1] * p;
        }
        out
    }

    /// The centers actually used (after any jitter), in uv.
    pub fn centers(&self) -> impl Iterator<Item = [f64; 2]> + '_ {
        self.centers.iter().map(|c| {
            [
                c[0] * self.scale + self.origin[0],
                c[1] * self.scale + self.origin[1],
            ]
        })
    }
}

/// Whether the spread of the (normalized) centers is too thin to fix a plane: the smaller
/// eigenvalue of their covariance below `ratio^2` times the larger.
fn is_collinear(c: &[[f64; 2]], ratio: f64) -> bool {
    let n = c.len() as f64;
    let (mut mx, mut my) = (0.0, 0.0);
    for p in c {
        mx += p[0] / n;
        my += p[1] / n;
    }
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for p in c {
        let (dx, dy) = (p[0] - mx, p[1] - my);
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
    }
    let tr = sxx + syy;
    let det = sxx * syy - sxy * sxy;
    let disc = (0.25 * tr * tr - det).max(0.0).sqrt();
    let (hi, lo) = (0.5 * tr + disc, 0.5 * tr - disc);
    lo.is_nan() || lo <= ratio * ratio * hi
}

type Solution = (Vec<[f64; 2]>, [[f64; 2]; 3]);

/// Solves the TPS system once (one LU, two right-hand sides). `None` when singular or not finite.
fn solve(c: &[[f64; 2]], y: &[[f64; 2]]) -> Option<Solution> {
    let n = c.len();
    let m = n + 3;
    let mut a = DMatrix::<f64>::zeros(m, m);
    for i in 0..n {
        for j in 0..i {
            let p = phi_sq((c[i][0] - c[j][0]).powi(2) + (c[i][1] - c[j][1]).powi(2));
            a[(i, j)] = p;
            a[(j, i)] = p;
        }
        let row = [1.0, c[i][0], c[i][1]];
        for (k, &r) in row.iter().enumerate() {
            a[(i, n + k)] = r;
            a[(n + k, i)] = r;
        }
    }
    let mut b = DMatrix::<f64>::zeros(m, 2);
    for i in 0..n {
        b[(i, 0)] = y[i][0];
        b[(i, 1)] = y[i][1];
    }
    let lu = a.lu();
    if !lu.solve_mut(&mut b) {
        return None;
    }
    if b.iter().any(|x| !x.is_finite()) {
        return None;
    }
    let weights = (0..n).map(|i| [b[(i, 0)], b[(i, 1)]]).collect();
    let poly = [
        [b[(n, 0)], b[(n, 1)]],
        [b[(n + 1, 0)], b[(n + 1, 1)]],
        [b[(n + 2, 0)], b[(n + 2, 1)]],
    ];
    Some((weights, poly))
}

/// Samples `count` centers at equal uv arc length on `path` and the corresponding points on
/// `partner` (the path `paths[path.partner]`), appending to `centers` and `values`.
pub(crate) fn sample_centers(
    path: &Path,
    partner: &Path,
    count: usize,
    centers: &mut Vec<[f64; 2]>,
    values: &mut Vec<[f64; 2]>,
) -> Result<(), RbfError> {
    centers.clear();
    values.clear();
    let np = path.points.len();
    if np < 2 {
        return Err(RbfError::TooFewPoints {
            path: path.id,
            points: np,
        });
    }
    if path.partner_point.len() != np {
        return Err(RbfError::BadPartner {
            path: path.id,
            what: "partner_point has a different length than points",
        });
    }
    if path
        .partner_point
        .iter()
        .any(|&q| q as usize >= partner.points.len())
    {
        return Err(RbfError::BadPartner {
            path: path.id,
            what: "partner_point indexes past the partner's points",
        });
    }
    let nseg = if path.closed { np } else { np - 1 };
    let seg_len = |i: usize| {
        let a = path.points[i].uv;
        let b = path.points[(i + 1) % np].uv;
        ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt()
    };
    let total: f64 = (0..nseg).map(seg_len).sum();
    if !(total > 0.0 && total.is_finite()) {
        return Err(RbfError::ZeroLength { path: path.id });
    }
    let count = count.max(3);
    let step = if path.closed {
        total / count as f64
    } else {
        total / (count - 1) as f64
    };
    let lerp =
        |a: [f64; 2], b: [f64; 2], t: f64| [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t];
    let mut seg = 0;
    let mut seg_start = 0.0;
    let mut len = seg_len(0);
    for j in 0..count {
        let s = (j as f64 * step).min(total);
        while seg + 1 < nseg && seg_start + len < s {
            seg_start += len;
            seg += 1;
            len = seg_len(seg);
        }
        let t = if len > 0.0 {
            ((s - seg_start) / len).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let (i0, i1) = (seg, (seg + 1) % np);
        centers.push(lerp(path.points[i0].uv, path.points[i1].uv, t));
        let (q0, q1) = (
            path.partner_point[i0] as usize,
            path.partner_point[i1] as usize,
        );
        values.push(lerp(partner.points[q0].uv, partner.points[q1].uv, t));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ring(n: usize, r: f64, c: [f64; 2]) -> Vec<[f64; 2]> {
        (0..n)
            .map(|i| {
                let a = i as f64 * std::f64::consts::TAU / n as f64;
                [c[0] + r * a.cos(), c[1] + r * a.sin()]
            })
            .collect()
    }

    #[test]
    fn reproduces_values_at_centers() {
        let s = ResponseSettings::default();
        let c = ring(12, 0.2, [0.5, 0.5]);
        // A non-affine correspondence: a wobbly ring somewhere else.
        let y: Vec<[f64; 2]> = c
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let w = 0.03 * (3.0 * i as f64).sin();
                [2.0 + p[1] + w, -1.0 + p[0] * p[0] - w]
            })
            .collect();
        let f = RbfFit::fit(0, &c, &y, &s).unwrap();
        for (ci, yi) in f.centers().zip(&y) {
            let v = f.eval(ci);
            assert!(
                (v[0] - yi[0]).abs() < 1e-9 && (v[1] - yi[1]).abs() < 1e-9,
                "{v:?} vs {yi:?}"
            );
        }
    }

    #[test]
    fn exact_for_affine_maps() {
        let s = ResponseSettings::default();
        let c = ring(9, 0.1, [0.3, 0.7]);
        let aff = |p: [f64; 2]| [1.5 * p[0] - 0.4 * p[1] + 0.2, 0.3 * p[0] + 0.8 * p[1] - 1.0];
        let y: Vec<_> = c.iter().map(|&p| aff(p)).collect();
        let f = RbfFit::fit(0, &c, &y, &s).unwrap();
        for q in [[0.0, 0.0], [0.3, 0.7], [1.0, -2.0], [0.35, 0.72]] {
            let (v, w) = (f.eval(q), aff(q));
            assert!(
                (v[0] - w[0]).abs() < 1e-9 && (v[1] - w[1]).abs() < 1e-9,
                "{v:?} vs {w:?}"
            );
        }
    }

    #[test]
    fn collinear_centers_are_jittered_not_singular() {
        let s = ResponseSettings::default();
        let c: Vec<[f64; 2]> = (0..6).map(|i| [0.1 * i as f64, 0.25]).collect();
        let y: Vec<[f64; 2]> = c.iter().map(|p| [p[0], 0.5]).collect();
        let f = RbfFit::fit(3, &c, &y, &s).unwrap();
        // The jittered centers are off the line but close to it.
        assert!(f.centers().any(|p| p[1] != 0.25));
        for (ci, yi) in f.centers().zip(&y) {
            let v = f.eval(ci);
            assert!((v[0] - yi[0]).abs() < 1e-6 && (v[1] - yi[1]).abs() < 1e-6);
        }
        // Same input, same fit: the jitter is deterministic.
        assert_eq!(f, RbfFit::fit(3, &c, &y, &s).unwrap());
    }

    #[test]
    fn degenerate_inputs_are_errors() {
        let s = ResponseSettings::default();
        let c = vec![[0.5, 0.5]; 5];
        assert_eq!(
            RbfFit::fit(7, &c, &c, &s),
            Err(RbfError::ZeroLength { path: 7 })
        );
        assert!(matches!(
            RbfFit::fit(1, &c[..2], &c[..2], &s),
            Err(RbfError::TooFewPoints { path: 1, .. })
        ));
        // Jitter switched off: collinear centers stay singular, and the error says so.
        let s0 = ResponseSettings {
            jitter: 0.0,
            jitter_attempts: 0,
            ..s
        };
        let line: Vec<[f64; 2]> = (0..5).map(|i| [i as f64, 2.0 * i as f64]).collect();
        assert_eq!(
            RbfFit::fit(2, &line, &line, &s0),
            Err(RbfError::Singular {
                path: 2,
                centers: 5
            })
        );
    }
}
