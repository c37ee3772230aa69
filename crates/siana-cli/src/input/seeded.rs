//! A seeded generator for the input modules' tests: the same seed gives
//! the same numbers on every run and machine (deterministic tests).

/// Knuth's MMIX linear congruential generator, read through the high bits
/// of its state (the low bits of an LCG have short periods).
pub(crate) struct Seeded {
    state: u64,
}

impl Seeded {
    pub(crate) fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// The next 31 bits: bits 33–63 of the advanced state.
    pub(crate) fn next_u31(&mut self) -> u64 {
        self.state = self
            .state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.state >> 33
    }

    /// The next number in [0, 1): [`Seeded::next_u31`] over 2³¹.
    pub(crate) fn unit(&mut self) -> f64 {
        self.next_u31() as f64 / (1u64 << 31) as f64
    }
}
