//! The force fields of each stage, built from a [`Plan`]: the DPD fluid, the solid-fluid
//! coupling, DEM contacts between grains and with the walls, the fluid's walls and gravity.
//!
//! Species: 0 is the fluid, 1..=n the scenario's solids in order, n + 1 the walls.

use coupling::{FluidWall, MeanForceCorrection, Repulsion, SolidFluidKernel};
use dem_contact::{ContactLaw, DemKernel};
use dpd_core::dpd::{DpdKernel, DpdPair};
use dpd_core::{
    Domain, ForceField, Gravity, PairField, Particles, Plane, PlaneWalls, Reflection, Species, SpeciesSet, Vec3,
};
use integrator::Simulation;

use crate::calibration::PairCalibration;
use crate::error::Result;
use crate::mixing::FLUID;
use crate::scenario::Scenario;
use crate::units::Plan;

/// Which stage a simulation is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Fluid relaxation: every force of settling but gravity.
    Relax,
    /// The coupled settling run under gravity.
    Settle,
    /// DEM alone, the fluid removed, full weight.
    Dry,
}

/// Species of solid k (0-based scenario index).
pub fn solid_species(k: usize) -> Species {
    Species(k as u16 + 1)
}

/// The walls' species.
pub fn wall_species(scenario: &Scenario) -> Species {
    Species(scenario.solids.len() as u16 + 1)
}

/// Every solid species.
pub fn solids(scenario: &Scenario) -> SpeciesSet {
    let list: Vec<Species> = (0..scenario.solids.len()).map(solid_species).collect();
    SpeciesSet::of(&list)
}

/// The DEM kernel: k_n of the plan for each pair; e_n and μ the mean of the two species' (a
/// species' own against the walls).
pub fn dem_kernel(scenario: &Scenario, plan: &Plan) -> Result<DemKernel> {
    let species_count = scenario.solids.len() as u16 + 2;
    let wall = wall_species(scenario);
    let mut kernel = DemKernel::new(species_count)?
        .with_wall(wall)?
        .with_min_steps_per_contact(scenario.time_step.steps_per_contact)?;
    for (k, s) in plan.solids.iter().enumerate() {
        kernel = kernel.with_grains(solid_species(k), s.mass_density, s.radius_range.0, s.radius_range.1)?;
    }
    for (a, sa) in plan.solids.iter().enumerate() {
        let wall_law = ContactLaw::new(plan.wall_stiffness[a], sa.restitution, sa.friction)?;
        kernel = kernel.with_law(solid_species(a), wall, wall_law)?;
        for (b, sb) in plan.solids.iter().enumerate().skip(a) {
            let law = ContactLaw::new(
                plan.stiffness[a][b],
                0.5 * (sa.restitution + sb.restitution),
                0.5 * (sa.friction + sb.friction),
            )?;
            kernel = kernel.with_law(solid_species(a), solid_species(b), law)?;
        }
    }
    Ok(kernel)
}

/// How far inside the fluid's walls the grains' walls stand while there is fluid: the largest
/// r_cut − r_S (Eq. 20) of any grain. A grain touching its wall then keeps its whole exclusion
/// zone inside the fluid; were the zone cut by the wall, the fluid would push on it from one
/// side only and press it onto the wall with about the fluid's pressure times the cut area
/// (hundreds of times its weight for the seed's grains), and chains of grains would hang
/// from the ceiling.
pub fn wall_clearance(plan: &Plan) -> Result<f64> {
    let r_max = plan.solids.iter().map(|s| s.radius_range.1).fold(0.0, f64::max);
    crate::calibration::shell(r_max)
}

/// The planes bounding the grains, `clearance` inside the box's faces: floor and ceiling, and
/// the four sides with side walls.
fn planes(scenario: &Scenario, domain: &Domain, clearance: f64) -> Result<Vec<Plane>> {
    let hi = domain.hi();
    let mut planes = vec![Plane::floor(clearance)?, Plane::ceiling(hi.z - clearance)?];
    if scenario.container.side_walls {
        for axis in 0..2 {
            let normal = Vec3::from_array([0, 1, 2].map(|a| if a == axis { 1.0 } else { 0.0 }));
            planes.push(Plane::new(clearance * normal, normal)?);
            planes.push(Plane::new(hi - clearance * normal, -normal)?);
        }
    }
    Ok(planes)
}

/// The correction of the fluid-mediated mean force between grains from `calibration`, or None
/// without tables.
pub fn mean_force_correction(
    scenario: &Scenario,
    plan: &Plan,
    calibration: &[PairCalibration],
) -> Result<Option<MeanForceCorrection>> {
    if calibration.is_empty() {
        return Ok(None);
    }
    let mut kernel = MeanForceCorrection::new(scenario.solids.len() as u16 + 2)?;
    for c in calibration {
        let (a, b) = c.species;
        let largest = (plan.solids[a].radius_range.1, plan.solids[b].radius_range.1);
        kernel = kernel.with_table(solid_species(a), solid_species(b), c.table()?, largest)?;
    }
    Ok(Some(kernel))
}

/// A simulation of `stage` over `particles` (fluid and grains for relaxation and settling,
/// grains only for drying), starting its step count at `start_step`; `calibration` holds the
/// mean-force tables cancelled while there is fluid (none: no correction).
pub fn simulation(
    scenario: &Scenario,
    plan: &Plan,
    calibration: &[PairCalibration],
    particles: Particles,
    domain: Domain,
    stage: Stage,
    start_step: u64,
) -> Result<Simulation> {
    // Later stages start from states with real contacts (a bed, a checkpoint): only an absurd
    // overlap is refused there; mixing guarantees none at the first build.
    let allowed_overlap = if stage == Stage::Relax { dpd_core::wall::INITIAL_OVERLAP } else { 0.5 };
    let dem = dem_kernel(scenario, plan)?.with_max_initial_overlap(allowed_overlap)?;
    let wall = wall_species(scenario);
    let grains = solids(scenario);
    let clearance = if stage == Stage::Dry { 0.0 } else { wall_clearance(plan)? };
    let walls = PlaneWalls::new(dem.clone(), wall, planes(scenario, &domain, clearance)?)?
        .with_max_initial_overlap(allowed_overlap)?;
    let mut builder = Simulation::builder(particles, domain)
        .seed(scenario.seed)
        .start_step(start_step)
        .reflect_at_closed_faces(Reflection::BounceBack);
    let g = -plan.gravity * Vec3::Z;
    if stage == Stage::Dry {
        // No fluid: the DEM limit alone sets the step.
        return Ok(builder
            .time_step_at_most(f64::INFINITY)
            .force(PairField::new(dem)?.named("DEM contacts"))
            .force(walls)
            .force(Gravity::new(g, grains)?)
            .build()?);
    }
    // Every field in its order of evaluation, marked where it acts on the grains: those run on
    // the inner steps of r-RESPA when there are several.
    let mut fields: Vec<(Box<dyn ForceField>, bool)> =
        vec![(Box::new(PairField::new(dem)?.named("DEM contacts")), true), (Box::new(walls), true)];
    let fluid = &plan.fluid;
    let species_count = scenario.solids.len() as u16 + 2;
    let dpd = DpdKernel::new(species_count, fluid.kt)?.with_pair(
        FLUID,
        FLUID,
        DpdPair::new(fluid.repulsion, fluid.gamma, 1.0)?,
    )?;
    let mut coupling = SolidFluidKernel::new(species_count, fluid.density, fluid.kt, fluid.gamma)?
        .with_fluid(FLUID)?
        .allow_below_minimum();
    for (k, s) in plan.solids.iter().enumerate() {
        coupling =
            coupling.with_solid(solid_species(k), s.radius_range.0, s.radius_range.1, Repulsion::Value(s.repulsion))?;
    }
    let fluids = SpeciesSet::of(&[FLUID]);
    fields.push((Box::new(PairField::new(dpd)?.named("DPD fluid")), false));
    fields.push((Box::new(coupling.field()?.named("solid-fluid")), true));
    fields.push((Box::new(FluidWall::new(2, fluids, fluid.repulsion, fluid.density, 1.0)?), false));
    if scenario.container.side_walls {
        for axis in 0..2 {
            fields.push((Box::new(FluidWall::new(axis, fluids, fluid.repulsion, fluid.density, 1.0)?), false));
        }
    }
    if let Some(correction) = mean_force_correction(scenario, plan, calibration)? {
        fields.push((Box::new(PairField::new(correction)?.named("mean-force correction")), true));
    }
    if stage == Stage::Settle {
        let gravity = if scenario.gravity.on_fluid {
            Gravity::new(g, SpeciesSet::ALL)?
        } else {
            Gravity::new(g, grains)?.with_buoyancy(fluid.density)?
        };
        fields.push((Box::new(gravity), true));
    }
    let inner_steps = scenario.time_step.inner_steps;
    builder = builder.time_step_at_most(scenario.time_step.fluid).inner_steps(inner_steps);
    for (field, on_grains) in fields {
        builder =
            if on_grains && inner_steps > 1 { builder.boxed_inner_force(field) } else { builder.boxed_force(field) };
    }
    Ok(builder.build()?)
}

/// Copies the DEM contact histories (grain pairs and grain-wall) of `from` into `to`, so a
/// stage change or a restart keeps every contact's tangential spring.
pub fn carry_history(from: &Simulation, to: &mut Simulation) {
    if let Some((_, entries)) = from.field::<PairField<DemKernel>>().map(|f| f.history()) {
        let step = to.field_step::<PairField<DemKernel>>();
        if let (Some(field), Some(step)) = (to.field_mut::<PairField<DemKernel>>(), step) {
            field.restore_history(step, &entries);
        }
    }
    if let Some((_, entries)) = from.field::<PlaneWalls<DemKernel>>().map(|f| f.history()) {
        let step = to.field_step::<PlaneWalls<DemKernel>>();
        if let (Some(field), Some(step)) = (to.field_mut::<PlaneWalls<DemKernel>>(), step) {
            field.restore_history(step, &entries);
        }
    }
}
