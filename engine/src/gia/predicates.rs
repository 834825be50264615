//! Exact orientation predicates with symbolic perturbation (simulation of simplicity).
//!
//! Every decision of the analysis is the sign of a determinant of input coordinates, evaluated
//! exactly (Shewchuk's adaptive predicates from the `robust` crate). Where a determinant is exactly
//! zero (coplanar cloth lying on a floor, two layers modelled on the same grid whose edges meet),
//! the tie is broken by *one* consistent symbolic rule: simulation of simplicity (Edelsbrunner and
//! Mücke, 1990).
//!
//! # The rule
//! Coordinate `c` of the vertex with global index `i` is perturbed by `eps^(2^(3 i + c))` for an
//! infinitesimal `eps > 0`. The perturbed points are in general position, so every orientation is
//! nonzero, and because every predicate sees the same perturbation, all answers are those of one
//! real configuration: segments always chain into closed curves or curves that end on the boundary
//! or at a loop vertex. Consequences a user can rely on:
//! - coplanar neighbours that do not overlap in their plane never intersect (the perturbation is
//!   infinitesimal, so disjoint closed triangles stay disjoint);
//! - an edge meeting an edge exactly is pushed to one side, the same side for every test;
//! - no tolerance is involved anywhere.
//!
//! The sign of the perturbed determinant is the sign of the first nonzero coefficient of its
//! expansion in increasing powers of `eps`. By multilinearity, the coefficient of a monomial that
//! perturbs entries `(row r, coordinate c)` is the determinant with each such row replaced by the
//! unit vector `e_c`; these reduce to `orient3d`, `orient2d` of projections, coordinate comparisons
//! and finally a constant, so the expansion always terminates with a nonzero term.

use robust::{orient2d, orient3d, Coord, Coord3D};
use std::sync::OnceLock;

/// A mesh vertex as the predicates see it: its position and its global index (the index decides
/// the symbolic perturbation, so it must be the same in every test).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vertex {
    pub p: [f64; 3],
    pub id: u32,
}

/// The sign (+1 or -1) of the perturbed 4x4 determinant `| a 1 ; b 1 ; c 1 ; d 1 |`, which equals
/// `robust::orient3d(a, b, c, d)` when that is nonzero: positive when `d` lies below the plane of
/// `a, b, c` (those counter-clockwise seen from above). The four ids must be distinct.
pub fn orient3d_sos(a: Vertex, b: Vertex, c: Vertex, d: Vertex) -> i8 {
    let det = orient3d(c3(a.p), c3(b.p), c3(c.p), c3(d.p));
    if det > 0.0 {
        return 1;
    }
    if det < 0.0 {
        return -1;
    }
    orient3d_perturbed([a, b, c, d])
}

/// The sign of `(p - a) . ((b - a) x (c - a))`: +1 when `p` is on the front side of the triangle
/// `a, b, c` (the side its counter-clockwise normal points to), -1 behind. Symbolically perturbed,
/// never 0.
#[inline]
pub fn side_sos(a: Vertex, b: Vertex, c: Vertex, p: Vertex) -> i8 {
    -orient3d_sos(a, b, c, p)
}

#[inline]
fn c3(p: [f64; 3]) -> Coord3D<f64> {
    Coord3D {
        x: p[0],
        y: p[1],
        z: p[2],
    }
}

/// Monomials of the expansion as bit masks over the 12 perturbed entries (bit `3 * rank + c`,
/// `rank` the row's position when the four vertices are sorted by id), in increasing order of
/// their power of `eps`, keeping only those with a possibly nonzero coefficient (at most one
/// entry a row and a column).
fn monomials() -> &'static [u16] {
    static M: OnceLock<Vec<u16>> = OnceLock::new();
    M.get_or_init(|| {
        (1u16..1 << 12)
            .filter(|&m| {
                let (mut rows, mut cols) = (0u8, 0u8);
                for k in 0..12 {
                    if m & (1 << k) != 0 {
                        let (r, c) = (k / 3, k % 3);
                        if rows & (1 << r) != 0 || cols & (1 << c) != 0 {
                            return false;
                        }
                        rows |= 1 << r;
                        cols |= 1 << c;
                    }
                }
                true
            })
            .collect()
    })
}

#[cold]
fn orient3d_perturbed(rows: [Vertex; 4]) -> i8 {
    debug_assert!(
        (0..4).all(|i| (i + 1..4).all(|j| rows[i].id != rows[j].id)),
        "orient3d_sos called with a repeated vertex"
    );
    // rank -> row position
    let mut order = [0usize, 1, 2, 3];
    order.sort_unstable_by_key(|&r| rows[r].id);
    for &m in monomials() {
        // Replace row order[rank] by e_c for each perturbed entry; expand along those rows.
        let mut sign = 1i8;
        let mut rem_rows: [usize; 4] = [0, 1, 2, 3];
        let mut nrows = 4usize;
        let mut rem_cols: [usize; 4] = [0, 1, 2, 3];
        let mut ncols = 4usize;
        for k in 0..12 {
            if m & (1 << k) == 0 {
                continue;
            }
            let (r, c) = (order[k / 3], k % 3);
            let rp = rem_rows[..nrows].iter().position(|&x| x == r).unwrap_or(0);
            let cp = rem_cols[..ncols].iter().position(|&x| x == c).unwrap_or(0);
            if (rp + cp) % 2 == 1 {
                sign = -sign;
            }
            rem_rows.copy_within(rp + 1..nrows, rp);
            nrows -= 1;
            rem_cols.copy_within(cp + 1..ncols, cp);
            ncols -= 1;
        }
        let r = &rem_rows[..nrows];
        let cols = &rem_cols[..ncols]; // the last is always the column of ones
        let s = match nrows {
            4 => unreachable_zero(),
            3 => {
                let (i, j) = (cols[0], cols[1]);
                let pr = |v: &Vertex| Coord {
                    x: v.p[i],
                    y: v.p[j],
                };
                sgn(orient2d(pr(&rows[r[0]]), pr(&rows[r[1]]), pr(&rows[r[2]])))
            }
            2 => {
                let i = cols[0];
                sgn(rows[r[0]].p[i] - rows[r[1]].p[i])
            }
            _ => 1,
        };
        if s != 0 {
            return sign * s;
        }
    }
    // The last monomials have constant coefficients, so the loop always returns.
    1
}

#[inline]
fn unreachable_zero() -> i8 {
    // The unperturbed determinant was already found to be zero.
    0
}

#[inline]
fn sgn(x: f64) -> i8 {
    if x > 0.0 {
        1
    } else if x < 0.0 {
        -1
    } else {
        0
    }
}

/// A triangle's plane prepared for fast certified side tests of many points: the floating-point
/// evaluation of `(p - a) . n` with Shewchuk's error bound decides when it can, and the exact
/// perturbed predicate decides the rest.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PlaneFilter {
    a: [f64; 3],
    n: [f64; 3],
    m: [f64; 3],
}

/// Twice Shewchuk's `o3derrboundA`: the evaluation below has the same structure as his orient3d
/// (differences, 2x2 minors, dot product), so his bound holds; the factor 2 is a margin.
const FILTER_BOUND: f64 = 2.0 * (7.0 + 56.0 * 1.1102230246251565e-16) * 1.1102230246251565e-16;

impl PlaneFilter {
    pub(crate) fn new(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> Self {
        let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        let n = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        let m = [
            (u[1] * v[2]).abs() + (u[2] * v[1]).abs(),
            (u[2] * v[0]).abs() + (u[0] * v[2]).abs(),
            (u[0] * v[1]).abs() + (u[1] * v[0]).abs(),
        ];
        PlaneFilter { a, n, m }
    }

    /// +1 / -1 when the floating-point sign of `(p - a) . n` is certain, 0 when not.
    #[inline]
    pub(crate) fn side_fast(&self, p: [f64; 3]) -> i8 {
        let d = [p[0] - self.a[0], p[1] - self.a[1], p[2] - self.a[2]];
        let v = d[0] * self.n[0] + d[1] * self.n[1] + d[2] * self.n[2];
        let perm = d[0].abs() * self.m[0] + d[1].abs() * self.m[1] + d[2].abs() * self.m[2];
        let bound = FILTER_BOUND * perm;
        if v > bound {
            1
        } else if -v > bound {
            -1
        } else {
            0
        }
    }

    /// Floating-point `(p - a) . n`, for computing crossing points (never for decisions).
    #[inline]
    pub(crate) fn value(&self, p: [f64; 3]) -> f64 {
        (p[0] - self.a[0]) * self.n[0]
            + (p[1] - self.a[1]) * self.n[1]
            + (p[2] - self.a[2]) * self.n[2]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(id: u32, p: [f64; 3]) -> Vertex {
        Vertex { p, id }
    }

    #[test]
    fn agrees_with_orient3d_when_nondegenerate() {
        let a = v(0, [0.0, 0.0, 0.0]);
        let b = v(1, [1.0, 0.0, 0.0]);
        let c = v(2, [0.0, 1.0, 0.0]);
        assert_eq!(orient3d_sos(a, b, c, v(3, [0.2, 0.2, -1.0])), 1);
        assert_eq!(orient3d_sos(a, b, c, v(3, [0.2, 0.2, 1.0])), -1);
        assert_eq!(side_sos(a, b, c, v(3, [0.2, 0.2, 1.0])), 1);
    }

    #[test]
    fn coplanar_is_never_zero_and_antisymmetric() {
        // Four points on the floor in all 24 orders: a nonzero sign that flips with each swap.
        let pts = [
            v(7, [0.0, 0.0, 0.0]),
            v(3, [1.0, 0.0, 0.0]),
            v(9, [0.0, 1.0, 0.0]),
            v(1, [1.0, 1.0, 0.0]),
        ];
        let base = orient3d_sos(pts[0], pts[1], pts[2], pts[3]);
        assert_ne!(base, 0);
        let perms = permutations4();
        for p in perms {
            let s = orient3d_sos(pts[p[0]], pts[p[1]], pts[p[2]], pts[p[3]]);
            assert_eq!(s, base * parity(p), "permutation {p:?}");
        }
    }

    #[test]
    fn coincident_points_are_resolved() {
        let p = [0.5, 0.5, 0.5];
        let pts = [v(0, p), v(1, p), v(2, p), v(3, p)];
        let base = orient3d_sos(pts[0], pts[1], pts[2], pts[3]);
        for q in permutations4() {
            assert_eq!(
                orient3d_sos(pts[q[0]], pts[q[1]], pts[q[2]], pts[q[3]]),
                base * parity(q)
            );
        }
    }

    #[test]
    fn first_order_term_matches_a_real_perturbation() {
        // On the floor, the lowest-id vertex is perturbed first in x, then y, then z; x and y
        // leave the points coplanar, so z decides: moving the lowest vertex up by a tiny real
        // amount must give the same sign.
        let pts = [
            v(5, [0.0, 0.0, 0.0]),
            v(2, [3.0, 0.0, 0.0]),
            v(8, [0.0, 2.0, 0.0]),
            v(6, [1.0, 5.0, 0.0]),
        ];
        let s = orient3d_sos(pts[0], pts[1], pts[2], pts[3]);
        let mut q = pts;
        q[1].p[2] += 1e-9; // id 2 is the lowest
        let r = orient3d(c3(q[0].p), c3(q[1].p), c3(q[2].p), c3(q[3].p));
        assert_eq!(s, sgn(r));
    }

    #[test]
    fn filter_is_consistent_with_exact() {
        let mut rng = crate::test_rng::XorShift(12345);
        let mut rnd = || (rng.next_u64() % 2001) as f64 / 1000.0 - 1.0;
        for _ in 0..20000 {
            let a = [rnd(), rnd(), rnd()];
            let b = [rnd(), rnd(), rnd()];
            let c = [rnd(), rnd(), rnd()];
            let p = [rnd(), rnd(), 0.0];
            let f = PlaneFilter::new(a, b, c).side_fast(p);
            let e = side_sos(v(0, a), v(1, b), v(2, c), v(3, p));
            if f != 0 {
                assert_eq!(f, e);
            }
        }
    }

    fn permutations4() -> Vec<[usize; 4]> {
        let mut out = Vec::new();
        for a in 0..4 {
            for b in 0..4 {
                for c in 0..4 {
                    for d in 0..4 {
                        let p = [a, b, c, d];
                        if (0..4).all(|i| (i + 1..4).all(|j| p[i] != p[j])) {
                            out.push(p);
                        }
                    }
                }
            }
        }
        out
    }

    fn parity(p: [usize; 4]) -> i8 {
        let mut inv = 0;
        for i in 0..4 {
            for j in i + 1..4 {
                if p[i] > p[j] {
                    inv += 1;
                }
            }
        }
        if inv % 2 == 0 {
            1
        } else {
            -1
        }
    }
}
