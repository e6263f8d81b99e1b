//! Measuring the fluid-mediated mean force between two grains at rest, the table
//! [`coupling::mean_force::MeanForceCorrection`] cancels (docs/physics.md, "Grains stick").
//!
//! Two grains are held fixed (a mass of 10¹² fluid masses, no initial velocity) in a periodic
//! box of the run's fluid, their surfaces `gap` apart along x; the mean of the fluid's force on
//! them along their line of centres, (F_2 − F_1)·x̂ / 2, is sampled in blocks after an
//! equilibration. Positive pushes the grains apart.

use coupling::mean_force::{MeanForceCorrection, MeanForceTable};
use coupling::solid_fluid::{Repulsion, SolidFluidKernel};
use dpd_core::dpd::{DpdKernel, DpdPair};
use dpd_core::error::require_positive;
use dpd_core::{Domain, PairField, ParticleInit, Particles, Species, Vec3};
use integrator::observables::BlockAverage;
use integrator::Simulation;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::mixing::{fill_fluid_outside, FLUID};
use crate::units::FluidPlan;

/// Mass of a held grain, in fluid masses: it moves by less than 10⁻⁹ over a measurement.
const HELD_MASS: f64 = 1e12;
/// Fluid kept around the pair beyond the grains' shells, in DPD lengths (each side).
const MARGIN: f64 = 2.0;
/// Blocks the samples are split into for the error estimate.
const BLOCKS: usize = 8;

/// One grain of the pair: its radius and solid-fluid repulsion a_SL.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HeldGrain {
    /// Radius r_S.
    pub radius: f64,
    /// a_SL.
    pub repulsion: f64,
}

/// One measured point: the mean force at a surface gap and its standard error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MeanForcePoint {
    /// Surface gap d − r_1 − r_2.
    pub gap: f64,
    /// Mean force along the line of centres (positive: apart), DPD units.
    pub force: f64,
    /// Its standard error (block averages).
    pub error: f64,
}

/// The DPD fluid the grains are held in.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Fluid {
    /// Number density ρ.
    pub density: f64,
    /// Repulsion a.
    pub repulsion: f64,
    /// Friction γ (also the solid-fluid one).
    pub gamma: f64,
    /// k_BT.
    pub kt: f64,
}

impl From<&FluidPlan> for Fluid {
    fn from(f: &FluidPlan) -> Self {
        Self { density: f.density, repulsion: f.repulsion, gamma: f.gamma, kt: f.kt }
    }
}

/// What to measure.
#[derive(Debug, Clone, PartialEq)]
pub struct MeanForceSetup {
    /// The fluid.
    pub fluid: Fluid,
    /// The two grains.
    pub grains: [HeldGrain; 2],
    /// Equilibration before sampling, DPD time.
    pub equilibrate_time: f64,
    /// Sampling per gap, DPD time.
    pub sample_time: f64,
    /// Seed of the fluid and its noise.
    pub seed: u64,
}

/// Shell thickness r_cut − r_S (Eq. 20) of a grain.
pub fn shell(radius: f64) -> Result<f64> {
    Ok(coupling::fits::cutoff(radius)? - radius)
}

/// How far beyond the overlap of the two shells the fluid's structure still carries a mean
/// force, DPD lengths: two HDPE grains (r_S = 1.2, shells 1.34) feel −6 ± 1 at a gap of 1.4 and
/// +3 ± 1 at 1.6, nothing measurable at 1.9 (docs/physics.md).
pub const STRUCTURE_RANGE: f64 = 0.5;

/// The gap where the fluid no longer couples two grains: both shells plus
/// [`STRUCTURE_RANGE`].
pub fn coupling_range(r1: f64, r2: f64) -> Result<f64> {
    Ok(shell(r1)? + shell(r2)? + STRUCTURE_RANGE)
}

/// The mean force at each of `gaps`, with the opposite of `correction` (a table for these two
/// grains) acting between them when given: the residual then shows what the correction leaves.
pub fn measure(
    setup: &MeanForceSetup,
    gaps: &[f64],
    correction: Option<&MeanForceTable>,
) -> Result<Vec<MeanForcePoint>> {
    require_positive("calibration sample time", setup.sample_time)?;
    // Each gap is its own run with its own seed, so measuring them in parallel gives the same
    // points on any thread count.
    gaps.par_iter().enumerate().map(|(k, &gap)| measure_one(setup, gap, correction, setup.seed + k as u64)).collect()
}

/// Advances `sim` by `steps` steps one at a time. The runs of [`measure`] go side by side on the
/// pool's workers: [`Simulation::run`] would have each keep the other workers polling for its
/// own loops, in the way of their runs.
fn advance(sim: &mut Simulation, steps: u64) -> Result<()> {
    (0..steps).try_for_each(|_| sim.advance())?;
    Ok(())
}

fn measure_one(
    setup: &MeanForceSetup,
    gap: f64,
    correction: Option<&MeanForceTable>,
    seed: u64,
) -> Result<MeanForcePoint> {
    let solids = [Species(1), Species(2)];
    let [g1, g2] = setup.grains;
    let cutoffs = [coupling::fits::cutoff(g1.radius)?, coupling::fits::cutoff(g2.radius)?];
    let distance = g1.radius + g2.radius + gap;
    // With a correction acting between the grains, minimum image needs every edge at least
    // twice its reach.
    let reach = correction.map_or(0.0, |t| 2.0 * (g1.radius + g2.radius + t.range()) + 1e-6);
    let across = (2.0 * cutoffs[0].max(cutoffs[1]) + 2.0 * MARGIN).max(reach);
    let along = (cutoffs[0] + cutoffs[1] + distance + 2.0 * MARGIN).max(reach);
    let domain = Domain::periodic(Vec3::new(along, across, across))?;
    let centre = 0.5 * domain.lengths();
    let centres = [centre - 0.5 * distance * Vec3::X, centre + 0.5 * distance * Vec3::X];
    let f = &setup.fluid;
    let mut particles = Particles::new(3)?;
    for (k, g) in setup.grains.iter().enumerate() {
        particles.push(ParticleInit::new(solids[k], centres[k]).radius(g.radius).mass(HELD_MASS).inertia(0.0))?;
    }
    fill_fluid_outside(&mut particles, &domain, &centres, &cutoffs, f.density, f.kt, seed)?;
    let mut coupling = SolidFluidKernel::new(3, f.density, f.kt, f.gamma)?.with_fluid(FLUID)?.allow_below_minimum();
    for (k, g) in setup.grains.iter().enumerate() {
        coupling = coupling.with_solid(solids[k], g.radius, g.radius, Repulsion::Value(g.repulsion))?;
    }
    let dpd = DpdKernel::new(3, f.kt)?.with_pair(FLUID, FLUID, DpdPair::new(f.repulsion, f.gamma, 1.0)?)?;
    let mut builder = Simulation::builder(particles, domain)
        .time_step_at_most(0.02)
        .seed(seed)
        .force(PairField::new(dpd)?)
        .force(coupling.field()?);
    if let Some(table) = correction {
        let kernel =
            MeanForceCorrection::new(3)?.with_table(solids[0], solids[1], table.clone(), (g1.radius, g2.radius))?;
        builder = builder.force(PairField::new(kernel)?.named("mean-force correction"));
    }
    let mut sim = builder.build()?;
    let dt = sim.scheme().dt();
    advance(&mut sim, (setup.equilibrate_time / dt).ceil() as u64)?;
    let steps = ((setup.sample_time / dt).ceil() as u64).max(BLOCKS as u64);
    let per_block = steps / BLOCKS as u64;
    let mut blocks = BlockAverage::new();
    for _ in 0..BLOCKS {
        let mut sum = 0.0;
        for _ in 0..per_block {
            advance(&mut sim, 1)?;
            let p = sim.particles();
            let (i, j) = (p.index_of(0).unwrap_or(0), p.index_of(1).unwrap_or(1));
            sum += 0.5 * (p.forces()[j].x - p.forces()[i].x);
        }
        blocks.push(sum / per_block as f64);
    }
    let estimate = blocks.estimate(BLOCKS)?;
    Ok(MeanForcePoint { gap, force: estimate.mean, error: estimate.error })
}

/// Gaps 0, step, 2 step, ... below the coupling range of radii `r1`, `r2`, and the range itself
/// (where the table is 0 by construction).
pub fn gaps(r1: f64, r2: f64, step: f64) -> Result<(Vec<f64>, f64)> {
    let step = require_positive("mean_force.gap_step", step)?;
    let range = coupling_range(r1, r2)?;
    let count = (range / step).ceil() as usize;
    Ok(((0..count).map(|k| k as f64 * step).filter(|&g| g < range).collect(), range))
}

/// The table of measured `points` closed by a zero at `range`.
pub fn table(points: &[MeanForcePoint], range: f64, radii: (f64, f64)) -> Result<MeanForceTable> {
    let mut gaps: Vec<f64> = points.iter().map(|p| p.gap).collect();
    let mut forces: Vec<f64> = points.iter().map(|p| p.force).collect();
    gaps.push(range);
    forces.push(0.0);
    Ok(MeanForceTable::new(gaps, forces, radii)?)
}

/// The measured mean force between grains of two solid species of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PairCalibration {
    /// The two species (0-based scenario indices, first ≤ second).
    pub species: (usize, usize),
    /// The radii measured (each species' typical grain).
    pub radii: (f64, f64),
    /// The gap where the table ends (0 there).
    pub range: f64,
    /// The measured points.
    pub points: Vec<MeanForcePoint>,
}

impl PairCalibration {
    /// Its table.
    pub fn table(&self) -> Result<MeanForceTable> {
        table(&self.points, self.range, self.radii)
    }
}

/// Measures every pair of solid species of `plan` at their typical radii, calling `progress`
/// with (pairs done, pairs) after each.
pub fn calibrate(
    plan: &crate::units::Plan,
    settings: &crate::scenario::MeanForceSettings,
    seed: u64,
    mut progress: impl FnMut(usize, usize),
) -> Result<Vec<PairCalibration>> {
    let n = plan.solids.len();
    let total = n * (n + 1) / 2;
    let mut out = Vec::with_capacity(total);
    for a in 0..n {
        for b in a..n {
            let (sa, sb) = (&plan.solids[a], &plan.solids[b]);
            let radii = (sa.typical_radius, sb.typical_radius);
            let (gaps, range) = gaps(radii.0, radii.1, settings.gap_step)?;
            let setup = MeanForceSetup {
                fluid: Fluid::from(&plan.fluid),
                grains: [
                    HeldGrain { radius: radii.0, repulsion: sa.repulsion },
                    HeldGrain { radius: radii.1, repulsion: sb.repulsion },
                ],
                equilibrate_time: settings.equilibrate_time,
                sample_time: settings.sample_time,
                seed: seed.wrapping_add(1000 * (a * n + b) as u64),
            };
            let points = measure(&setup, &gaps, None)?;
            out.push(PairCalibration { species: (a, b), radii, range, points });
            progress(out.len(), total);
        }
    }
    Ok(out)
}
