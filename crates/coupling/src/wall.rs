//! Walls for the fluid at the faces of a closed axis: the mean conservative force of a
//! half-space of frozen DPD particles at the fluid's own density and repulsion, plus the
//! simulation's reflection at the faces (`SimulationBuilder::reflect_at_closed_faces`), which
//! keeps every particle inside.
//!
//! For F = a (1 − r/r_c) from wall particles at density ρ filling z' < 0, a fluid particle at
//! height h < r_c above the face feels (integrating over the half-space, u = h/r_c)
//!
//! ```text
//! F(h) = π a ρ r_c³ (1/12 − u²/2 + 2u³/3 − u⁴/4),   U(h) = π a ρ r_c⁴ (1/30 − u/12 + u³/6 − u⁴/6 + u⁵/20)
//! ```
//!
//! the push the missing fluid beyond the face would have given, so the density stays close to
//! the bulk value up to the wall (measured in docs/validation.md).

use dpd_core::body::add_per_particle;
use dpd_core::error::{require_non_negative, require_positive, CoreError, Result};
use dpd_core::{Accumulators, Channels, ForceField, ParticleView, SpeciesSet, StepContext, Vec3};

/// The mean-field wall force at both faces of one closed axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FluidWall {
    axis: usize,
    species: SpeciesSet,
    repulsion: f64,
    density: f64,
    cutoff: f64,
}

impl FluidWall {
    /// Walls at both faces of closed axis `axis` (0, 1, 2) acting on `species`, for a fluid of
    /// repulsion `repulsion` (≥ 0), number density `density` (> 0) and cutoff `cutoff` (> 0).
    pub fn new(axis: usize, species: SpeciesSet, repulsion: f64, density: f64, cutoff: f64) -> Result<Self> {
        if axis > 2 {
            return Err(CoreError::OutOfRange { field: "wall axis", value: axis as f64, allowed: "0, 1 or 2" });
        }
        require_non_negative("wall repulsion", repulsion)?;
        require_positive("wall density", density)?;
        require_positive("wall cutoff", cutoff)?;
        Ok(Self { axis, species, repulsion, density, cutoff })
    }

    /// Force (away from the face) and energy at height `h` above a face.
    pub fn force_and_energy(&self, h: f64) -> (f64, f64) {
        if h >= self.cutoff || h.is_nan() {
            return (0.0, 0.0);
        }
        let u = h.max(0.0) / self.cutoff;
        let scale = std::f64::consts::PI * self.repulsion * self.density * self.cutoff.powi(3);
        let force = scale * (1.0 / 12.0 - u * u / 2.0 + 2.0 * u.powi(3) / 3.0 - u.powi(4) / 4.0);
        let energy =
            scale * self.cutoff * (1.0 / 30.0 - u / 12.0 + u.powi(3) / 6.0 - u.powi(4) / 6.0 + u.powi(5) / 20.0);
        (force, energy)
    }
}

impl ForceField for FluidWall {
    fn name(&self) -> &str {
        "fluid wall"
    }

    fn check(&self, _particles: &dpd_core::Particles, ctx: &StepContext<'_>) -> Result<()> {
        if ctx.domain.is_periodic(self.axis) {
            return Err(CoreError::OutOfRange {
                field: "wall axis",
                value: self.axis as f64,
                allowed: "a closed axis of the box (the walls sit at its faces)",
            });
        }
        Ok(())
    }

    fn accumulate(
        &mut self,
        ctx: &StepContext<'_>,
        p: &ParticleView<'_>,
        _channels: Channels<'_>,
        out: &mut Accumulators<'_>,
    ) -> Result<()> {
        let (lo, hi) = (ctx.domain.lo()[self.axis], ctx.domain.hi()[self.axis]);
        let mut along = Vec3::ZERO;
        along[self.axis] = 1.0;
        let (wall, positions, species) = (*self, p.positions, p.species);
        out.energy += add_per_particle(&mut out.force[..p.len()], move |i| {
            let x = positions[i][wall.axis];
            // Only particles within a cutoff of a face feel the walls.
            if !wall.species.contains(species[i]) || (x - lo >= wall.cutoff && hi - x >= wall.cutoff) {
                return None;
            }
            let (up, e_up) = wall.force_and_energy(x - lo);
            let (down, e_down) = wall.force_and_energy(hi - x);
            Some(((up - down) * along, e_up + e_down))
        });
        Ok(())
    }
}
