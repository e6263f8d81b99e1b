//! Bad input gets a typed error naming what is wrong, never a panic.

use dpdem::prelude::*;

fn dpd() -> PairField<DpdKernel> {
    PairField::new(DpdKernel::fluid(DpdPair::new(25.0, 4.5, 1.0).unwrap(), 1.0).unwrap()).unwrap()
}

fn out_of_range(e: &CoreError) -> &'static str {
    match e {
        CoreError::OutOfRange { field, .. } => field,
        other => panic!("expected OutOfRange, got {other:?}"),
    }
}

#[test]
fn non_positive_density() {
    let domain = Domain::periodic_cube(5.0).unwrap();
    for density in [0.0, -3.0, f64::NAN] {
        let e = init::random_fluid(&domain, density, 1.0, 1).unwrap_err();
        assert_eq!(out_of_range(&e), "density");
        assert!(e.to_string().contains("density"));
    }
    assert_eq!(out_of_range(&dpdem::core::dpd::ethanol_repulsion(0.0, 1.0).unwrap_err()), "density");
}

#[test]
fn box_smaller_than_two_cutoffs() {
    let domain = Domain::periodic(Vec3::new(6.0, 6.0, 1.8)).unwrap();
    let particles = init::random_fluid(&domain, 3.0, 1.0, 1).unwrap();
    let e = Simulation::builder(particles, domain).time_step(0.01).seed(1).force(dpd()).build().err().unwrap();
    assert!(matches!(e, SimError::Core(CoreError::BoxTooSmall { axis: 'z', .. })), "{e}");
    assert!(e.to_string().contains("along z"));
}

#[test]
fn negative_gamma_and_kt() {
    assert_eq!(out_of_range(&DpdPair::new(25.0, -0.1, 1.0).unwrap_err()), "gamma");
    assert_eq!(out_of_range(&DpdKernel::new(1, -1.0).unwrap_err()), "kT");
    assert_eq!(out_of_range(&DpdPair::new(25.0, 4.5, 0.0).unwrap_err()), "cutoff");
    let domain = Domain::periodic_cube(5.0).unwrap();
    assert_eq!(out_of_range(&init::random_fluid(&domain, 3.0, -1.0, 1).unwrap_err()), "kT");
}

#[test]
fn non_positive_time_step() {
    for dt in [0.0, -0.01, f64::INFINITY] {
        let domain = Domain::periodic_cube(5.0).unwrap();
        let particles = init::random_fluid(&domain, 3.0, 1.0, 1).unwrap();
        let e = Simulation::builder(particles, domain).time_step(dt).seed(1).force(dpd()).build().err().unwrap();
        assert!(matches!(e, SimError::Core(CoreError::OutOfRange { field: "dt", .. })), "{e}");
    }
    let domain = Domain::periodic_cube(5.0).unwrap();
    let particles = init::random_fluid(&domain, 3.0, 1.0, 1).unwrap();
    let e = Simulation::builder(particles, domain).seed(1).force(dpd()).build().err().unwrap();
    assert!(matches!(e, SimError::Missing { setting: "time_step" }));
}

#[test]
fn unknown_species() {
    let mut particles = Particles::new(2).unwrap();
    assert!(matches!(
        particles.push(ParticleInit::new(Species(2), Vec3::ZERO)),
        Err(CoreError::UnknownSpecies { species: 2, count: 2, .. })
    ));
    assert!(matches!(
        DpdKernel::new(1, 1.0).unwrap().with_pair(Species(0), Species(3), DpdPair::new(1.0, 1.0, 1.0).unwrap()),
        Err(CoreError::UnknownSpecies { species: 3, .. })
    ));
    // A two-species system handed to a one-species force field.
    let domain = Domain::periodic_cube(5.0).unwrap();
    particles.push(ParticleInit::new(Species(1), Vec3::splat(1.0))).unwrap();
    let e = Simulation::builder(particles, domain).time_step(0.01).seed(1).force(dpd()).build().err().unwrap();
    assert!(matches!(e, SimError::Core(CoreError::UnknownSpecies { species: 1, count: 1, .. })), "{e}");
}

#[test]
fn nan_in_a_particle_state() {
    let domain = Domain::periodic_cube(5.0).unwrap();
    let mut particles = init::random_fluid(&domain, 3.0, 1.0, 1).unwrap();
    let id = particles.ids()[10];
    particles.velocities_mut()[10].z = f64::NAN;
    let e = Simulation::builder(particles, domain).time_step(0.01).seed(1).force(dpd()).build().err().unwrap();
    assert!(matches!(e, SimError::Core(CoreError::NonFinite { field: "velocity", id: i, .. }) if i == id), "{e}");
}

#[test]
fn a_blown_up_run_names_step_and_particle() {
    // a = 1e308 overflows the velocities to infinity within a few steps.
    let domain = Domain::periodic_cube(5.0).unwrap();
    let particles = init::random_fluid(&domain, 3.0, 1.0, 1).unwrap();
    let wild = PairField::new(DpdKernel::fluid(DpdPair::new(1e308, 0.0, 1.0).unwrap(), 1.0).unwrap()).unwrap();
    let mut sim = Simulation::builder(particles, domain).time_step(1.0).seed(1).force(wild).build().unwrap();
    let e = sim.run(50).unwrap_err();
    assert!(matches!(e, SimError::BlowUp { step: 1..=50, .. }), "{e}");
    assert!(e.to_string().contains("particle id"));
}
