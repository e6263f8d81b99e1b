//! Stokes drag on one solid grain in a periodic DPD fluid (PHYSICS §4): a constant force F on the
//! solid, balanced by −F/N_f on every fluid particle, drives it at a terminal velocity U relative
//! to the fluid; theory gives U = F / (6π η r_S K) with the Hasimoto factor K of the periodic
//! array, 1/K = 1 − 2.837297 x + 4.18879 x³ − 27.4 x⁶, x = r_S/L.

use coupling::fits;
use coupling::solid_fluid::{Repulsion, SolidFluidKernel};
use dpd_core::dpd::{DpdKernel, DpdPair};
use dpd_core::error::require_positive;
use dpd_core::{
    init, BalancedForce, Domain, PairField, ParticleInit, Particles, RadiusCutoff, Species, SpeciesSet, Vec3,
};
use integrator::observables::BlockAverage;
use integrator::Simulation;

use super::ExperimentError;

/// The fluid's species.
pub const FLUID: Species = Species(0);
/// The solid's species.
pub const SOLID: Species = Species(1);

/// The Hasimoto factor K = F / (6π η a U) of a periodic cubic array of spheres of radius a in
/// boxes of edge L (Hasimoto 1959; Sangani & Acrivos 1982).
pub fn hasimoto_factor(radius: f64, edge: f64) -> f64 {
    let x = radius / edge;
    1.0 / (1.0 - 2.837297 * x + 4.18879 * x.powi(3) - 27.4 * x.powi(6))
}

/// One drag measurement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StokesSetup {
    /// Solid radius r_S.
    pub radius: f64,
    /// Edge of the periodic cube.
    pub edge: f64,
    /// Force on the solid (along x).
    pub force: f64,
    /// Fluid number density ρ.
    pub density: f64,
    /// Fluid-fluid repulsion a_LL.
    pub fluid_repulsion: f64,
    /// γ of the fluid and of the solid-fluid force.
    pub gamma: f64,
    /// k_BT.
    pub kt: f64,
    /// How a_SL is chosen.
    pub repulsion: Repulsion,
    /// The solid-fluid cutoff r_cut = slope · r_S + offset (`None`: Eq. 20, 1.249 r_S + 0.369).
    pub cutoff_rule: Option<RadiusCutoff>,
    /// Solid density over fluid density.
    pub density_ratio: f64,
    /// Time step; `None` = the solid-fluid limit 0.1 √(m r_cut / a_SL) times `inner_steps`, at
    /// most 0.02.
    pub dt: Option<f64>,
    /// Inner steps of the solid-fluid force per step (r-RESPA; 1 = one step for everything).
    pub inner_steps: u32,
    /// Time before sampling.
    pub equilibrate_time: f64,
    /// Time sampled.
    pub sample_time: f64,
    /// Blocks for the error bar.
    pub blocks: usize,
    /// Master seed.
    pub seed: u64,
}

impl StokesSetup {
    /// r_S = `radius` in a cube 6 r_cut (Eq. 20) wide, water (a_LL = 25) at ρ = 3, γ = 4.5, k_BT = 1,
    /// a_SL from Eq. 19, an aluminium-like solid (2.7), and a force of 2.
    pub fn new(radius: f64) -> Self {
        let r_cut = fits::CUTOFF_SLOPE * radius + fits::CUTOFF_OFFSET;
        Self {
            radius,
            edge: (6.0 * r_cut).ceil(),
            force: 2.0,
            density: 3.0,
            fluid_repulsion: 25.0,
            gamma: 4.5,
            kt: 1.0,
            repulsion: Repulsion::DensityFit(Default::default()),
            cutoff_rule: None,
            density_ratio: 2.7,
            dt: None,
            inner_steps: 1,
            equilibrate_time: 50.0,
            sample_time: 500.0,
            blocks: 10,
            seed: 1,
        }
    }

    /// The same setup with the solid-fluid cutoff `rule` in place of Eq. 20, in a cube 6 of its
    /// r_cut wide (rounded up).
    pub fn with_cutoff_rule(self, rule: RadiusCutoff) -> Self {
        Self { cutoff_rule: Some(rule), edge: (6.0 * rule.distance(self.radius, 0.0)).ceil(), ..self }
    }

    /// r_cut of the grain: the setup's rule, or Eq. 20 (the radius checked against the fits'
    /// range either way).
    pub fn cutoff(&self) -> Result<f64, ExperimentError> {
        let eq20 = fits::cutoff(require_positive("solid radius r_S", self.radius)?)?;
        Ok(self.cutoff_rule.map_or(eq20, |rule| rule.distance(self.radius, 0.0)))
    }
}

/// What the drag gave.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StokesOutcome {
    /// Mean velocity of the solid relative to the fluid, along the force.
    pub velocity: f64,
    /// Its standard error from the spread of block averages (10 blocks by default). Blocks
    /// shorter than the grain's velocity correlations (its own relaxation M/ζ and the box's
    /// slowest flow mode, L² / (4π² η/ρ)) are correlated, and this then underestimates it: see
    /// [`StokesOutcome::velocity_err_brownian`].
    pub velocity_err: f64,
    /// The standard error a time average over the sampled time T has once T is long against
    /// every correlation time: √(2 D / T), D = k_BT U / F the grain's diffusion coefficient by
    /// the Einstein relation (its mobility U / F measured here).
    pub velocity_err_brownian: f64,
    /// F / (6π η r_S K).
    pub velocity_stokes: f64,
    /// The Hasimoto factor K.
    pub hasimoto: f64,
    /// velocity / velocity_stokes.
    pub ratio: f64,
    /// Reynolds number ρ U (2 r_S) / η.
    pub reynolds: f64,
    /// The viscosity used.
    pub viscosity: f64,
    /// a_SL.
    pub repulsion: f64,
    /// The time step used.
    pub dt: f64,
    /// Fluid particles.
    pub fluid_particles: usize,
    /// Closest any fluid particle came to the solid's centre at a sample, over r_S (> 1: the
    /// fluid stayed out).
    pub closest_fluid: f64,
    /// Mean kinetic temperature.
    pub temperature: f64,
    /// The solid-fluid cutoff r_cut of the grain.
    pub cutoff: f64,
}

/// The measurement as a simulation: the fluid with the solid at the box centre and no fluid
/// inside its cutoff, and the a_SL used.
pub fn simulation(setup: &StokesSetup) -> Result<(Simulation, f64), ExperimentError> {
    let (radius, r_cut) = (setup.radius, setup.cutoff()?);
    let kernel =
        SolidFluidKernel::new(2, setup.density, setup.kt, setup.gamma)?.with_fluid(FLUID)?.allow_below_minimum();
    let kernel = match setup.cutoff_rule {
        Some(rule) => kernel.with_cutoff_rule(rule.slope, rule.offset)?,
        None => kernel,
    };
    let domain = Domain::periodic_cube(setup.edge)?;
    let fluid = init::random_fluid(&domain, setup.density, setup.kt, setup.seed)?;
    let centre = domain.lo() + 0.5 * domain.lengths();
    let mut particles = Particles::new(2)?;
    let solid_mass = setup.density_ratio * setup.density * 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3);
    particles.push(ParticleInit::new(SOLID, centre).radius(radius).mass(solid_mass).inertia(0.0))?;
    for (x, v) in fluid.positions().iter().zip(fluid.velocities()) {
        if domain.minimum_image(*x - centre).length() >= r_cut {
            particles.push(ParticleInit::new(FLUID, *x).velocity(*v))?;
        }
    }
    let coupling = kernel.with_solid(SOLID, radius, radius, setup.repulsion)?;
    let repulsion = coupling.repulsion(SOLID).unwrap_or(0.0);
    let dt = match setup.dt {
        Some(dt) => dt,
        None => (setup.inner_steps as f64 * coupling.stable_time_step(1.0)?).min(0.02),
    };
    let dpd =
        DpdKernel::new(2, setup.kt)?.with_pair(FLUID, FLUID, DpdPair::new(setup.fluid_repulsion, setup.gamma, 1.0)?)?;
    let (solids, fluids) = (SpeciesSet::of(&[SOLID]), SpeciesSet::of(&[FLUID]));
    let builder = Simulation::builder(particles, domain).time_step(dt).seed(setup.seed).force(PairField::new(dpd)?);
    // The stiff solid-fluid repulsion on the inner steps of r-RESPA when there are several.
    let builder = match setup.inner_steps {
        1 => builder.force(coupling.field()?),
        n => builder.inner_force(coupling.field()?).inner_steps(n),
    };
    let sim = builder.force(BalancedForce::new(Vec3::X * setup.force, solids, fluids)?).build()?;
    Ok((sim, repulsion))
}

/// Runs the drag measurement, comparing with the viscosity `viscosity`; `progress` gets the
/// fraction done and the running mean velocity.
pub fn drag(
    setup: &StokesSetup,
    viscosity: f64,
    mut progress: impl FnMut(f64, f64),
) -> Result<StokesOutcome, ExperimentError> {
    require_positive("viscosity", viscosity)?;
    let (mut sim, repulsion) = simulation(setup)?;
    let dt = sim.scheme().dt();
    sim.run((setup.equilibrate_time / dt).ceil() as u64)?;
    let every = ((0.5 / dt).ceil() as u64).max(1); // a sample every 0.5 time units
    let samples = ((setup.sample_time / dt).ceil() as u64 / every).max(setup.blocks as u64);
    let mut velocity = BlockAverage::new();
    let (mut closest, mut temperature) = (f64::INFINITY, 0.0);
    for k in 0..samples {
        sim.run(every)?;
        let p = sim.particles();
        let solid = p.index_of(0).unwrap_or(0);
        let (xs, vs) = (p.positions()[solid], p.velocities()[solid]);
        let (mut fluid_momentum, mut fluid_mass) = (Vec3::ZERO, 0.0);
        for i in 0..p.len() {
            if i != solid {
                fluid_momentum += p.masses()[i] * p.velocities()[i];
                fluid_mass += p.masses()[i];
                closest = closest.min(sim.domain().minimum_image(p.positions()[i] - xs).length());
            }
        }
        velocity.push(vs.x - fluid_momentum.x / fluid_mass);
        temperature += sim.temperature();
        if (k + 1) % (samples / 10).max(1) == 0 {
            progress((k + 1) as f64 / samples as f64, velocity.samples().iter().sum::<f64>() / velocity.len() as f64);
        }
    }
    let estimate = velocity.estimate(setup.blocks.max(2))?;
    let sampled_time = (samples * every) as f64 * dt;
    let velocity_err_brownian = (2.0 * setup.kt * (estimate.mean / setup.force).abs() / sampled_time).sqrt();
    let hasimoto = hasimoto_factor(setup.radius, setup.edge);
    let velocity_stokes = setup.force / (6.0 * std::f64::consts::PI * viscosity * setup.radius * hasimoto);
    Ok(StokesOutcome {
        velocity: estimate.mean,
        velocity_err: estimate.error,
        velocity_err_brownian,
        velocity_stokes,
        hasimoto,
        ratio: estimate.mean / velocity_stokes,
        reynolds: setup.density * estimate.mean * 2.0 * setup.radius / viscosity,
        viscosity,
        repulsion,
        dt,
        fluid_particles: sim.particles().len() - 1,
        closest_fluid: closest / setup.radius,
        temperature: temperature / samples as f64,
        cutoff: setup.cutoff()?,
    })
}
