//! The DPD fluid's shear viscosity from periodic Poiseuille flow (Backer et al., J. Chem. Phys.
//! 122, 154503, 2005): a body force +g along x in the lower half of the box (in z) and −g in the
//! upper half drives two opposite parabolic profiles, v(z) = (ρg / 2η) z (L/2 − z) in the lower
//! half; a least-squares fit of that shape gives η.

use dpd_core::dpd::{DpdKernel, DpdPair};
use dpd_core::{init, Domain, PairField, PoiseuilleForce, SpeciesSet, Vec3};
use integrator::observables::{BlockAverage, VelocityProfile};
use integrator::Simulation;

use super::ExperimentError;

/// The measurement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoiseuilleSetup {
    /// Number density ρ.
    pub density: f64,
    /// Conservative repulsion a.
    pub repulsion: f64,
    /// Friction γ.
    pub gamma: f64,
    /// Temperature k_BT.
    pub kt: f64,
    /// Time step.
    pub dt: f64,
    /// Box edges; the flow is along x, the profile across z.
    pub edges: Vec3,
    /// Body-force acceleration g.
    pub acceleration: f64,
    /// Steps before sampling.
    pub equilibrate: u64,
    /// Steps sampled.
    pub steps: u64,
    /// Sample the profile every this many steps.
    pub sample_every: u64,
    /// Blocks for the error bar (η is fitted per block).
    pub blocks: usize,
    /// Slabs of the profile.
    pub bins: usize,
    /// Master seed.
    pub seed: u64,
    /// The viscosity the flow starts from (its parabola, so the run need not wait for the
    /// momentum to diffuse across the box from rest).
    pub viscosity_guess: f64,
}

impl Default for PoiseuilleSetup {
    /// Water at ρ = 3 (a = 25, γ = 4.5, k_BT = 1), Δt = 0.02, box 10 × 10 × 20, g = 0.01,
    /// 3,000 + 20,000 steps.
    fn default() -> Self {
        Self {
            density: 3.0,
            repulsion: 25.0,
            gamma: 4.5,
            kt: 1.0,
            dt: 0.02,
            edges: Vec3::new(10.0, 10.0, 20.0),
            acceleration: 0.01,
            equilibrate: 3000,
            steps: 20_000,
            sample_every: 10,
            blocks: 5,
            bins: 20,
            seed: 1,
            viscosity_guess: 0.85,
        }
    }
}

/// What the flow gave.
#[derive(Debug, Clone, PartialEq)]
pub struct ViscosityOutcome {
    /// Shear viscosity η (mean over blocks).
    pub viscosity: f64,
    /// Its standard error.
    pub viscosity_err: f64,
    /// R² of the parabola fitted to the whole run's profile.
    pub r_squared: f64,
    /// Mean kinetic temperature during sampling.
    pub temperature: f64,
    /// Largest fitted flow speed, at z = L/4.
    pub peak_velocity: f64,
    /// Reynolds number ρ v_peak (L/2) / η.
    pub reynolds: f64,
    /// (z, ⟨v_x⟩) per slab over the whole run.
    pub profile: Vec<(f64, f64)>,
}

/// Slabs within this distance of a plane where the force flips are left out of the fit (one
/// DPD cutoff).
pub const FLIP_EXCLUSION: f64 = 1.0;

/// The profile's shape: z(L/2 − z) in the lower half, −(z − L/2)(L − z) in the upper (z from the
/// box's lower face).
fn shape(z: f64, length: f64) -> f64 {
    let half = 0.5 * length;
    if z < half {
        z * (half - z)
    } else {
        -(z - half) * (length - z)
    }
}

/// Least-squares amplitude A of v = A · shape and the fit's R², over the slabs farther than one
/// cutoff from the planes where the force flips (there the stress, which has the range of the
/// pair force, cannot follow the step in the force).
fn fit(profile: &[(f64, f64)], lo: f64, length: f64) -> (f64, f64) {
    let away = |z: f64| {
        let u = (z - lo).rem_euclid(0.5 * length);
        u > FLIP_EXCLUSION && u < 0.5 * length - FLIP_EXCLUSION
    };
    let profile: Vec<(f64, f64)> = profile.iter().copied().filter(|&(z, _)| away(z)).collect();
    let (mut vf, mut ff) = (0.0, 0.0);
    for &(z, v) in &profile {
        let f = shape(z - lo, length);
        vf += v * f;
        ff += f * f;
    }
    let amplitude = vf / ff;
    let mean = profile.iter().map(|p| p.1).sum::<f64>() / profile.len() as f64;
    let residual: f64 = profile.iter().map(|&(z, v)| (v - amplitude * shape(z - lo, length)).powi(2)).sum();
    let total: f64 = profile.iter().map(|&(_, v)| (v - mean).powi(2)).sum();
    (amplitude, 1.0 - residual / total)
}

/// Runs the flow and fits the viscosity.
pub fn poiseuille(setup: &PoiseuilleSetup) -> Result<ViscosityOutcome, ExperimentError> {
    let domain = Domain::periodic(setup.edges)?;
    let mut particles = init::random_fluid(&domain, setup.density, setup.kt, setup.seed)?;
    let (lo, length) = (domain.lo().z, domain.lengths().z);
    let guess = setup.density * setup.acceleration
        / (2.0 * dpd_core::error::require_positive("viscosity guess", setup.viscosity_guess)?);
    for (x, v) in particles.positions().to_vec().iter().zip(particles.velocities_mut()) {
        v.x += guess * shape(x.z - lo, length);
    }
    let fluid = SpeciesSet::ALL;
    let dpd = DpdKernel::fluid(DpdPair::new(setup.repulsion, setup.gamma, 1.0)?, setup.kt)?;
    let mut sim = Simulation::builder(particles, domain.clone())
        .time_step(setup.dt)
        .seed(setup.seed)
        .force(PairField::new(dpd)?)
        .force(PoiseuilleForce::new(setup.acceleration, 0, 2, fluid)?)
        .build()?;
    sim.run(setup.equilibrate)?;
    let every = setup.sample_every.max(1);
    let samples = (setup.steps / every).max(1);
    let per_block = (samples / setup.blocks.max(2) as u64).max(1);
    let mut whole = VelocityProfile::new(0, 2, setup.bins)?;
    let mut block = VelocityProfile::new(0, 2, setup.bins)?;
    let mut viscosities = BlockAverage::new();
    let mut temperature = 0.0;
    for k in 1..=samples {
        sim.run(every)?;
        whole.sample(sim.particles(), &domain, fluid);
        block.sample(sim.particles(), &domain, fluid);
        temperature += sim.temperature();
        if k % per_block == 0 {
            let (amplitude, _) = fit(&block.profile(&domain), lo, length);
            viscosities.push(setup.density * setup.acceleration / (2.0 * amplitude));
            block = VelocityProfile::new(0, 2, setup.bins)?;
        }
    }
    let profile = whole.profile(&domain);
    let (amplitude, r_squared) = fit(&profile, lo, length);
    let estimate = viscosities.estimate(viscosities.len())?;
    let peak_velocity = amplitude * (0.25 * length).powi(2);
    Ok(ViscosityOutcome {
        viscosity: estimate.mean,
        viscosity_err: estimate.error,
        r_squared,
        temperature: temperature / samples as f64,
        peak_velocity,
        reynolds: setup.density * peak_velocity * 0.5 * length / estimate.mean,
        profile,
    })
}
