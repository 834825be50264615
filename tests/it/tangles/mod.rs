//! Shared by the integration tests: a seeded generator and random tangled meshes.
#![allow(dead_code)]

use untangle::mesh::{validate, Mesh};
use untangle::scenes;

/// SplitMix64: a small deterministic generator, so failures reproduce from the seed.
pub struct Rng(pub u64);

impl Rng {
    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in [-1, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// Snaps a coordinate to the dyadic grid of step 2^-20 (exact: |x| < 2^10).
pub fn snap(x: f64) -> f64 {
    (x * (1u64 << 20) as f64).round() / (1u64 << 20) as f64
}

/// A random tangled mesh: a small folded scene with every vertex moved at random by up to
/// `amp` in each coordinate (snapped to the dyadic grid), regenerated until it is valid.
pub fn random_mesh(seed: u64) -> Mesh {
    let mut rng = Rng(seed);
    let bases = [
        ("folded_flap_through", 16),
        ("flap_edge_dip", 16),
        ("crease_eight", 8),
        ("fold_through_itself", 10),
        ("slotted_cards", 5),
        ("crease_bli", 10),
    ];
    let (name, size) = bases[rng.below(bases.len())];
    let base = scenes::build(name, Some(size)).unwrap();
    let amp = [0.02, 0.05, 0.1][rng.below(3)];
    loop {
        let mut m = base.clone();
        for p in &mut m.positions {
            for x in p.iter_mut() {
                *x = snap(*x + amp * rng.unit());
            }
        }
        if validate(&m).is_ok() {
            return m;
        }
    }
}
