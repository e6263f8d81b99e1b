//! The DPD fluid force (Groot & Warren 1997; seed Eqs. 1-10 with σ² = 2γk_BT).
//!
//! For r < r_c, with e = r_ij / r and w = 1 - r / r_c:
//!
//! * conservative  F^C = a w e                                  (energy U = a r_c w² / 2)
//! * dissipative   F^D = -γ w^D (e · v_ij) e,   w^D = w²
//! * random        F^R = σ w^R θ_ij Δt^(-1/2) e,  w^R = w,  σ² = 2 γ k_BT
//!
//! θ_ij = θ_ji has zero mean and unit variance, from the counter-based [`PairNoise`] keyed on
//! (seed, stream, step, min id, max id). Units: DPD reduced units (fluid mass 1, r_c = 1, k_BT).

use crate::error::{require_finite, require_non_negative, require_positive, CoreError, Result};
use crate::force::StepContext;
use crate::noise::{NoiseDistribution, PairNoise};
use crate::pair::{Pair, PairField, PairKernel, PairResult};
use crate::particles::Species;
use crate::Vec3;

/// Groot & Warren's equation-of-state coefficient α in p = ρk_BT + α a ρ² (fitted for ρ ≳ 2).
pub const GROOT_WARREN_ALPHA: f64 = 0.101;

/// The conservative repulsion a that gives a dimensionless compressibility κ⁻¹ at number density
/// `density` (Groot & Warren: κ⁻¹ = 1 + 2 α a ρ / k_BT, so a = (κ⁻¹ - 1) k_BT / (2 α ρ)).
///
/// ```
/// let a = dpd_core::dpd::repulsion_for_compressibility(20.19, 3.0, 1.0).unwrap();
/// assert!((a - 95.0 / 3.0).abs() < 0.01);
/// ```
pub fn repulsion_for_compressibility(kappa_inverse: f64, density: f64, kt: f64) -> Result<f64> {
    if !(kappa_inverse.is_finite() && kappa_inverse > 1.0) {
        return Err(CoreError::OutOfRange {
            field: "compressibility kappa^-1",
            value: kappa_inverse,
            allowed: "finite and > 1",
        });
    }
    require_positive("density", density)?;
    require_positive("kT", kt)?;
    Ok((kappa_inverse - 1.0) * kt / (2.0 * GROOT_WARREN_ALPHA * density))
}

/// Water at Groot & Warren's mapping: a = 75 k_BT / ρ (κ⁻¹ ≈ 16).
pub fn water_repulsion(density: f64, kt: f64) -> Result<f64> {
    Ok(75.0 * require_positive("kT", kt)? / require_positive("density", density)?)
}

/// Ethanol as in the seed paper (its Eq. 10): a = 95 k_BT / ρ (κ⁻¹ ≈ 20.2).
pub fn ethanol_repulsion(density: f64, kt: f64) -> Result<f64> {
    Ok(95.0 * require_positive("kT", kt)? / require_positive("density", density)?)
}

/// The DPD parameters of one species pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DpdPair {
    /// Conservative repulsion a (force at r = 0), in k_BT / r_c.
    pub a: f64,
    /// Friction coefficient γ (>= 0).
    pub gamma: f64,
    /// Cutoff r_c (> 0).
    pub cutoff: f64,
}

impl DpdPair {
    /// Checked parameters: `a` finite, `gamma >= 0`, `cutoff > 0`.
    pub fn new(a: f64, gamma: f64, cutoff: f64) -> Result<Self> {
        require_finite("a", a)?;
        require_non_negative("gamma", gamma)?;
        require_positive("cutoff", cutoff)?;
        Ok(Self { a, gamma, cutoff })
    }
}

/// The coefficients of one DPD interaction; `cutoff == 0` marks a pair that does not interact.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DpdCoefficients {
    /// Conservative repulsion a.
    pub a: f64,
    /// Friction γ.
    pub gamma: f64,
    /// Noise amplitude σ = √(2γk_BT).
    pub sigma: f64,
    /// Cutoff r_c.
    pub cutoff: f64,
    /// 1 / r_c.
    pub inverse_cutoff: f64,
    /// σ / √Δt of the current step.
    pub random_scale: f64,
}

impl DpdCoefficients {
    /// The magnitudes at distance `dist` below the cutoff, for the relative velocity along e
    /// `e_dot_v` and noise `theta`.
    #[inline(always)]
    pub fn components(&self, dist: f64, e_dot_v: f64, theta: f64) -> DpdComponents {
        let w = 1.0 - dist * self.inverse_cutoff;
        DpdComponents {
            conservative: self.a * w,
            dissipative: -self.gamma * w * w * e_dot_v,
            random: self.random_scale * w * theta,
            energy: 0.5 * self.a * self.cutoff * w * w,
        }
    }
}

/// The three DPD force magnitudes of one pair, along e = r / |r|.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DpdComponents {
    /// Conservative magnitude a w.
    pub conservative: f64,
    /// Dissipative magnitude -γ w² (e · v).
    pub dissipative: f64,
    /// Random magnitude σ w θ / √Δt.
    pub random: f64,
    /// Pair energy a r_c w² / 2.
    pub energy: f64,
}

impl DpdComponents {
    /// The force on i along e = r/|r| (the sum of the three parts) and the pair's result.
    #[inline(always)]
    pub fn result(&self, pair: &Pair) -> PairResult {
        let magnitude = self.conservative + self.dissipative + self.random;
        let e: Vec3 = if pair.dist > 0.0 { pair.r / pair.dist } else { Vec3::ZERO };
        PairResult { force: magnitude * e, energy: self.energy, virial: magnitude * pair.dist, ..Default::default() }
    }
}

/// The DPD pair kernel with a per-species-pair parameter table.
///
/// ```
/// use dpd_core::dpd::{DpdKernel, DpdPair};
/// use dpd_core::{PairField, Species};
/// let fluid = DpdKernel::new(1, 1.0).unwrap()
///     .with_pair(Species(0), Species(0), DpdPair::new(25.0, 4.5, 1.0).unwrap()).unwrap();
/// let field = PairField::new(fluid).unwrap();
/// assert_eq!(field.range(), 1.0);
/// ```
#[derive(Debug, Clone)]
pub struct DpdKernel {
    species_count: u16,
    kt: f64,
    table: Vec<DpdCoefficients>,
    stream: u64,
    distribution: NoiseDistribution,
    noise: PairNoise,
}

impl DpdKernel {
    /// A kernel for `species_count` species at temperature `kt` (>= 0) in which no pair interacts
    /// yet; add pairs with [`DpdKernel::with_pair`].
    pub fn new(species_count: u16, kt: f64) -> Result<Self> {
        if species_count == 0 || species_count > 64 {
            return Err(CoreError::OutOfRange {
                field: "species_count",
                value: species_count as f64,
                allowed: "1..=64",
            });
        }
        require_non_negative("kT", kt)?;
        let n = species_count as usize;
        Ok(Self {
            species_count,
            kt,
            table: vec![DpdCoefficients::default(); n * n],
            stream: 0,
            distribution: NoiseDistribution::default(),
            noise: PairNoise::new(0, 0, 0, NoiseDistribution::default()),
        })
    }

    /// A one-species fluid (species 0) with parameters `pair` at temperature `kt`.
    pub fn fluid(pair: DpdPair, kt: f64) -> Result<Self> {
        Self::new(1, kt)?.with_pair(Species(0), Species(0), pair)
    }

    /// Sets the parameters of the (unordered) species pair {a, b}; σ = √(2 γ k_BT).
    pub fn with_pair(mut self, a: Species, b: Species, pair: DpdPair) -> Result<Self> {
        for s in [a, b] {
            if s.0 >= self.species_count {
                return Err(CoreError::UnknownSpecies {
                    species: s.0,
                    count: self.species_count,
                    context: "the DPD kernel",
                });
            }
        }
        let pair = DpdPair::new(pair.a, pair.gamma, pair.cutoff)?;
        let c = DpdCoefficients {
            a: pair.a,
            gamma: pair.gamma,
            sigma: (2.0 * pair.gamma * self.kt).sqrt(),
            cutoff: pair.cutoff,
            inverse_cutoff: 1.0 / pair.cutoff,
            random_scale: 0.0,
        };
        let n = self.species_count as usize;
        self.table[a.index() * n + b.index()] = c;
        self.table[b.index() * n + a.index()] = c;
        Ok(self)
    }

    /// Uses noise stream `stream` (give each stochastic field its own).
    pub fn with_stream(mut self, stream: u64) -> Self {
        self.stream = stream;
        self
    }

    /// Chooses the distribution of θ (uniform by default).
    pub fn with_noise(mut self, distribution: NoiseDistribution) -> Self {
        self.distribution = distribution;
        self
    }

    /// The temperature k_BT the random force is scaled for.
    pub fn kt(&self) -> f64 {
        self.kt
    }

    /// The noise of the current step (set by [`PairKernel::begin_step`]).
    pub fn noise(&self) -> &PairNoise {
        &self.noise
    }

    /// The three force magnitudes and the energy of a pair (zero at r = 0, where e is undefined).
    #[inline(always)]
    pub fn components(&self, pair: &Pair) -> DpdComponents {
        let c = &self.table[pair.i.species.index() * self.species_count as usize + pair.j.species.index()];
        if !(pair.dist > 0.0 && pair.dist < c.cutoff) {
            return DpdComponents { conservative: 0.0, dissipative: 0.0, random: 0.0, energy: 0.0 };
        }
        let e_dot_v = pair.r.dot(pair.v) / pair.dist;
        let theta = self.noise.theta(pair.i.id, pair.j.id);
        c.components(pair.dist, e_dot_v, theta)
    }
}

/// Weight functions (w^R, w^D) at distance `r` for cutoff `rc`: w^R = 1 - r/r_c, w^D = (w^R)², zero beyond.
pub fn weights(r: f64, rc: f64) -> (f64, f64) {
    if r < rc {
        let w = 1.0 - r / rc;
        (w, w * w)
    } else {
        (0.0, 0.0)
    }
}

impl PairKernel for DpdKernel {
    type History = ();
    const CENTRAL: bool = true;

    fn species_count(&self) -> u16 {
        self.species_count
    }

    fn cutoff(&self, a: Species, b: Species) -> Option<f64> {
        let c = self.table.get(a.index() * self.species_count as usize + b.index())?;
        (c.cutoff > 0.0).then_some(c.cutoff)
    }

    fn begin_step(&mut self, ctx: &StepContext<'_>) {
        self.noise = PairNoise::new(ctx.seed, self.stream, ctx.step, self.distribution);
        let inverse_sqrt_dt = 1.0 / ctx.dt.sqrt();
        for c in &mut self.table {
            c.random_scale = c.sigma * inverse_sqrt_dt;
        }
    }

    #[inline(always)]
    fn evaluate(&self, pair: &Pair, _: &mut ()) -> PairResult {
        self.components(pair).result(pair)
    }
}

/// The DPD fluid as a force field.
pub type DpdField = PairField<DpdKernel>;
