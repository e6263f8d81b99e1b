//! Solids in a DPD fluid: the drag on a grain (reduced version of `examples/stokes.rs`), no fluid
//! inside a grain, the time step chosen from the stiffest law, and typed errors for bad setups.

use dpdem::core::{Boundary, Plane, PlaneWalls};
use dpdem::coupling::{Repulsion, SolidFluidKernel};
use dpdem::dem::{ContactLaw, DemKernel};
use dpdem::prelude::*;
use dpdem::validation::stokes::{drag, StokesSetup};

#[test]
fn grain_drifts_along_the_force_and_keeps_the_fluid_out() {
    // r_S = 2 in a 14³ box, F = 20 (U ≈ 0.3, Re ≈ 4), 24 time units sampled. Too short and too
    // small a box for the Stokes comparison itself (that is `examples/stokes.rs`, figures in
    // docs/validation.md); what must hold regardless: the fluid stays outside the grain, and the
    // periodic images make the grain slower than Stokes' free-space velocity F / (6π η r_S).
    let setup = StokesSetup {
        edge: 14.0,
        force: 20.0,
        equilibrate_time: 8.0,
        sample_time: 24.0,
        blocks: 6,
        ..StokesSetup::new(2.0)
    };
    let eta = 0.867;
    let free_space = setup.force / (6.0 * std::f64::consts::PI * eta * setup.radius);
    let plain = drag(&setup, eta, |_, _| {}).unwrap();
    // The same with the solid-fluid force on 3 inner steps (r-RESPA) and the fluid at 3 times
    // the step: the same drag within the Brownian scatter of the two runs.
    let respa = drag(&StokesSetup { inner_steps: 3, ..setup }, eta, |_, _| {}).unwrap();
    assert!((respa.dt - 3.0 * plain.dt).abs() < 1e-12);
    for o in [&plain, &respa] {
        assert!(o.closest_fluid > 1.0, "a fluid particle came within {} r_S", o.closest_fluid);
        assert!(o.velocity > 5.0 * o.velocity_err && o.velocity < free_space, "{o:?}");
        assert!((o.temperature - 1.0).abs() < 0.05, "{o:?}");
    }
    let scatter = plain.velocity_err.hypot(respa.velocity_err);
    assert!((respa.velocity - plain.velocity).abs() < 4.0 * scatter, "{respa:?} against {plain:?}");
}

fn grains_and_fluid(width: f64) -> (Particles, Domain) {
    let domain = Domain::new(
        Vec3::ZERO,
        Vec3::new(width, width, 20.0),
        [Boundary::Periodic, Boundary::Periodic, Boundary::Closed],
    )
    .unwrap();
    let fluid = init::random_fluid(&domain, 3.0, 1.0, 5).unwrap();
    let mut p = Particles::new(3).unwrap();
    let solid = Vec3::new(0.5 * width, 0.5 * width, 10.0);
    p.push(ParticleInit::new(Species(1), solid).radius(3.0).mass(600.0)).unwrap();
    for (x, v) in fluid.positions().iter().zip(fluid.velocities()) {
        if (*x - solid).length() > 4.2 {
            p.push(ParticleInit::new(Species(0), *x).velocity(*v)).unwrap();
        }
    }
    (p, domain)
}

/// The error a simulation of `p` with `field` and time step `dt` is refused with.
fn refused(p: Particles, domain: Domain, dt: f64, field: impl ForceField) -> SimError {
    Simulation::builder(p, domain).time_step(dt).seed(1).force(field).build().err().expect("the setup was accepted")
}

fn coupling(a: f64) -> SolidFluidKernel {
    SolidFluidKernel::new(3, 3.0, 1.0, 4.5)
        .unwrap()
        .with_fluid(Species(0))
        .unwrap()
        .with_solid(Species(1), 2.0, 4.5, Repulsion::Value(a))
        .unwrap()
}

fn dem() -> DemKernel {
    DemKernel::new(3)
        .unwrap()
        .with_grains(Species(1), 1.8, 2.0, 4.5)
        .unwrap()
        .with_wall(Species(2))
        .unwrap()
        .with_law_for_all(ContactLaw::new(1.0e5, 0.5, 0.3).unwrap())
        .unwrap()
}

#[test]
fn time_step_is_the_smallest_limit() {
    // 20 wide: the DEM list reaches twice the largest grain radius (4.5) plus the skin.
    let (p, domain) = grains_and_fluid(20.0);
    let walls = PlaneWalls::new(dem(), Species(2), vec![Plane::floor(0.0).unwrap()]).unwrap();
    let sim = Simulation::builder(p, domain)
        .time_step_at_most(0.04)
        .seed(1)
        .force(coupling(4000.0).field().unwrap())
        .force(PairField::new(dem()).unwrap())
        .force(walls)
        .build()
        .unwrap();
    // The DEM pair field and its walls share one kernel, so its limit is listed once.
    let limits = sim.time_step_limits();
    assert_eq!(limits.len(), 2, "{limits:?}");
    assert_eq!(limits.iter().filter(|l| l.reason.contains("DEM contacts")).count(), 1, "{limits:?}");
    let solid_fluid = limits.iter().find(|l| l.reason.contains("solid-fluid")).unwrap();
    // 0.1 √(m r_cut / a_SL) with r_cut(2) = 2.867: 2.68e-3.
    assert!((solid_fluid.dt - 0.1 * (2.867f64 / 4000.0).sqrt()).abs() < 1e-12);
    let smallest = limits.iter().map(|l| l.dt).fold(0.04, f64::min);
    assert_eq!(sim.scheme().dt(), smallest);
    // A fixed step above a limit is refused, naming the law.
    let (p, domain) = grains_and_fluid(16.0);
    let e = refused(p, domain, 0.01, coupling(4000.0).field().unwrap());
    assert!(
        matches!(e, SimError::Core(CoreError::TimeStepTooLarge { .. })) && e.to_string().contains("solid-fluid"),
        "{e}"
    );
}

#[test]
fn bad_coupled_setups_are_typed_errors() {
    // A periodic axis shorter than twice the largest r_cut (5.99 for r_S = 4.5) plus the skin.
    let (p, domain) = grains_and_fluid(11.0);
    let e = refused(p, domain, 1e-3, coupling(4000.0).field().unwrap());
    assert!(matches!(e, SimError::Core(CoreError::BoxTooSmall { axis: 'x', .. })), "{e}");
    // A solid pressed into a wall.
    let (mut p, domain) = grains_and_fluid(16.0);
    p.positions_mut()[0].z = 2.5;
    let walls = PlaneWalls::new(dem(), Species(2), vec![Plane::floor(0.0).unwrap()]).unwrap();
    let e = refused(p, domain, 1e-4, walls);
    assert!(matches!(e, SimError::Core(CoreError::InitialOverlap { a: 0, .. })), "{e}");
    // A fluid particle with a radius, and a solid outside its declared radius range.
    let (mut p, domain) = grains_and_fluid(16.0);
    let mut q = Particles::new(3).unwrap();
    q.push(ParticleInit::new(Species(1), Vec3::new(8.0, 8.0, 10.0)).radius(5.0).mass(600.0)).unwrap();
    let e = refused(q, domain.clone(), 1e-4, coupling(4000.0).field().unwrap());
    assert!(matches!(e, SimError::Core(CoreError::GrainRadius { .. })), "{e}");
    p.push(ParticleInit::new(Species(0), Vec3::new(1.0, 1.0, 1.0)).radius(0.5)).unwrap();
    let e = refused(p, domain, 1e-4, coupling(4000.0).field().unwrap());
    assert!(e.to_string().contains("fluid particle radius"), "{e}");
}
