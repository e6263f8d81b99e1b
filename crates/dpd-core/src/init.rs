//! Initial conditions: random fluid configurations with Maxwell-Boltzmann velocities.

use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::domain::Domain;
use crate::error::{require_non_negative, require_positive, Result};
use crate::particles::{ParticleInit, Particles, Species};
use crate::Vec3;

/// Adds round(density x volume) particles of `species` and `mass` at uniformly random positions in
/// the box, with Gaussian velocities, zero total momentum, and a kinetic temperature of exactly
/// `kt` (3N - 3 degrees of freedom), from the explicit `seed`.
///
/// ```
/// use dpd_core::{init, Domain, Particles, Species};
/// let domain = Domain::periodic_cube(5.0).unwrap();
/// let mut p = Particles::new(1).unwrap();
/// init::fill_random(&mut p, &domain, 3.0, Species(0), 1.0, 1.0, 7).unwrap();
/// assert_eq!(p.len(), 375);
/// assert!(p.total_momentum().length() < 1e-12);
/// assert!(init::fill_random(&mut p, &domain, -1.0, Species(0), 1.0, 1.0, 7).is_err());
/// ```
pub fn fill_random(
    particles: &mut Particles,
    domain: &Domain,
    density: f64,
    species: Species,
    mass: f64,
    kt: f64,
    seed: u64,
) -> Result<()> {
    require_positive("density", density)?;
    require_positive("mass", mass)?;
    require_non_negative("kT", kt)?;
    let count = (density * domain.volume()).round() as usize;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let (lo, len) = (domain.lo(), domain.lengths());
    let mut velocities = Vec::with_capacity(count);
    let mut positions = Vec::with_capacity(count);
    for _ in 0..count {
        let u = Vec3::new(rng.random(), rng.random(), rng.random());
        positions.push(lo + u * len);
        velocities.push(Vec3::new(gaussian(&mut rng), gaussian(&mut rng), gaussian(&mut rng)));
    }
    if count > 1 {
        let mean = velocities.iter().copied().sum::<Vec3>() / count as f64;
        let ke: f64 = velocities.iter().map(|v| 0.5 * mass * (*v - mean).length_squared()).sum();
        let t = 2.0 * ke / (3.0 * (count as f64 - 1.0));
        let scale = if t > 0.0 { (kt / t).sqrt() } else { 0.0 };
        for v in &mut velocities {
            *v = (*v - mean) * scale;
        }
    } else {
        velocities.iter_mut().for_each(|v| *v = Vec3::ZERO);
    }
    for (x, v) in positions.into_iter().zip(velocities) {
        particles.push(ParticleInit::new(species, x).velocity(v).mass(mass))?;
    }
    Ok(())
}

/// A one-species fluid of unit-mass particles at `density` and temperature `kt` filling `domain`.
pub fn random_fluid(domain: &Domain, density: f64, kt: f64, seed: u64) -> Result<Particles> {
    let mut p = Particles::new(1)?;
    fill_random(&mut p, domain, density, Species(0), 1.0, kt, seed)?;
    Ok(p)
}

/// A standard normal variate by Box-Muller.
fn gaussian(rng: &mut impl RngExt) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>(); // (0, 1]
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}
