//! Body forces: a uniform acceleration (gravity) on chosen species, a constant force balanced
//! over the rest of the system (drag measurements), and the periodic Poiseuille force.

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

/// A constant force F on every particle of `on`, balanced by −F N_on / N_against on every
/// particle of `against`, so the total force is zero (a drag measurement in a periodic box: the
/// fluid's momentum does not grow).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BalancedForce {
    force: Vec3,
    on: SpeciesSet,
    against: SpeciesSet,
}

impl BalancedForce {
    /// Force `force` (finite) on the species `on`, balanced over the species `against`.
    pub fn new(force: Vec3, on: SpeciesSet, against: SpeciesSet) -> Result<Self> {
        if !force.is_finite() {
            return Err(CoreError::OutOfRange { field: "force", value: force.length(), allowed: "a finite vector" });
        }
        if on.0 & against.0 != 0 {
            return Err(CoreError::OverlappingGroups { species: (on.0 & against.0).trailing_zeros() as u16 });
        }
        Ok(Self { force, on, against })
    }
}

impl ForceField for BalancedForce {
    fn name(&self) -> &str {
        "balanced force"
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
        let pushed = p.species.iter().filter(|&&s| self.on.contains(s)).count();
        let pushing = p.species.iter().filter(|&&s| self.against.contains(s)).count();
        if pushing == 0 {
            return Ok(());
        }
        let reaction = -self.force * (pushed as f64 / pushing as f64);
        for i in 0..p.len() {
            if self.on.contains(p.species[i]) {
                out.force[i] += self.force;
            } else if self.against.contains(p.species[i]) {
                out.force[i] += reaction;
            }
        }
        Ok(())
    }
}

/// The periodic Poiseuille body force: acceleration +g along `flow` for particles in the lower
/// half of the box along `across`, −g in the upper half. In a periodic box it drives two
/// opposite parabolic profiles, v(z) = (ρ g / 2η) z (L/2 − z) in the lower half, from which the
/// viscosity η follows (Backer et al., J. Chem. Phys. 122, 154503, 2005).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoiseuilleForce {
    acceleration: f64,
    flow: usize,
    across: usize,
    species: SpeciesSet,
}

impl PoiseuilleForce {
    /// Acceleration `g` (finite) along axis `flow` (0, 1, 2 = x, y, z), its sign set by the half
    /// of the box along axis `across` (≠ `flow`) a particle of `species` is in.
    pub fn new(acceleration: f64, flow: usize, across: usize, species: SpeciesSet) -> Result<Self> {
        crate::error::require_finite("Poiseuille acceleration", acceleration)?;
        if flow > 2 || across > 2 || flow == across {
            return Err(CoreError::OutOfRange {
                field: "Poiseuille axes",
                value: (3 * flow + across) as f64,
                allowed: "two different axes out of 0, 1, 2",
            });
        }
        Ok(Self { acceleration, flow, across, species })
    }

    /// The acceleration g.
    pub fn acceleration(&self) -> f64 {
        self.acceleration
    }
}

impl ForceField for PoiseuilleForce {
    fn name(&self) -> &str {
        "Poiseuille force"
    }

    fn channels(&self) -> Vec<ChannelSpec> {
        Vec::new()
    }

    fn accumulate(
        &mut self,
        ctx: &StepContext<'_>,
        p: &ParticleView<'_>,
        _channels: Channels<'_>,
        out: &mut Accumulators<'_>,
    ) -> Result<()> {
        let (lo, hi) = (ctx.domain.lo()[self.across], ctx.domain.hi()[self.across]);
        let middle = 0.5 * (lo + hi);
        for i in 0..p.len() {
            if self.species.contains(p.species[i]) {
                let sign = if ctx.domain.wrap(p.positions[i])[self.across] < middle { 1.0 } else { -1.0 };
                out.force[i][self.flow] += sign * p.masses[i] * self.acceleration;
            }
        }
        Ok(())
    }
}
