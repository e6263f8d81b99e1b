//! Body forces: a uniform acceleration (gravity) on chosen species, a constant force balanced
//! over the rest of the system (drag measurements), and the periodic Poiseuille force.

use crate::error::{CoreError, Result};
use crate::force::{Accumulators, Channels, ForceField, StepContext};
use crate::neighbor::SpeciesSet;
use crate::particles::{ParticleView, Species};
use crate::Vec3;
use rayon::prelude::*;

/// Adds a force that depends on each particle alone (a body force, a wall's mean field) to
/// `force`, in parallel, and returns its energy: `add(i)` gives particle i's force and energy,
/// or `None` where it feels none (then neither is added: a field acting on a few particles, or
/// near a face, costs little elsewhere). The particles are split into fixed pieces, set by their
/// count alone, and the pieces' energies are summed in order, so forces and energy do not depend
/// on the number of threads. `add` is copied into each piece (so it must be `Copy`: capture
/// slices and `Copy` parameters, by `move`), where its captures stay in registers; through a
/// reference they would be reloaded after every force written.
///
/// ```
/// use dpd_core::{body::add_per_particle, Vec3};
/// let mut force = vec![Vec3::ZERO; 10_000];
/// // A unit push along x on the even particles, with energy 1 each.
/// let energy = add_per_particle(&mut force, |i| (i % 2 == 0).then_some((Vec3::X, 1.0)));
/// assert_eq!((energy, force[2].x, force[3].x), (5_000.0, 1.0, 0.0));
/// ```
pub fn add_per_particle(force: &mut [Vec3], add: impl Fn(usize) -> Option<(Vec3, f64)> + Sync + Copy) -> f64 {
    let piece = piece_length(force.len());
    let mut energies = [0.0f64; PIECES];
    let add = &add;
    force.par_chunks_mut(piece).zip(energies.par_iter_mut()).enumerate().for_each(|(k, (forces, energy))| {
        let add = *add;
        // Summed in a local, not in `*energy`: a store and reload a particle would chain every
        // iteration through memory. The same additions in the same order, so the same sum.
        let mut sum = 0.0;
        for (i, f) in (k * piece..).zip(forces.iter_mut()) {
            if let Some((push, e)) = add(i) {
                *f += push;
                sum += e;
            }
        }
        *energy = sum;
    });
    energies.iter().sum()
}

/// [`add_per_particle`] for a field that acts on the particles of the species in `set` alone
/// (`species`: each particle's species): only those are visited
/// ([`SpeciesSet::for_each_member`]), so a force on a few grains among many fluid particles
/// costs a small fraction of a nanosecond a fluid particle. The same forces and energy, bit for
/// bit, as [`add_per_particle`] with the same `add`, where `add` gives `None` for every particle
/// of another species (particles past the end of `species` are not visited).
///
/// ```
/// use dpd_core::{body::add_per_member, Species, SpeciesSet, Vec3};
/// let mut species = vec![Species(0); 10_000];
/// species[42] = Species(1);
/// let mut force = vec![Vec3::ZERO; 10_000];
/// let grains = SpeciesSet::of(&[Species(1)]);
/// let energy = add_per_member(&mut force, &species, grains, |i| Some((Vec3::Z, 2.0 * i as f64)));
/// assert_eq!((energy, force[42].z, force[43].z), (84.0, 1.0, 0.0));
/// ```
pub fn add_per_member(
    force: &mut [Vec3],
    species: &[Species],
    set: SpeciesSet,
    add: impl Fn(usize) -> Option<(Vec3, f64)> + Sync + Copy,
) -> f64 {
    let piece = piece_length(force.len());
    let mut energies = [0.0f64; PIECES];
    let add = &add;
    force.par_chunks_mut(piece).zip(energies.par_iter_mut()).enumerate().for_each(|(k, (forces, energy))| {
        let (add, start) = (*add, k * piece);
        let end = (start + forces.len()).min(species.len());
        // In a local, as in add_per_particle: the same additions in the same order. (The pieces'
        // set-up is written out in both: shared through a closure per piece, it cost the dense
        // loop of add_per_particle 15-20 % in the fluid walls of the default column.)
        let mut sum = 0.0;
        set.for_each_member(species.get(start..end).unwrap_or(&[]), start, |i| {
            if let Some((push, e)) = add(i) {
                forces[i - start] += push;
                sum += e;
            }
        });
        *energy = sum;
    });
    energies.iter().sum()
}

/// Pieces [`add_per_particle`] splits the particles into (at most).
const PIECES: usize = 64;

/// Particles per piece of [`add_per_particle`] for `n` particles: set by the count alone.
fn piece_length(n: usize) -> usize {
    n.div_ceil(PIECES).max(4096)
}

/// The potential energy −Σ F·x of constant forces `force` at `positions` (a folded
/// [`ForceField::constant_force`]), summed in the pieces of [`add_per_particle`]: for the force
/// of a [`Gravity`] it is its energy bit for bit (a particle it does not act on adds ±0).
///
/// ```
/// use dpd_core::{body::constant_force_energy, Vec3};
/// let force = [Vec3::new(0.0, 0.0, -2.0), Vec3::ZERO];
/// let positions = [Vec3::new(1.0, 1.0, 3.0), Vec3::splat(5.0)];
/// assert_eq!(constant_force_energy(&force, &positions), 6.0);
/// ```
pub fn constant_force_energy(force: &[Vec3], positions: &[Vec3]) -> f64 {
    let piece = piece_length(force.len());
    let mut energies = [0.0f64; PIECES];
    (force.par_chunks(piece).zip(positions.par_chunks(piece)))
        .zip(energies.par_iter_mut())
        .for_each(|((f, x), energy)| *energy = f.iter().zip(x).fold(0.0, |sum, (f, x)| sum + -f.dot(*x)));
    energies.iter().sum()
}

/// F = m g on every particle of the chosen species, with potential energy −m g·x; or, with
/// [`Gravity::with_buoyancy`], the net buoyant weight (m − ρ_f V) g, V = 4/3 π R³.
///
/// The buoyant form is the default for sedimentation: solids feel their net weight and the fluid
/// none. (Gravity on every particle would let buoyancy emerge from the excluded fluid volume,
/// which is that of the solid-fluid cutoff, not of r_S: 2.3-2.9 times too large, so HDPE would
/// float; PHYSICS §8.)
///
/// ```
/// use dpd_core::{Gravity, Species, SpeciesSet, Vec3};
/// // Net weight of the grains of species 1 in a fluid of mass density 3 (DPD units).
/// let g = Gravity::new(Vec3::new(0.0, 0.0, -0.02), SpeciesSet::of(&[Species(1)]))
///     .unwrap()
///     .with_buoyancy(3.0)
///     .unwrap();
/// # let _ = g;
/// assert!(Gravity::new(Vec3::new(f64::NAN, 0.0, 0.0), SpeciesSet::ALL).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gravity {
    acceleration: Vec3,
    species: SpeciesSet,
    fluid_mass_density: f64,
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
        Ok(Self { acceleration, species, fluid_mass_density: 0.0 })
    }

    /// Subtracts the weight of the fluid a particle displaces, ρ_f 4/3 π R³ g, for a fluid of
    /// mass density `fluid_mass_density` (≥ 0; number density × fluid particle mass, ρ in DPD
    /// units).
    pub fn with_buoyancy(mut self, fluid_mass_density: f64) -> Result<Self> {
        self.fluid_mass_density = crate::error::require_non_negative("fluid mass density", fluid_mass_density)?;
        Ok(self)
    }

    /// The acceleration.
    pub fn acceleration(&self) -> Vec3 {
        self.acceleration
    }

    /// The net weight of a particle of mass `mass` and radius `radius`.
    #[inline]
    pub fn weight(&self, mass: f64, radius: f64) -> Vec3 {
        // Without a fluid the displaced mass is exactly +0 (radii are finite): skip its product.
        let displaced = match self.fluid_mass_density {
            0.0 => 0.0,
            density => density * 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3),
        };
        (mass - displaced) * self.acceleration
    }
}

impl ForceField for Gravity {
    fn name(&self) -> &str {
        "gravity"
    }

    fn accumulate(
        &mut self,
        _ctx: &StepContext<'_>,
        p: &ParticleView<'_>,
        _channels: Channels<'_>,
        out: &mut Accumulators<'_>,
    ) -> Result<()> {
        let (gravity, species, masses, radii, positions) = (*self, p.species, p.masses, p.radii, p.positions);
        out.energy += add_per_member(&mut out.force[..p.len()], species, gravity.species, move |i| {
            let weight = gravity.weight(masses[i], radii[i]);
            Some((weight, -weight.dot(positions[i])))
        });
        Ok(())
    }

    /// The net weight of each particle of the chosen species (zero on the others): it depends
    /// on nothing but the particle's species, mass and radius.
    fn constant_force(&self, p: &ParticleView<'_>, force: &mut [Vec3]) -> bool {
        let (gravity, species, masses, radii) = (*self, p.species, p.masses, p.radii);
        force.fill(Vec3::ZERO);
        add_per_member(&mut force[..p.len()], species, gravity.species, move |i| {
            Some((gravity.weight(masses[i], radii[i]), 0.0))
        });
        true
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{ParticleInit, Particles, Species};

    /// The same forces and the same energy, to the bit, on one thread and on two, for a count
    /// that splits into uneven pieces; every particle visited once, those without a force left alone.
    #[test]
    fn per_particle_forces_do_not_depend_on_the_thread_count() {
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let mut force = vec![Vec3::ZERO; 300_001];
            let energy = pool.install(|| {
                add_per_particle(&mut force, |i| {
                    let x = (i as f64 * 0.618_033_988_749).fract();
                    (i % 7 != 3).then_some((Vec3::new(0.0, 0.0, -x), 1.0 / (1.0 + x)))
                })
            });
            (energy, force)
        };
        let (one, two) = (run(1), run(2));
        assert_eq!(one.0.to_bits(), two.0.to_bits());
        assert_eq!(one.1, two.1);
        let expected = |i: usize| if i % 7 == 3 { 0.0 } else { -(i as f64 * 0.618_033_988_749).fract() };
        assert!(one.1.iter().enumerate().all(|(i, f)| f.z == expected(i)));
    }

    /// Visiting only the members of a species set gives the forces and the energy that visiting
    /// every particle does, to the bit, on one thread and on two: few members spread thinly (a
    /// column's grains), members in runs, three species of the set and none.
    #[test]
    fn per_member_forces_are_the_per_particle_ones() {
        let n = 300_001;
        let species: Vec<Species> = (0..n)
            .map(|i| match i % 131 {
                7 => Species(1),
                40..=46 => Species((2 + i % 2) as u16),
                _ => Species(0),
            })
            .collect();
        let push = |i: usize| {
            let x = (i as f64 * 0.618_033_988_749).fract();
            (Vec3::new(x, 0.0, -1.0), 1.0 / (1.0 + x))
        };
        for set in [SpeciesSet::of(&[Species(1)]), SpeciesSet::of(&[Species(1), Species(2), Species(3)]), SpeciesSet(0)]
        {
            for threads in [1, 2] {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
                let (mut every, mut members) = (vec![Vec3::ZERO; n], vec![Vec3::ZERO; n]);
                let (e_every, e_members) = pool.install(|| {
                    let by_species = |i: usize| set.contains(species[i]).then(|| push(i));
                    (
                        add_per_particle(&mut every, by_species),
                        add_per_member(&mut members, &species, set, |i| Some(push(i))),
                    )
                });
                assert_eq!(e_every.to_bits(), e_members.to_bits());
                assert_eq!(every, members);
            }
        }
    }

    /// A gravity's constant force is what its evaluation adds to zeros, bit for bit, and the
    /// energy of that force at the particles' positions is the evaluation's energy, bit for bit;
    /// a sum folds its first field only where that one is a constant force.
    #[test]
    fn gravity_folds_into_the_same_forces_and_energy() {
        let domain = crate::Domain::periodic_cube(30.0).unwrap();
        let mut p = Particles::new(3).unwrap();
        for k in 0..9000 {
            let x = Vec3::new((k % 30) as f64, ((k / 30) % 30) as f64 + 0.25, (k / 900) as f64 - 0.5);
            let radius = 0.5 + 0.1 * (k % 4) as f64;
            p.push(ParticleInit::new(Species((k % 3) as u16), x).radius(radius).mass(1.0 + (k % 5) as f64)).unwrap();
        }
        let gravity = Gravity::new(Vec3::new(0.3, -0.1, -2.0), SpeciesSet::of(&[Species(0), Species(2)]))
            .unwrap()
            .with_buoyancy(0.9)
            .unwrap();
        let mut evaluated = vec![Vec3::ZERO; p.len()];
        let mut out = Accumulators { force: &mut evaluated, torque: &mut [], energy: 0.0, virial: 0.0 };
        let neighbor = crate::BruteForce::new();
        let ctx = StepContext::new(0, 0.01, 0, &domain);
        let mut field = gravity;
        field.accumulate(&ctx, &p.view(), Channels::new(&neighbor, &[]), &mut out).unwrap();
        let energy = out.energy;
        let mut constant = vec![Vec3::splat(7.0); p.len()];
        assert!(gravity.constant_force(&p.view(), &mut constant));
        let bits = |v: &[Vec3]| v.iter().flat_map(|f| f.to_array().map(f64::to_bits)).collect::<Vec<_>>();
        assert_eq!(bits(&constant), bits(&evaluated));
        assert_eq!(constant_force_energy(&constant, p.positions()).to_bits(), energy.to_bits());
        // Folded where first, not behind another field.
        let (mut base, push) =
            (Vec::new(), BalancedForce::new(Vec3::X, SpeciesSet::ALL, SpeciesSet::default()).unwrap());
        assert!(crate::ForceSum::new().with(gravity).with(push).fold_first(&p.view(), &mut base));
        assert_eq!(bits(&base), bits(&evaluated));
        assert!(!crate::ForceSum::new().with(push).with(gravity).fold_first(&p.view(), &mut base));
        assert!(base.is_empty());
    }

    #[test]
    fn buoyant_weight_subtracts_the_displaced_fluid() {
        let g = Vec3::new(0.0, 0.0, -0.5);
        let solids = SpeciesSet::of(&[Species(1)]);
        let plain = Gravity::new(g, solids).unwrap();
        let buoyant = plain.with_buoyancy(3.0).unwrap();
        let volume = 4.0 / 3.0 * std::f64::consts::PI * 8.0;
        // Aluminium-like (2.7 × the fluid's mass density) and HDPE-like (0.95 ×) grains of R = 2.
        for ratio in [2.7, 0.95] {
            let mass = ratio * 3.0 * volume;
            assert!((plain.weight(mass, 2.0) - mass * g).length() < 1e-12);
            let net = buoyant.weight(mass, 2.0);
            assert!((net - (ratio - 1.0) * 3.0 * volume * g).length() < 1e-9, "{net}");
        }
        assert!(plain.with_buoyancy(-1.0).is_err());
        // Only the chosen species feel it.
        let mut p = Particles::new(2).unwrap();
        p.push(ParticleInit::new(Species(0), Vec3::ZERO)).unwrap();
        p.push(ParticleInit::new(Species(1), Vec3::ONE).radius(2.0).mass(2.7 * 3.0 * volume)).unwrap();
        let domain = crate::Domain::periodic_cube(10.0).unwrap();
        let mut force = vec![Vec3::ZERO; 2];
        let mut out = Accumulators { force: &mut force, torque: &mut [], energy: 0.0, virial: 0.0 };
        let ids = [];
        let neighbor = crate::BruteForce::new();
        let mut field = buoyant;
        field
            .accumulate(&StepContext::new(0, 0.01, 0, &domain), &p.view(), Channels::new(&neighbor, &ids), &mut out)
            .unwrap();
        assert_eq!(force[0], Vec3::ZERO);
        assert!((force[1] - 1.7 * 3.0 * volume * g).length() < 1e-9);
    }
}
