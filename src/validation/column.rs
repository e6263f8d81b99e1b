//! A DPD fluid in a column closed by walls at both ends (periodic in x and y, walls in z, as in
//! the seed's Fig. 7): the walls keep every particle in, take no momentum on average, and leave
//! the density near them close to the bulk.

use coupling::FluidWall;
use dpd_core::dpd::{DpdKernel, DpdPair};
use dpd_core::{init, Boundary, Domain, PairField, Reflection, SpeciesSet, Vec3};
use integrator::Simulation;

use super::ExperimentError;

/// The column.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColumnSetup {
    /// Edges (x and y periodic, z closed by walls).
    pub edges: Vec3,
    /// Number density ρ.
    pub density: f64,
    /// Repulsion a (fluid and wall).
    pub repulsion: f64,
    /// Friction γ.
    pub gamma: f64,
    /// Time step.
    pub dt: f64,
    /// Steps run.
    pub steps: u64,
    /// Steps between samples of the density profile and the momentum.
    pub sample_every: u64,
    /// How particles crossing a wall are sent back.
    pub reflection: Reflection,
    /// Master seed.
    pub seed: u64,
}

impl Default for ColumnSetup {
    /// Water at ρ = 3 (a = 25, γ = 4.5) in 10 × 10 × 20, Δt = 0.02, bounce-back walls, 10⁵ steps.
    fn default() -> Self {
        Self {
            edges: Vec3::new(10.0, 10.0, 20.0),
            density: 3.0,
            repulsion: 25.0,
            gamma: 4.5,
            dt: 0.02,
            steps: 100_000,
            sample_every: 50,
            reflection: Reflection::BounceBack,
            seed: 3,
        }
    }
}

/// What the column gave.
#[derive(Debug, Clone, PartialEq)]
pub struct ColumnOutcome {
    /// Particles at the start and at the end.
    pub particles: (usize, usize),
    /// Particles found outside the box at any sample.
    pub escaped: usize,
    /// Reflections at the walls over the run.
    pub reflections: u64,
    /// Mean density in the middle half of the column.
    pub bulk_density: f64,
    /// (z from the nearer wall, density / bulk) in slabs of 0.1 within 2 r_c of the walls, both
    /// walls averaged.
    pub wall_profile: Vec<(f64, f64)>,
    /// Largest |total momentum component| / √(N k_BT) over the samples (thermal: order 1).
    pub momentum_excursion: f64,
    /// Mean over the samples of the centre of mass's z offset from the column's middle.
    pub centre_offset: f64,
    /// Mean kinetic temperature.
    pub temperature: f64,
}

/// Runs the column.
pub fn column(setup: &ColumnSetup) -> Result<ColumnOutcome, ExperimentError> {
    let domain = Domain::new(Vec3::ZERO, setup.edges, [Boundary::Periodic, Boundary::Periodic, Boundary::Closed])?;
    let particles = init::random_fluid(&domain, setup.density, 1.0, setup.seed)?;
    let n = particles.len();
    let dpd = DpdKernel::fluid(DpdPair::new(setup.repulsion, setup.gamma, 1.0)?, 1.0)?;
    let wall = FluidWall::new(2, SpeciesSet::ALL, setup.repulsion, setup.density, 1.0)?;
    let mut sim = Simulation::builder(particles, domain.clone())
        .time_step(setup.dt)
        .seed(setup.seed)
        .reflect_at_closed_faces(setup.reflection)
        .force(PairField::new(dpd)?)
        .force(wall)
        .build()?;
    let height = setup.edges.z;
    let slab = 0.1;
    let near = (2.0 / slab) as usize;
    let bins = (height / slab).round() as usize;
    let mut counts = vec![0u64; bins];
    let (mut escaped, mut excursion, mut offset, mut temperature, mut samples) = (0, 0.0f64, 0.0, 0.0, 0u64);
    let every = setup.sample_every.max(1);
    // Let the random start relax before sampling the profile.
    let settle = (setup.steps / 10).min(2000);
    sim.run(settle)?;
    while sim.step() < setup.steps {
        sim.run(every)?;
        samples += 1;
        let p = sim.particles();
        for x in p.positions() {
            if x.z < 0.0 || x.z > height {
                escaped += 1;
            } else {
                counts[((x.z / slab) as usize).min(bins - 1)] += 1;
            }
        }
        let momentum = p.total_momentum();
        excursion = excursion.max(momentum.abs().max_element() / (n as f64 * sim.temperature()).sqrt());
        offset += p.positions().iter().map(|x| x.z).sum::<f64>() / n as f64 - 0.5 * height;
        temperature += sim.temperature();
    }
    let area = setup.edges.x * setup.edges.y;
    let density = |k: usize| counts[k] as f64 / (samples as f64 * area * slab);
    let (quarter, three_quarters) = (bins / 4, 3 * bins / 4);
    let bulk_density = (quarter..three_quarters).map(density).sum::<f64>() / (three_quarters - quarter) as f64;
    let wall_profile = (0..near.min(bins / 2))
        .map(|k| ((k as f64 + 0.5) * slab, 0.5 * (density(k) + density(bins - 1 - k)) / bulk_density))
        .collect();
    Ok(ColumnOutcome {
        particles: (n, sim.particles().len()),
        escaped,
        reflections: sim.reflections(),
        bulk_density,
        wall_profile,
        momentum_excursion: excursion,
        centre_offset: offset / samples.max(1) as f64,
        temperature: temperature / samples.max(1) as f64,
    })
}
