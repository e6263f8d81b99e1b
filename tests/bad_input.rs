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

mod dem {
    use super::out_of_range;
    use dpdem::core::{Boundary, Plane, PlaneWalls};
    use dpdem::dem::{ContactLaw, DemKernel};
    use dpdem::prelude::*;

    fn kernel() -> DemKernel {
        DemKernel::new(2)
            .unwrap()
            .with_grains(Species(0), 1.0, 2.0, 4.5)
            .unwrap()
            .with_wall(Species(1))
            .unwrap()
            .with_law_for_all(ContactLaw::new(1.0e5, 0.5, 0.3).unwrap())
            .unwrap()
    }

    /// Two grains of radius 2 at distance `dist`, in a closed box.
    fn two_grains(dist: f64, radius: f64) -> (Particles, Domain) {
        let mut p = Particles::new(1).unwrap();
        let m = dpdem::dem::spring_dashpot::sphere_mass(2.0, 1.0).unwrap();
        p.push(ParticleInit::new(Species(0), Vec3::splat(20.0)).radius(radius).mass(m)).unwrap();
        p.push(ParticleInit::new(Species(0), Vec3::new(20.0 + dist, 20.0, 20.0)).radius(2.0).mass(m)).unwrap();
        (p, Domain::new(Vec3::ZERO, Vec3::splat(40.0), [Boundary::Closed; 3]).unwrap())
    }

    fn build(p: Particles, domain: Domain, dt: f64, kernel: DemKernel) -> Result<Simulation, SimError> {
        Simulation::builder(p, domain).time_step(dt).seed(1).force(PairField::new(kernel).unwrap()).build()
    }

    #[test]
    fn contact_law_parameters_out_of_range() {
        for e in [0.0, -0.2, 1.01, f64::NAN] {
            assert_eq!(out_of_range(&ContactLaw::new(1.0e5, e, 0.3).unwrap_err()), "restitution e_n");
        }
        assert_eq!(out_of_range(&ContactLaw::new(1.0e5, 0.5, -0.1).unwrap_err()), "friction coefficient mu");
        for k in [0.0, -1.0, f64::INFINITY] {
            assert_eq!(out_of_range(&ContactLaw::new(k, 0.5, 0.3).unwrap_err()), "normal stiffness k_n");
        }
        let law = ContactLaw::new(1.0e5, 0.5, 0.3).unwrap();
        assert_eq!(out_of_range(&law.with_tangential_stiffness(0.0).unwrap_err()), "tangential stiffness k_t");
        assert_eq!(out_of_range(&law.with_tangential_damping(-1.0).unwrap_err()), "tangential damping C_t");
    }

    #[test]
    fn grain_radii_must_be_positive_and_in_range() {
        let k = DemKernel::new(1).unwrap();
        assert_eq!(out_of_range(&k.clone().with_grains(Species(0), 1.0, 0.0, 2.0).unwrap_err()), "grain min_radius");
        assert_eq!(out_of_range(&k.clone().with_grains(Species(0), 1.0, 2.0, 1.0).unwrap_err()), "grain max_radius");
        assert_eq!(out_of_range(&k.with_grains(Species(0), -1.0, 2.0, 3.0).unwrap_err()), "grain density");
        for radius in [0.0, 1.0, 5.0] {
            let (p, domain) = two_grains(6.0, radius);
            let e = build(p, domain, 1e-4, kernel()).err().unwrap();
            assert!(matches!(e, SimError::Core(CoreError::GrainRadius { id: 0, .. })), "{e}");
            assert!(e.to_string().contains("[2, 4.5]"), "{e}");
        }
    }

    #[test]
    fn time_step_above_tc_over_50() {
        let limit = kernel().stable_time_step().unwrap();
        let (p, domain) = two_grains(6.0, 2.0);
        let e = build(p.clone(), domain.clone(), 1.01 * limit, kernel()).err().unwrap();
        match &e {
            SimError::Core(CoreError::TimeStepTooLarge { dt, limit: l, context }) => {
                assert!(*dt > *l && (l / limit - 1.0).abs() < 1e-12);
                assert!(context.contains("t_c / 50"), "{context}");
            }
            other => panic!("expected TimeStepTooLarge, got {other}"),
        }
        assert!(build(p.clone(), domain.clone(), limit, kernel()).is_ok());
        // The limit is the user's to relax, explicitly.
        let relaxed = kernel().with_min_steps_per_contact(20.0).unwrap();
        assert!(build(p, domain, 2.0 * limit, relaxed).is_ok());
        assert_eq!(out_of_range(&kernel().with_min_steps_per_contact(0.5).unwrap_err()), "min_steps_per_contact");
    }

    #[test]
    fn initial_overlap_above_the_allowed_fraction() {
        // Radii 2 and 2: 1 % of the smaller diameter is 0.04.
        let (p, domain) = two_grains(3.95, 2.0);
        let e = build(p, domain, 1e-4, kernel()).err().unwrap();
        assert!(matches!(e, SimError::Core(CoreError::InitialOverlap { a: 0, b: 1, .. })), "{e}");
        let (p, domain) = two_grains(3.97, 2.0);
        assert!(build(p.clone(), domain.clone(), 1e-4, kernel()).is_ok());
        let strict = kernel().with_max_initial_overlap(0.001).unwrap();
        assert!(build(p, domain, 1e-4, strict).is_err());
    }

    #[test]
    fn grain_behind_a_wall() {
        let (p, domain) = two_grains(6.0, 2.0);
        let walls = PlaneWalls::new(kernel(), Species(1), vec![Plane::floor(25.0).unwrap()]).unwrap();
        let e = Simulation::builder(p, domain).time_step(1e-4).seed(1).force(walls).build().err().unwrap();
        assert!(matches!(e, SimError::Core(CoreError::BehindWall { wall: 0, .. })), "{e}");
        assert_eq!(out_of_range(&Plane::new(Vec3::ZERO, Vec3::ZERO).unwrap_err()), "wall normal");
        assert!(PlaneWalls::new(kernel(), Species(5), vec![]).is_err());
    }
}
