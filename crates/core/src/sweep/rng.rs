//! A small deterministic generator: SplitMix64, one independent stream per variant.
//!
//! A Monte Carlo variant's draws depend only on the seed and the variant's index, never on the
//! thread that draws them or on how the variants are split into chunks.

/// SplitMix64 (Steele, Lea and Flood, 2014): a 64-bit state advanced by the golden gamma and
/// finalised by a mixing function.
#[derive(Debug, Clone)]
pub struct SplitMix64 {
    state: u64,
}

/// The golden gamma `2^64 / phi`.
const GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// The SplitMix64 finaliser (a bijection of `u64` with good avalanche).
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl SplitMix64 {
    /// The generator seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// The stream of variant `index` of a run seeded with `seed`: the state is the mixed seed
    /// xor the mixed index, so two variants' streams are not shifted copies of each other.
    pub fn for_variant(seed: u64, index: u64) -> Self {
        Self::new(mix64(seed) ^ mix64(index.wrapping_add(GAMMA)))
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(GAMMA);
        mix64(self.state)
    }

    /// A uniform draw in `[0, 1)` with 53 random bits.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// A standard normal draw (Box-Muller, the cosine branch; two uniforms per draw).
    pub fn next_normal(&mut self) -> f64 {
        // 1 - u lies in (0, 1]: the logarithm is finite.
        let u1 = 1.0 - self.next_f64();
        let u2 = self.next_f64();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}
