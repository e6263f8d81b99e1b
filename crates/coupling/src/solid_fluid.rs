//! The solid-fluid force of the reduced rough-sphere model (PHYSICS §1.1): each solid grain is
//! one particle of radius r_S, and a fluid particle at distance r < r_cut(r_S) feels DPD forces
//! with the solid's long cutoff r_cut = 1.249 r_S + 0.369 (each grain its own) and a strong
//! repulsion a_SL:
//!
//! ```text
//! F^C = a_SL w e,   F^D = −γ_SL w² (e·v) e,   F^R = σ_SL w θ Δt^−1/2 e,   w = 1 − r/r_cut,
//! σ_SL² = 2 γ_SL k_BT
//! ```
//!
//! All three are central: the fluid exerts no torque on a solid. Solid-solid pairs get no DPD
//! force (DEM acts between them); fluid-fluid pairs are the fluid's own DPD field.

use dpd_core::dpd::DpdCoefficients;
use dpd_core::error::{require_non_negative, require_positive, CoreError, Result};
use dpd_core::noise::{NoiseDistribution, PairNoise};
use dpd_core::{
    ChannelSpec, Pair, PairField, PairKernel, PairResult, Particles, RadiusCutoff, Species, SpeciesSet, StepContext,
    TimeStepLimit,
};

use crate::fits::{self, Eq19Reading, CUTOFF_OFFSET, CUTOFF_SLOPE};

/// How a solid species' repulsion a_SL is chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Repulsion {
    /// Eq. 21 at the species' largest radius (the most demanding of its grains).
    RadiusFit,
    /// Eq. 19 at the fluid's number density.
    DensityFit(Eq19Reading),
    /// A value of the user's.
    Value(f64),
}

/// The noise stream of the solid-fluid random force (the fluid's own DPD uses stream 0).
pub const NOISE_STREAM: u64 = 1;

#[derive(Debug, Clone, Copy, PartialEq)]
struct SolidSpecies {
    repulsion: f64,
    min_radius: f64,
    max_radius: f64,
}

/// Solid-fluid DPD forces with per-grain cutoffs; run it with [`SolidFluidKernel::field`] over
/// the pairs between the solid and the fluid species.
///
/// ```
/// use coupling::solid_fluid::{Repulsion, SolidFluidKernel};
/// use dpd_core::Species;
/// // Fluid species 0 at ρ = 3, k_BT = 1, γ = 4.5; solids of species 1 with r_S = 2-4.5.
/// let kernel = SolidFluidKernel::new(2, 3.0, 1.0, 4.5).unwrap()
///     .with_fluid(Species(0)).unwrap()
///     .with_solid(Species(1), 2.0, 4.5, Repulsion::DensityFit(Default::default())).unwrap();
/// assert!((kernel.repulsion(Species(1)).unwrap() - 775.8).abs() < 0.1);
/// // Below a_min (Eq. 19 at ρ = 3) only when asked for explicitly:
/// let weak = SolidFluidKernel::new(2, 3.0, 1.0, 4.5).unwrap().with_fluid(Species(0)).unwrap();
/// assert!(weak.clone().with_solid(Species(1), 2.0, 4.5, Repulsion::Value(250.0)).is_err());
/// assert!(weak.allow_below_minimum().with_solid(Species(1), 2.0, 4.5, Repulsion::Value(250.0)).is_ok());
/// ```
#[derive(Debug, Clone)]
pub struct SolidFluidKernel {
    species_count: u16,
    density: f64,
    kt: f64,
    gamma: f64,
    sigma: f64,
    solids: Vec<Option<SolidSpecies>>,
    fluids: SpeciesSet,
    below_minimum_allowed: bool,
    cutoff_rule: RadiusCutoff,
    distribution: NoiseDistribution,
    noise: PairNoise,
    random_scale: f64,
}

impl SolidFluidKernel {
    /// A kernel for `species_count` species, a fluid of number density `density` at temperature
    /// `kt` (≥ 0), with friction `gamma` (≥ 0; σ² = 2γk_BT). Declare the fluid and solid species
    /// next.
    pub fn new(species_count: u16, density: f64, kt: f64, gamma: f64) -> Result<Self> {
        if !(1..=64).contains(&species_count) {
            return Err(CoreError::OutOfRange {
                field: "species_count",
                value: species_count as f64,
                allowed: "in 1..=64",
            });
        }
        require_positive("fluid density", density)?;
        require_non_negative("kT", kt)?;
        require_non_negative("gamma_SL", gamma)?;
        Ok(Self {
            species_count,
            density,
            kt,
            gamma,
            sigma: (2.0 * gamma * kt).sqrt(),
            solids: vec![None; species_count as usize],
            fluids: SpeciesSet::default(),
            below_minimum_allowed: false,
            cutoff_rule: EQ20_CUTOFF,
            distribution: NoiseDistribution::default(),
            noise: PairNoise::new(0, NOISE_STREAM, 0, NoiseDistribution::default()),
            random_scale: 0.0,
        })
    }

    fn index(&self, s: Species) -> Result<usize> {
        if s.0 < self.species_count {
            Ok(s.index())
        } else {
            Err(CoreError::UnknownSpecies {
                species: s.0,
                count: self.species_count,
                context: "the solid-fluid kernel",
            })
        }
    }

    /// Declares `species` a fluid species (point particles, radius 0).
    pub fn with_fluid(mut self, species: Species) -> Result<Self> {
        let k = self.index(species)?;
        self.solids[k] = None;
        self.fluids.insert(species);
        Ok(self)
    }

    /// Lets a user [`Repulsion::Value`] lie below a_min (Eq. 19 at the fluid's density), for
    /// studies of the sensitivity to a_SL.
    pub fn allow_below_minimum(mut self) -> Self {
        self.below_minimum_allowed = true;
        self
    }

    /// Uses another distribution for θ (uniform by default).
    pub fn with_noise(mut self, distribution: NoiseDistribution) -> Self {
        self.distribution = distribution;
        self
    }

    /// The smallest repulsion allowed without [`SolidFluidKernel::allow_below_minimum`]: Eq. 19
    /// at the fluid's density (the weaker of the two fits: 775.8 at ρ = 3).
    pub fn minimum_repulsion(&self) -> Result<f64> {
        fits::min_repulsion_for_density(self.density, Eq19Reading::Amplitude)
    }

    /// Replaces Eq. 20's cutoff r_cut = 1.249 r_S + 0.369 by r_cut = `slope` · r_S + `offset`
    /// for every solid species (slope in [1, 3], offset in [0, 3], lengths in DPD units): for
    /// studies of the model, and for grains larger than Eq. 20 was validated for
    /// (docs/validation.md, "Solids in the fluid").
    ///
    /// ```
    /// use coupling::solid_fluid::{Repulsion, SolidFluidKernel};
    /// use dpd_core::Species;
    /// let kernel = SolidFluidKernel::new(2, 3.0, 1.0, 4.5).unwrap()
    ///     .with_fluid(Species(0)).unwrap()
    ///     .with_cutoff_rule(1.46, 0.0).unwrap()
    ///     .with_solid(Species(1), 4.0, 4.0, Repulsion::DensityFit(Default::default())).unwrap();
    /// assert!((kernel.solid_cutoff(4.0) - 5.84).abs() < 1e-12);
    /// assert!(SolidFluidKernel::new(2, 3.0, 1.0, 4.5).unwrap().with_cutoff_rule(0.9, 0.0).is_err());
    /// ```
    pub fn with_cutoff_rule(mut self, slope: f64, offset: f64) -> Result<Self> {
        self.cutoff_rule = RadiusCutoff {
            slope: fits::in_range("solid-fluid cutoff slope", slope, (1.0, 3.0), "in [1, 3]")?,
            offset: fits::in_range("solid-fluid cutoff offset", offset, (0.0, 3.0), "in [0, 3]")?,
        };
        if self.cutoff_rule.slope == 1.0 && self.cutoff_rule.offset == 0.0 {
            return Err(CoreError::OutOfRange {
                field: "solid-fluid cutoff offset",
                value: offset,
                allowed: "> 0 with slope 1 (the cutoff must reach beyond the grain's radius)",
            });
        }
        Ok(self)
    }

    /// The cutoff rule r_cut = slope · r_S + offset (Eq. 20 unless
    /// [`SolidFluidKernel::with_cutoff_rule`] replaced it).
    pub fn cutoff_rule(&self) -> RadiusCutoff {
        self.cutoff_rule
    }

    /// r_cut of a grain of radius `radius` under the kernel's rule (DPD length units).
    pub fn solid_cutoff(&self, radius: f64) -> f64 {
        self.cutoff_rule.distance(radius, 0.0)
    }

    /// Declares `species` solid grains with radii in [`min_radius`, `max_radius`] (within the
    /// fits' range, [0.5, 7]) and repulsion chosen by `repulsion`.
    pub fn with_solid(
        mut self,
        species: Species,
        min_radius: f64,
        max_radius: f64,
        repulsion: Repulsion,
    ) -> Result<Self> {
        let k = self.index(species)?;
        fits::cutoff(min_radius)?;
        fits::cutoff(max_radius)?;
        if max_radius < min_radius {
            return Err(CoreError::OutOfRange {
                field: "solid max_radius",
                value: max_radius,
                allowed: ">= min_radius",
            });
        }
        let a = match repulsion {
            Repulsion::RadiusFit => fits::min_repulsion_for_radius(max_radius)?,
            Repulsion::DensityFit(reading) => fits::min_repulsion_for_density(self.density, reading)?,
            Repulsion::Value(a) => {
                let a = require_positive("solid-fluid repulsion a_SL", a)?;
                let floor = self.minimum_repulsion()?;
                if a < floor && !self.below_minimum_allowed {
                    return Err(CoreError::OutOfRange {
                        field: "solid-fluid repulsion a_SL",
                        value: a,
                        allowed: ">= a_min (Eq. 19 at the fluid density; allow_below_minimum() to go lower)",
                    });
                }
                a
            }
        };
        self.fluids.0 &= !(1u64 << species.0);
        self.solids[k] = Some(SolidSpecies { repulsion: a, min_radius, max_radius });
        Ok(self)
    }

    /// The temperature k_BT the random force is scaled for.
    pub fn kt(&self) -> f64 {
        self.kt
    }

    /// γ_SL.
    pub fn gamma(&self) -> f64 {
        self.gamma
    }

    /// a_SL of a solid species.
    pub fn repulsion(&self, species: Species) -> Option<f64> {
        self.solids.get(species.index())?.map(|s| s.repulsion)
    }

    /// The solid species.
    pub fn solid_species(&self) -> SpeciesSet {
        let mut set = SpeciesSet::default();
        for (k, s) in self.solids.iter().enumerate() {
            if s.is_some() {
                set.insert(Species(k as u16));
            }
        }
        set
    }

    /// The fluid species.
    pub fn fluid_species(&self) -> SpeciesSet {
        self.fluids
    }

    /// The kernel as a force field over the pairs between its solid and fluid species.
    pub fn field(self) -> Result<PairField<Self>> {
        let (solids, fluids) = (self.solid_species(), self.fluids);
        PairField::between(self, solids, fluids).map(|f| f.named("solid-fluid"))
    }

    /// The neighbour channel the field asks for.
    pub fn channel(&self) -> ChannelSpec {
        let range = self.solids.iter().flatten().map(|s| self.solid_cutoff(s.max_radius)).fold(0.0, f64::max);
        ChannelSpec::between(self.solid_species(), self.fluids, range)
    }

    /// The stable time step the stiffest solid-fluid repulsion allows a fluid particle of mass
    /// `fluid_mass`: 0.1 / ω with ω = √(a_SL / (m r_cut)), r_cut of the smallest grain of each
    /// species (PHYSICS §8).
    pub fn stable_time_step(&self, fluid_mass: f64) -> Result<f64> {
        require_positive("fluid mass", fluid_mass)?;
        Ok(self
            .solids
            .iter()
            .flatten()
            .map(|s| 0.1 * (fluid_mass * self.solid_cutoff(s.min_radius) / s.repulsion).sqrt())
            .fold(f64::INFINITY, f64::min))
    }
}

/// Eq. 20 as a radius rule: r_cut = 1.249 r_S + 0.369.
const EQ20_CUTOFF: RadiusCutoff = RadiusCutoff { slope: CUTOFF_SLOPE, offset: CUTOFF_OFFSET };

impl PairKernel for SolidFluidKernel {
    type History = ();
    const CENTRAL: bool = true;

    fn species_count(&self) -> u16 {
        self.species_count
    }

    fn cutoff(&self, a: Species, b: Species) -> Option<f64> {
        let (solid, fluid) = match (self.solids.get(a.index())?, self.solids.get(b.index())?) {
            (Some(s), None) => (s, b),
            (None, Some(s)) => (s, a),
            _ => return None,
        };
        self.fluids.contains(fluid).then(|| self.solid_cutoff(solid.max_radius))
    }

    fn radius_cutoff(&self) -> Option<RadiusCutoff> {
        // Fluid particles have radius 0, so slope · (R_S + 0) + offset is the rule per grain.
        Some(self.cutoff_rule)
    }

    /// 0.1 √(m r_cut / a_SL) for the lightest fluid particle present.
    fn time_step_limit(&self, particles: &Particles) -> Result<Option<TimeStepLimit>> {
        let lightest = (0..particles.len())
            .filter(|&i| self.fluids.contains(particles.species()[i]))
            .map(|i| particles.masses()[i])
            .fold(f64::INFINITY, f64::min);
        if !lightest.is_finite() || self.solid_species().is_empty() {
            return Ok(None);
        }
        let dt = self.stable_time_step(lightest)?;
        Ok(Some(TimeStepLimit { dt, reason: "the solid-fluid repulsion (0.1 sqrt(m r_cut / a_SL))".to_string() }))
    }

    fn begin_step(&mut self, ctx: &StepContext<'_>) {
        self.noise = PairNoise::new(ctx.seed, NOISE_STREAM, ctx.step, self.distribution);
        self.random_scale = self.sigma / ctx.dt.sqrt();
    }

    /// Checks that fluid particles have radius 0, solids a radius in their range, and that the
    /// time step is below [`SolidFluidKernel::stable_time_step`].
    fn check(&self, particles: &Particles, ctx: &StepContext<'_>) -> Result<()> {
        let mut lightest_fluid = f64::INFINITY;
        for i in 0..particles.len() {
            let (s, radius, id) = (particles.species()[i], particles.radii()[i], particles.ids()[i]);
            if self.fluids.contains(s) {
                if radius != 0.0 {
                    return Err(CoreError::OutOfRange {
                        field: "fluid particle radius",
                        value: radius,
                        allowed: "0 (the solid-fluid cutoff is r_cut(r_S) from the solid's radius alone)",
                    });
                }
                lightest_fluid = lightest_fluid.min(particles.masses()[i]);
            } else if let Some(Some(solid)) = self.solids.get(s.index()) {
                if !(radius >= solid.min_radius && radius <= solid.max_radius) {
                    return Err(CoreError::GrainRadius { id, radius, min: solid.min_radius, max: solid.max_radius });
                }
            }
        }
        if lightest_fluid.is_finite() {
            let limit = self.stable_time_step(lightest_fluid)?;
            if ctx.dt > limit {
                return Err(CoreError::TimeStepTooLarge {
                    dt: ctx.dt,
                    limit,
                    context: "the solid-fluid repulsion (0.1 sqrt(m r_cut / a_SL))".to_string(),
                });
            }
        }
        Ok(())
    }

    #[inline]
    fn evaluate(&self, pair: &Pair, _: &mut ()) -> PairResult {
        let solid_radius = pair.i.radius.max(pair.j.radius);
        let cutoff = self.solid_cutoff(solid_radius);
        let Some(solid) = self
            .solids
            .get(pair.i.species.index())
            .copied()
            .flatten()
            .or_else(|| self.solids.get(pair.j.species.index()).copied().flatten())
        else {
            return PairResult::default();
        };
        if !(pair.dist > 0.0 && pair.dist < cutoff) {
            return PairResult::default();
        }
        let e_dot_v = pair.r.dot(pair.v) / pair.dist;
        let theta = self.noise.theta(pair.i.id, pair.j.id);
        let coefficients = DpdCoefficients {
            a: solid.repulsion,
            gamma: self.gamma,
            sigma: self.sigma,
            cutoff,
            inverse_cutoff: 1.0 / cutoff,
            random_scale: self.random_scale,
        };
        coefficients.components(pair.dist, e_dot_v, theta).result(pair)
    }
}
