//! A bed of polydisperse spheres (aluminium and HDPE, diameters 4-9) poured under gravity onto a
//! floor: it must settle without any sphere passing the wall, with its kinetic energy decaying
//! by six orders of magnitude and only small overlaps left.

use dem_contact::spring_dashpot::sphere_mass;
use dem_contact::{ContactLaw, DemKernel};
use dpd_core::error::{require_positive, CoreError};
use dpd_core::{
    Boundary, Domain, Gravity, PairField, ParticleInit, Particles, Plane, PlaneWalls, Species, SpeciesSet, Vec3,
};
use integrator::Simulation;
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use super::ExperimentError;

/// Aluminium grains.
pub const ALUMINIUM: Species = Species(0);
/// HDPE grains.
pub const HDPE: Species = Species(1);
/// The floor.
pub const WALL: Species = Species(2);

/// The pour.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BedSetup {
    /// Number of grains.
    pub grains: usize,
    /// Fraction of them that are aluminium (the rest HDPE).
    pub aluminium_fraction: f64,
    /// Smallest and largest diameter.
    pub diameters: (f64, f64),
    /// Densities of aluminium and HDPE (relative to the fluid's 1).
    pub densities: (f64, f64),
    /// Edge of the square, periodic cross-section.
    pub width: f64,
    /// Volume fraction of the loose random packing the grains start from, at rest.
    pub initial_fraction: f64,
    /// Gravitational acceleration.
    pub gravity: f64,
    /// k_n, e_n and μ of every contact (grain-grain and grain-floor).
    pub law: (f64, f64, f64),
    /// Stop once the kinetic energy is below this fraction of its peak.
    pub settled_below: f64,
    /// Give up after this many steps.
    pub max_steps: u64,
    /// Seed of the initial packing.
    pub seed: u64,
}

impl Default for BedSetup {
    /// 500 grains, half Al, D = 4-9, in a 60 × 60 column from a 0.3 packing, g = 0.5,
    /// k_n = 2·10⁶ (overlaps stay below 1 % of the smaller diameter even on impact), e_n = 0.5,
    /// μ = 0.5, settled below 10⁻⁶ of the peak kinetic energy.
    fn default() -> Self {
        Self {
            grains: 500,
            aluminium_fraction: 0.5,
            diameters: (4.0, 9.0),
            densities: (2.7, 0.95),
            width: 60.0,
            initial_fraction: 0.3,
            gravity: 0.5,
            law: (2.0e6, 0.5, 0.5),
            settled_below: 1e-6,
            max_steps: 2_000_000,
            seed: 7,
        }
    }
}

/// What the pour gave.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BedOutcome {
    /// Grains poured.
    pub grains: usize,
    /// Steps run.
    pub steps: u64,
    /// The time step.
    pub dt: f64,
    /// Largest kinetic energy (translation + rotation) seen.
    pub peak_kinetic_energy: f64,
    /// Kinetic energy at the end.
    pub final_kinetic_energy: f64,
    /// Largest grain-grain overlap at the end over the smaller diameter of the pair.
    pub final_overlap: f64,
    /// Largest grain-grain overlap over the smaller diameter seen at any sampled step.
    pub peak_overlap: f64,
    /// Largest overlap with the floor over the diameter, at any sampled step.
    pub peak_wall_overlap: f64,
    /// Lowest centre height over its radius seen (> 0: no sphere passed the floor).
    pub lowest_centre: f64,
    /// Height of the highest grain top at the end.
    pub bed_height: f64,
    /// Grain-grain contacts (overlap > 0) at the end.
    pub contacts: usize,
    /// Grain-grain pairs examined by the contact law per step (the neighbour list's pairs
    /// within the contact range), at the end.
    pub pair_count: usize,
}

/// Grains at rest in a loose random packing above the floor (random sequential addition,
/// largest first), and the column height used.
pub fn initial_packing(setup: &BedSetup) -> Result<(Particles, f64), ExperimentError> {
    require_positive("grains", setup.grains as f64)?;
    require_positive("initial_fraction", setup.initial_fraction)?;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(setup.seed);
    let (d_min, d_max) = setup.diameters;
    require_positive("smallest diameter", d_min)?;
    if d_max < d_min {
        return Err(CoreError::OutOfRange { field: "largest diameter", value: d_max, allowed: ">= smallest" }.into());
    }
    let mut grains: Vec<(f64, Species)> = (0..setup.grains)
        .map(|_| {
            let radius = 0.5 * (d_min + (d_max - d_min) * rng.random::<f64>());
            let species = if rng.random::<f64>() < setup.aluminium_fraction { ALUMINIUM } else { HDPE };
            (radius, species)
        })
        .collect();
    grains.sort_by(|a, b| b.0.total_cmp(&a.0));
    let volume: f64 = grains.iter().map(|g| 4.0 / 3.0 * std::f64::consts::PI * g.0.powi(3)).sum();
    let height = volume / (setup.initial_fraction * setup.width * setup.width) + d_max;
    let domain = Domain::new(Vec3::ZERO, Vec3::new(setup.width, setup.width, 1.0), [Boundary::Periodic; 3])?;
    let mut placed: Vec<(Vec3, f64)> = Vec::with_capacity(grains.len());
    let mut particles = Particles::new(3)?;
    for &(radius, species) in &grains {
        let mut tries = 0;
        let x = loop {
            let x = Vec3::new(
                setup.width * rng.random::<f64>(),
                setup.width * rng.random::<f64>(),
                radius + 0.05 + (height - 2.0 * radius - 0.05) * rng.random::<f64>(),
            );
            let free = placed.iter().all(|&(y, r)| {
                let mut d = domain.minimum_image(x - y);
                d.z = x.z - y.z;
                d.length() > radius + r + 0.05
            });
            if free {
                break x;
            }
            tries += 1;
            if tries > 100_000 {
                return Err(CoreError::OutOfRange {
                    field: "initial_fraction",
                    value: setup.initial_fraction,
                    allowed: "low enough for random sequential addition (try <= 0.3)",
                }
                .into());
            }
        };
        placed.push((x, radius));
        let density = if species == ALUMINIUM { setup.densities.0 } else { setup.densities.1 };
        particles.push(ParticleInit::new(species, x).radius(radius).mass(sphere_mass(radius, density)?))?;
    }
    Ok((particles, height))
}

/// The largest grain-grain overlap over the smaller diameter, and the number of contacts.
fn overlaps(particles: &Particles, domain: &Domain) -> (f64, usize) {
    let (x, r) = (particles.positions(), particles.radii());
    let mut worst: f64 = 0.0;
    let mut contacts = 0;
    for i in 0..x.len() {
        for j in i + 1..x.len() {
            let overlap = r[i] + r[j] - domain.minimum_image(x[i] - x[j]).length();
            if overlap > 0.0 {
                contacts += 1;
                worst = worst.max(overlap / (2.0 * r[i].min(r[j])));
            }
        }
    }
    (worst, contacts)
}

/// The pour as a simulation, ready to run (grains at rest in the loose packing), the DEM
/// kernel it uses, and the column height of the initial packing.
pub fn simulation(setup: &BedSetup) -> Result<(Simulation, DemKernel, f64), ExperimentError> {
    let (particles, height) = initial_packing(setup)?;
    let (k_n, e_n, mu) = setup.law;
    let (r_min, r_max) = (0.5 * setup.diameters.0, 0.5 * setup.diameters.1);
    let kernel = DemKernel::new(3)?
        .with_grains(ALUMINIUM, setup.densities.0, r_min, r_max)?
        .with_grains(HDPE, setup.densities.1, r_min, r_max)?
        .with_wall(WALL)?
        .with_law_for_all(ContactLaw::new(k_n, e_n, mu)?)?;
    let dt = kernel.stable_time_step()?;
    let domain = Domain::new(
        Vec3::ZERO,
        Vec3::new(setup.width, setup.width, height + setup.diameters.1),
        [Boundary::Periodic, Boundary::Periodic, Boundary::Closed],
    )?;
    let grains = SpeciesSet::of(&[ALUMINIUM, HDPE]);
    let sim = Simulation::builder(particles, domain)
        .time_step(dt)
        .seed(setup.seed)
        .force(PairField::new(kernel.clone())?)
        .force(PlaneWalls::new(kernel.clone(), WALL, vec![Plane::floor(0.0)?])?)
        .force(Gravity::new(-setup.gravity * Vec3::Z, grains)?)
        .build()?;
    Ok((sim, kernel, height))
}

/// Pours the bed and follows it until it settles; `progress` is called every 1000 steps with
/// the step and the kinetic energy over its peak.
pub fn pour(setup: &BedSetup, mut progress: impl FnMut(u64, f64)) -> Result<BedOutcome, ExperimentError> {
    let (mut sim, _, height) = simulation(setup)?;
    let dt = sim.scheme().dt();
    let kinetic = |sim: &Simulation| sim.particles().kinetic_energy() + sim.particles().rotational_energy();
    let (mut peak, mut peak_overlap, mut peak_wall, mut lowest) = (0.0f64, 0.0f64, 0.0f64, f64::INFINITY);
    let fall_time = (2.0 * height / setup.gravity).sqrt();
    let sample_every = 100;
    while sim.step() < setup.max_steps {
        sim.run(sample_every)?;
        let energy = kinetic(&sim);
        peak = peak.max(energy);
        let p = sim.particles();
        for (x, r) in p.positions().iter().zip(p.radii()) {
            lowest = lowest.min(x.z / r);
            peak_wall = peak_wall.max((r - x.z) / (2.0 * r));
        }
        if sim.step() % 1000 == 0 {
            peak_overlap = peak_overlap.max(overlaps(p, sim.domain()).0);
            progress(sim.step(), energy / peak);
        }
        if sim.time() > fall_time && energy < setup.settled_below * peak {
            break;
        }
    }
    let p = sim.particles();
    let (final_overlap, contacts) = overlaps(p, sim.domain());
    let bed_height = p.positions().iter().zip(p.radii()).map(|(x, r)| x.z + r).fold(0.0, f64::max);
    let pair_count = sim.neighbor().pairs(dpd_core::ChannelId(0)).len();
    Ok(BedOutcome {
        grains: p.len(),
        steps: sim.step(),
        dt,
        peak_kinetic_energy: peak,
        final_kinetic_energy: kinetic(&sim),
        final_overlap,
        peak_overlap: peak_overlap.max(final_overlap),
        peak_wall_overlap: peak_wall,
        lowest_centre: lowest,
        bed_height,
        contacts,
        pair_count,
    })
}
