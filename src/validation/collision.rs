//! Head-on collisions of two spheres, or of a sphere and a wall, measured against the exact
//! damped-oscillator results (PHYSICS §2.1).

use dem_contact::spring_dashpot::{clamped_contact, collision_time, damping_ratio, normal_damping, sphere_mass};
use dem_contact::{ContactEnd, ContactLaw, ContactTiming, DemKernel};
use dpd_core::{Boundary, Domain, PairField, ParticleInit, Particles, Plane, PlaneWalls, Species, Vec3};
use integrator::Simulation;

use super::ExperimentError;

/// Radius of every sphere.
pub const RADIUS: f64 = 2.0;
/// Density of the first sphere (aluminium's 2.7 relative to a fluid of density 1).
pub const DENSITY: f64 = 2.7;
/// Normal stiffness k_n.
pub const STIFFNESS: f64 = 1.0e5;
/// Relative approach speed.
pub const APPROACH_SPEED: f64 = 1.0;
/// Whole steps of free flight before the contact begins (plus the phase).
const LEAD_STEPS: f64 = 5.0;

/// One head-on collision experiment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CollisionSetup {
    /// The restitution e_n the law is built for.
    pub restitution: f64,
    /// Mass of the second sphere over the first (same radius; ignored with a wall).
    pub mass_ratio: f64,
    /// Collide the first sphere with a floor instead of a second sphere.
    pub wall: bool,
    /// Δt = t_c / this.
    pub steps_per_contact: f64,
    /// What ends a contact.
    pub contact_end: ContactEnd,
    /// When in a step the contact force acts.
    pub timing: ContactTiming,
}

impl CollisionSetup {
    /// Equal spheres at e_n = `restitution`, Δt = t_c/50, contact ending at zero overlap.
    pub fn new(restitution: f64) -> Self {
        Self {
            restitution,
            mass_ratio: 1.0,
            wall: false,
            steps_per_contact: 50.0,
            contact_end: ContactEnd::ZeroOverlap,
            timing: ContactTiming::WithinStep,
        }
    }

    fn masses(&self) -> dpd_core::Result<(f64, f64)> {
        let m1 = sphere_mass(RADIUS, DENSITY)?;
        Ok((m1, if self.wall { f64::INFINITY } else { m1 * self.mass_ratio }))
    }

    /// The contact's effective mass.
    pub fn effective_mass(&self) -> dpd_core::Result<f64> {
        let (m1, m2) = self.masses()?;
        dem_contact::spring_dashpot::effective_mass(m1, m2)
    }

    /// ω₀ = √(k_n / m_eff).
    fn omega0(&self) -> dpd_core::Result<f64> {
        Ok((STIFFNESS / self.effective_mass()?).sqrt())
    }

    /// The exact restitution of the chosen contact end (e_n itself when the force may pull).
    pub fn restitution_theory(&self) -> dpd_core::Result<f64> {
        match self.contact_end {
            ContactEnd::ZeroOverlap => Ok(self.restitution),
            ContactEnd::ClampedForce => Ok(clamped_contact(self.restitution)?.restitution),
        }
    }

    /// The exact time the spheres overlap: t_c (corrected Eq. 18), or, with the force clamped,
    /// the time to the force's zero plus the free flight that closes the remaining overlap.
    pub fn contact_time_theory(&self) -> dpd_core::Result<f64> {
        let omega0 = self.omega0()?;
        let zeta = damping_ratio(self.restitution)?;
        match self.contact_end {
            ContactEnd::ZeroOverlap => Ok(std::f64::consts::PI / (omega0 * (1.0 - zeta * zeta).sqrt())),
            // At the force's zero δ = −2ζ δ̇/ω₀, closed at speed |δ̇| afterwards.
            ContactEnd::ClampedForce => Ok((clamped_contact(self.restitution)?.duration_omega0 + 2.0 * zeta) / omega0),
        }
    }

    /// The time step t_c / steps_per_contact (t_c computed as the DEM kernel's check does).
    pub fn time_step(&self) -> dpd_core::Result<f64> {
        let m_eff = self.effective_mass()?;
        let t_c = collision_time(STIFFNESS, normal_damping(self.restitution, m_eff, STIFFNESS)?, m_eff)?;
        Ok(t_c / dpd_core::error::require_positive("steps per contact", self.steps_per_contact)?)
    }
}

/// What one collision gave.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CollisionOutcome {
    /// −(relative normal velocity after) / (before).
    pub restitution: f64,
    /// Time with overlap > 0, its ends interpolated linearly between steps.
    pub contact_time: f64,
    /// Largest overlap seen at a step.
    pub max_overlap: f64,
}

/// Runs one collision whose contact begins a fraction `phase` in [0, 1) of a step after a step
/// boundary.
pub fn collide(setup: &CollisionSetup, phase: f64) -> Result<CollisionOutcome, ExperimentError> {
    dpd_core::error::require_positive("mass ratio", setup.mass_ratio)?;
    let dt = setup.time_step()?;
    let (m1, m2) = setup.masses()?;
    let law = ContactLaw::new(STIFFNESS, setup.restitution, 0.0)?;
    let kernel = DemKernel::new(3)?
        .with_grains(Species(0), DENSITY, RADIUS, RADIUS)?
        .with_grains(Species(1), DENSITY * setup.mass_ratio, RADIUS, RADIUS)?
        .with_wall(Species(2))?
        .with_law_for_all(law)?
        .with_contact_end(setup.contact_end)
        .with_timing(setup.timing)
        .with_min_steps_per_contact(setup.steps_per_contact.min(50.0))?;
    let gap = APPROACH_SPEED * (LEAD_STEPS + phase) * dt;
    let centre = Vec3::splat(50.0);
    let mut particles = Particles::new(2)?;
    let builder = if setup.wall {
        particles.push(
            ParticleInit::new(Species(0), Vec3::new(centre.x, centre.y, RADIUS + gap))
                .radius(RADIUS)
                .mass(m1)
                .velocity(-APPROACH_SPEED * Vec3::Z),
        )?;
        let walls = PlaneWalls::new(kernel.clone(), Species(2), vec![Plane::floor(0.0)?])?;
        let domain = Domain::new(Vec3::ZERO, Vec3::splat(100.0), [Boundary::Closed; 3])?;
        Simulation::builder(particles, domain).force(walls)
    } else {
        let (u1, u2) = (APPROACH_SPEED * m2 / (m1 + m2), -APPROACH_SPEED * m1 / (m1 + m2));
        let half = RADIUS + 0.5 * gap;
        particles.push(
            ParticleInit::new(Species(0), centre - half * Vec3::Z).radius(RADIUS).mass(m1).velocity(u1 * Vec3::Z),
        )?;
        particles.push(
            ParticleInit::new(Species(1), centre + half * Vec3::Z).radius(RADIUS).mass(m2).velocity(u2 * Vec3::Z),
        )?;
        let domain = Domain::new(Vec3::ZERO, Vec3::splat(100.0), [Boundary::Closed; 3])?;
        Simulation::builder(particles, domain)
    };
    let mut sim = builder.force(PairField::new(kernel)?).time_step(dt).seed(0).build()?;
    // Overlap and relative normal velocity (positive = approaching), in stable-id order.
    let state = |sim: &Simulation| {
        let p = sim.particles();
        let first = p.index_of(0).unwrap_or(0);
        if setup.wall {
            (RADIUS - p.positions()[first].z, -p.velocities()[first].z)
        } else {
            let second = p.index_of(1).unwrap_or(1);
            let gap = p.positions()[second].z - p.positions()[first].z;
            (2.0 * RADIUS - gap, p.velocities()[first].z - p.velocities()[second].z)
        }
    };
    let (mut overlap, approach) = state(&sim);
    let (mut onset, mut max_overlap) = (None, 0.0f64);
    let limit = (LEAD_STEPS + 4.0 * setup.steps_per_contact + 10.0) as u64;
    for _ in 0..limit {
        let before = overlap;
        sim.advance()?;
        let (now, _) = state(&sim);
        overlap = now;
        max_overlap = max_overlap.max(overlap);
        let t = sim.time();
        let crossing = t - dt * overlap / (overlap - before);
        match onset {
            None if overlap > 0.0 => onset = Some(crossing),
            Some(start) if overlap <= 0.0 => {
                // A contact resolved within the step still acts during the half step after
                // the overlap closes: take the velocity once it is free.
                sim.run(2)?;
                let (_, speed) = state(&sim);
                return Ok(CollisionOutcome {
                    restitution: -speed / approach,
                    contact_time: crossing - start,
                    max_overlap,
                });
            }
            _ => {}
        }
    }
    Err(ExperimentError::Unfinished { what: "collision", steps: limit })
}

/// A collision repeated over phases spread uniformly over one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhaseSweep {
    /// The exact restitution of the setup.
    pub restitution_target: f64,
    /// Mean restitution over the phases.
    pub restitution_mean: f64,
    /// Smallest restitution.
    pub restitution_min: f64,
    /// Largest restitution.
    pub restitution_max: f64,
    /// Mean contact time over the phases.
    pub contact_time: f64,
    /// The exact contact time.
    pub contact_time_theory: f64,
    /// Largest overlap over all phases.
    pub max_overlap: f64,
}

/// Runs `setup` at `phases` (≥ 1) phases k / phases, k = 0..phases.
pub fn sweep(setup: &CollisionSetup, phases: usize) -> Result<PhaseSweep, ExperimentError> {
    let outcomes =
        (0..phases.max(1)).map(|k| collide(setup, k as f64 / phases.max(1) as f64)).collect::<Result<Vec<_>, _>>()?;
    let n = outcomes.len() as f64;
    let e: Vec<f64> = outcomes.iter().map(|o| o.restitution).collect();
    Ok(PhaseSweep {
        restitution_target: setup.restitution_theory()?,
        restitution_mean: e.iter().sum::<f64>() / n,
        restitution_min: e.iter().copied().fold(f64::INFINITY, f64::min),
        restitution_max: e.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        contact_time: outcomes.iter().map(|o| o.contact_time).sum::<f64>() / n,
        contact_time_theory: setup.contact_time_theory()?,
        max_overlap: outcomes.iter().map(|o| o.max_overlap).fold(0.0, f64::max),
    })
}
