//! The unit tests' pseudo-random numbers: a seeded xorshift64, so every run draws the same.

/// Marsaglia's xorshift64 (shifts 13, 7, 17) from a nonzero seed.
pub(crate) struct XorShift(pub u64);

impl XorShift {
    /// The next state, which is also the number drawn.
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
}
