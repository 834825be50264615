//! [`Vec3`]: the engine's one small vector type for world-space geometry in `f64`.
//!
//! Positions are stored as `[f64; 3]` (the mesh, the analysis' segments); arithmetic on them goes
//! through `Vec3`, which converts from and to `[f64; 3]` for free. The exact predicates of
//! `gia::predicates` do not use it: they decide on the coordinates themselves.

use std::ops::{Add, AddAssign, Index, Mul, Neg, Sub, SubAssign};

/// A point or a vector in world space.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(transparent)]
pub struct Vec3(pub [f64; 3]);

impl Vec3 {
    pub const ZERO: Vec3 = Vec3([0.0; 3]);

    pub const fn new(x: f64, y: f64, z: f64) -> Vec3 {
        Vec3([x, y, z])
    }

    pub fn dot(self, o: Vec3) -> f64 {
        self.0[0] * o.0[0] + self.0[1] * o.0[1] + self.0[2] * o.0[2]
    }

    pub fn cross(self, o: Vec3) -> Vec3 {
        let [a, b] = [self.0, o.0];
        Vec3([
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ])
    }

    /// Squared length.
    pub fn norm2(self) -> f64 {
        self.dot(self)
    }

    /// Length.
    pub fn norm(self) -> f64 {
        self.norm2().sqrt()
    }

    /// Distance to `o`.
    pub fn dist(self, o: Vec3) -> f64 {
        (self - o).norm()
    }

    /// `self + (o - self) * t`.
    pub fn lerp(self, o: Vec3, t: f64) -> Vec3 {
        self + (o - self) * t
    }

    /// The direction of `self`, or `None` when its length is zero or not finite.
    pub fn unit(self) -> Option<Vec3> {
        let n = self.norm();
        (n > 0.0 && n.is_finite()).then(|| Vec3(self.0.map(|x| x / n)))
    }

    /// The unit normal of the triangle `a, b, c` (counter-clockwise seen from its front), or
    /// zero for a degenerate one.
    pub fn unit_normal(a: Vec3, b: Vec3, c: Vec3) -> Vec3 {
        (b - a).cross(c - a).unit().unwrap_or(Vec3::ZERO)
    }
}

impl From<[f64; 3]> for Vec3 {
    fn from(a: [f64; 3]) -> Vec3 {
        Vec3(a)
    }
}

impl From<Vec3> for [f64; 3] {
    fn from(v: Vec3) -> [f64; 3] {
        v.0
    }
}

impl Add for Vec3 {
    type Output = Vec3;
    fn add(self, o: Vec3) -> Vec3 {
        Vec3([self.0[0] + o.0[0], self.0[1] + o.0[1], self.0[2] + o.0[2]])
    }
}

impl Sub for Vec3 {
    type Output = Vec3;
    fn sub(self, o: Vec3) -> Vec3 {
        Vec3([self.0[0] - o.0[0], self.0[1] - o.0[1], self.0[2] - o.0[2]])
    }
}

impl Neg for Vec3 {
    type Output = Vec3;
    fn neg(self) -> Vec3 {
        Vec3([-self.0[0], -self.0[1], -self.0[2]])
    }
}

impl Mul<f64> for Vec3 {
    type Output = Vec3;
    fn mul(self, s: f64) -> Vec3 {
        Vec3([self.0[0] * s, self.0[1] * s, self.0[2] * s])
    }
}

impl AddAssign for Vec3 {
    fn add_assign(&mut self, o: Vec3) {
        *self = *self + o;
    }
}

impl SubAssign for Vec3 {
    fn sub_assign(&mut self, o: Vec3) {
        *self = *self - o;
    }
}

impl Index<usize> for Vec3 {
    type Output = f64;
    fn index(&self, i: usize) -> &f64 {
        &self.0[i]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn products_and_lengths() {
        let x = Vec3::new(1.0, 0.0, 0.0);
        let y = Vec3::new(0.0, 1.0, 0.0);
        assert_eq!(x.cross(y), Vec3::new(0.0, 0.0, 1.0));
        assert_eq!(y.cross(x), Vec3::new(0.0, 0.0, -1.0));
        assert_eq!(x.dot(y), 0.0);
        assert_eq!(Vec3::new(3.0, 4.0, 0.0).norm(), 5.0);
        assert_eq!(x.lerp(y, 0.25), Vec3::new(0.75, 0.25, 0.0));
        assert_eq!(Vec3::ZERO.unit(), None);
        assert_eq!(Vec3::new(f64::INFINITY, 0.0, 0.0).unit(), None);
        assert_eq!(
            Vec3::unit_normal(Vec3::ZERO, x, y),
            Vec3::new(0.0, 0.0, 1.0)
        );
        assert_eq!(Vec3::unit_normal(Vec3::ZERO, x, x * 2.0), Vec3::ZERO);
        let a: [f64; 3] = (x - y * 2.0).into();
        assert_eq!(a, [1.0, -2.0, 0.0]);
    }
}
