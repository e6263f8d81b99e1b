//! Body forces of the solid-liquid system: the net buoyant weight on solids (PHYSICS §8).

use dpd_core::error::{require_non_negative, CoreError, Result};
use dpd_core::{Accumulators, ChannelSpec, Channels, ForceField, ParticleView, SpeciesSet, StepContext, Vec3};

/// The net buoyant weight (m_i − ρ_f V_i) g on every solid, V_i = 4/3 π R_i³, with no gravity on
/// the fluid: the default for sedimentation. (Gravity on every particle would let buoyancy emerge
/// from the excluded fluid volume, which is that of r_cut, not r_S: 2.3-2.9 times too large, so
/// HDPE would float; PHYSICS §8.)
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BuoyantWeight {
    acceleration: Vec3,
    solids: SpeciesSet,
    fluid_mass_density: f64,
}

impl BuoyantWeight {
    /// Gravity `acceleration` on the species `solids` in a fluid of mass density
    /// `fluid_mass_density` (number density × fluid particle mass; ρ for DPD units).
    pub fn new(acceleration: Vec3, solids: SpeciesSet, fluid_mass_density: f64) -> Result<Self> {
        if !acceleration.is_finite() {
            return Err(CoreError::OutOfRange {
                field: "gravity",
                value: acceleration.length(),
                allowed: "a finite vector",
            });
        }
        require_non_negative("fluid mass density", fluid_mass_density)?;
        Ok(Self { acceleration, solids, fluid_mass_density })
    }

    /// The net weight of a solid of mass `mass` and radius `radius`.
    pub fn weight(&self, mass: f64, radius: f64) -> Vec3 {
        (mass - self.fluid_mass_density * 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3)) * self.acceleration
    }
}

impl ForceField for BuoyantWeight {
    fn name(&self) -> &str {
        "buoyant weight"
    }

    fn channels(&self) -> Vec<ChannelSpec> {
        Vec::new()
    }

    fn accumulate(
        &mut self,
        _ctx: &StepContext<'_>,
        p: &ParticleView<'_>,
        _channels: Channels<'_>,
        out: &mut Accumulators<'_>,
    ) -> Result<()> {
        for i in 0..p.len() {
            if self.solids.contains(p.species[i]) {
                let weight = self.weight(p.masses[i], p.radii[i]);
                out.force[i] += weight;
                out.energy -= weight.dot(p.positions[i]);
            }
        }
        Ok(())
    }
}
