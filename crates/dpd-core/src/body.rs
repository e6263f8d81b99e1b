//! Body forces: a uniform acceleration (gravity) on chosen species.

use crate::error::{CoreError, Result};
use crate::force::{Accumulators, Channels, ForceField, StepContext};
use crate::neighbor::{ChannelSpec, SpeciesSet};
use crate::particles::ParticleView;
use crate::Vec3;

/// F = m g on every particle of the chosen species, with potential energy −m g·x.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gravity {
    acceleration: Vec3,
    species: SpeciesSet,
}

impl Gravity {
    /// Acceleration `g` (finite) acting on the species in `species`.
    pub fn new(acceleration: Vec3, species: SpeciesSet) -> Result<Self> {
        if !acceleration.is_finite() {
            return Err(CoreError::OutOfRange {
                field: "gravity",
                value: acceleration.length(),
                allowed: "a finite vector",
            });
        }
        Ok(Self { acceleration, species })
    }

    /// The acceleration.
    pub fn acceleration(&self) -> Vec3 {
        self.acceleration
    }
}

impl ForceField for Gravity {
    fn name(&self) -> &str {
        "gravity"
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
            if self.species.contains(p.species[i]) {
                out.force[i] += p.masses[i] * self.acceleration;
                out.energy -= p.masses[i] * self.acceleration.dot(p.positions[i]);
            }
        }
        Ok(())
    }
}
