//! Counter-based, stateless pair noise.
//!
//! θ_ij = f(seed, stream, step, min(id_i, id_j), max(id_i, id_j)): a keyed hash, so θ_ij = θ_ji
//! exactly, any thread may evaluate any pair in any order, and nothing but (seed, step) needs
//! checkpointing. The hash is the SplitMix64 finaliser (Stafford's "mix13") applied twice with
//! two independent per-step keys; the 64-bit output gives a uniform variate with 53 random bits.

/// SplitMix64 finaliser: a bijective 64-bit mixer with full avalanche.
#[inline(always)]
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

const GOLDEN: u64 = 0x9e37_79b9_7f4a_7c15;

/// How a unit-variance pair variate is drawn from the hash.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NoiseDistribution {
    /// Uniform on [-√3, √3): zero mean, unit variance, one hash per pair (Groot & Warren's choice;
    /// the default, it is cheap and gives the same second moments).
    #[default]
    Uniform,
    /// Standard normal by the Box-Muller transform of the hash's two 32-bit halves (LAMMPS's choice).
    Gaussian,
}

/// The pair-noise generator of one step of one force field.
///
/// ```
/// use dpd_core::noise::{NoiseDistribution, PairNoise};
/// let step_5 = PairNoise::new(42, 1, 5, NoiseDistribution::Uniform);
/// // Both particles of a pair draw the same number, whatever the order of the ids ...
/// assert_eq!(step_5.theta(3, 17), step_5.theta(17, 3));
/// // ... and the next step draws a new one.
/// let step_6 = PairNoise::new(42, 1, 6, NoiseDistribution::Uniform);
/// assert_ne!(step_5.theta(3, 17), step_6.theta(3, 17));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PairNoise {
    key: u64,
    key2: u64,
    distribution: NoiseDistribution,
}

impl PairNoise {
    /// The generator for `step` of stream `stream` (one stream per force field) under `seed`.
    pub fn new(seed: u64, stream: u64, step: u64, distribution: NoiseDistribution) -> Self {
        let base = mix64(seed ^ mix64(stream.wrapping_mul(GOLDEN).wrapping_add(0x6a09_e667_f3bc_c909)));
        let key = mix64(base ^ mix64(step.wrapping_add(1).wrapping_mul(GOLDEN)));
        let key2 = mix64(key.wrapping_add(GOLDEN));
        Self { key, key2, distribution }
    }

    /// The raw 64-bit hash of the unordered pair {a, b}.
    #[inline(always)]
    pub fn hash(&self, a: u32, b: u32) -> u64 {
        let (lo, hi) = if a < b { (a, b) } else { (b, a) };
        let word = ((lo as u64) << 32) | hi as u64;
        mix64(mix64(word ^ self.key).wrapping_add(self.key2))
    }

    /// A variate with zero mean and unit variance for the unordered pair {a, b}.
    #[inline(always)]
    pub fn theta(&self, a: u32, b: u32) -> f64 {
        let h = self.hash(a, b);
        match self.distribution {
            NoiseDistribution::Uniform => {
                // 53 bits -> [0, 1), then to [-√3, √3).
                let u = (h >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
                SQRT3 * (2.0 * u - 1.0)
            }
            NoiseDistribution::Gaussian => box_muller(h),
        }
    }
}

/// The standard normal variate of hash `h` by the Box-Muller transform of its two 32-bit halves.
/// Out of line: its calls (ln, cos) would make a pair loop that inlines [`PairNoise::theta`]
/// keep its values on the stack around them even where the uniform variate is drawn.
#[cold]
#[inline(never)]
fn box_muller(h: u64) -> f64 {
    let u1 = ((h >> 32) as f64 + 1.0) * (1.0 / 4_294_967_296.0); // (0, 1]
    let u2 = (h & 0xffff_ffff) as f64 * (1.0 / 4_294_967_296.0); // [0, 1)
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

const SQRT3: f64 = 1.732_050_807_568_877_2;

#[cfg(test)]
mod tests {
    use super::*;

    /// Mean, variance and lag correlations over many pairs and steps, for both distributions.
    /// With n samples the standard error of a mean or correlation is 1/√n; bounds are 5 of those.
    #[test]
    fn zero_mean_unit_variance_and_uncorrelated() {
        for dist in [NoiseDistribution::Uniform, NoiseDistribution::Gaussian] {
            let pairs = 20_000u32;
            let steps = 50u64;
            let n = (pairs as u64 * steps) as f64;
            let (mut s1, mut s2, mut s4, mut c_step, mut c_pair, mut c_swap) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
            for step in 0..steps {
                let g = PairNoise::new(42, 7, step, dist);
                let g_next = PairNoise::new(42, 7, step + 1, dist);
                for i in 0..pairs {
                    let t = g.theta(i, i + 1);
                    s1 += t;
                    s2 += t * t;
                    s4 += t * t * t * t;
                    c_step += t * g_next.theta(i, i + 1);
                    c_pair += t * g.theta(i + 1, i + 2);
                    c_swap += t * g.theta(i, i + 2);
                }
            }
            let bound = 5.0 / n.sqrt();
            assert!((s1 / n).abs() < bound, "{dist:?} mean {}", s1 / n);
            // Var of θ² is (kurtosis - 1) ≈ 0.8 (uniform) or 2 (Gaussian).
            assert!((s2 / n - 1.0).abs() < 5.0 * 2f64.sqrt() / n.sqrt(), "{dist:?} variance {}", s2 / n);
            let kurtosis = s4 / n;
            let expected = if dist == NoiseDistribution::Uniform { 1.8 } else { 3.0 };
            assert!((kurtosis - expected).abs() < 0.05, "{dist:?} kurtosis {kurtosis}");
            assert!((c_step / n).abs() < bound, "{dist:?} consecutive-step correlation {}", c_step / n);
            assert!((c_pair / n).abs() < bound, "{dist:?} neighbouring-pair correlation {}", c_pair / n);
            assert!((c_swap / n).abs() < bound, "{dist:?} shared-particle correlation {}", c_swap / n);
        }
    }

    #[test]
    fn symmetric_and_keyed_on_every_input() {
        let g = PairNoise::new(1, 0, 10, NoiseDistribution::Uniform);
        assert_eq!(g.theta(3, 9), g.theta(9, 3));
        assert_ne!(g.hash(3, 9), PairNoise::new(2, 0, 10, NoiseDistribution::Uniform).hash(3, 9));
        assert_ne!(g.hash(3, 9), PairNoise::new(1, 1, 10, NoiseDistribution::Uniform).hash(3, 9));
        assert_ne!(g.hash(3, 9), PairNoise::new(1, 0, 11, NoiseDistribution::Uniform).hash(3, 9));
        assert_ne!(g.hash(3, 9), g.hash(3, 10));
    }

    #[test]
    fn uniform_variate_is_bounded_by_sqrt3() {
        let g = PairNoise::new(5, 0, 0, NoiseDistribution::Uniform);
        assert!((0..100_000u32).map(|i| g.theta(i, i + 7)).all(|t| t.abs() <= SQRT3));
    }
}
