//! The integrator and observables against exact results: a harmonic pair (period and energy of
//! velocity-Verlet), block averages of independent data, g(r) of an ideal gas, the kinetic
//! temperature convention, and the λ validation.

use dpd_core::noise::{NoiseDistribution, PairNoise};
use dpd_core::{init, Domain, PairField, ParticleInit, Particles, Species, Vec3};
use integrator::observables::{kinetic_temperature, BlockAverage, RadialDistribution};
use integrator::{SimError, Simulation, VelocityVerlet};

mod common;
use common::Spring;

#[test]
fn harmonic_pair_oscillates_with_the_exact_period_and_bounded_energy() {
    // Two unit masses, k = 1: relative coordinate with reduced mass 1/2, ω = √(2k) = √2.
    let mut p = Particles::new(1).unwrap();
    p.push(ParticleInit::new(Species(0), Vec3::new(5.0, 5.0, 5.0))).unwrap();
    p.push(ParticleInit::new(Species(0), Vec3::new(6.0, 5.0, 5.0))).unwrap();
    let domain = Domain::periodic_cube(10.0).unwrap();
    let dt = 0.01;
    let field = PairField::new(Spring { k: 1.0 }).unwrap();
    let mut sim = Simulation::builder(p, domain).time_step(dt).seed(0).force(field).build().unwrap();
    let separation = |s: &Simulation| {
        let p = s.particles();
        let (a, b) = (p.index_of(0).unwrap(), p.index_of(1).unwrap());
        p.positions()[b].x - p.positions()[a].x
    };
    let omega = 2f64.sqrt();
    let mut max_energy_error: f64 = 0.0;
    let steps = (2.0 * std::f64::consts::PI / omega / dt).round() as u64 * 3;
    for _ in 0..steps {
        sim.advance().unwrap();
        let e = sim.particles().kinetic_energy() + sim.potential_energy();
        max_energy_error = max_energy_error.max((e - 0.5).abs());
        let exact = (omega * sim.time()).cos();
        assert!((separation(&sim) - exact).abs() < 1e-3, "t = {}: {} vs {exact}", sim.time(), separation(&sim));
    }
    // Velocity-Verlet: energy error O((ω dt)²) and bounded (no drift).
    assert!(max_energy_error < (omega * dt).powi(2), "energy error {max_energy_error}");
}

#[test]
fn block_average_error_of_independent_samples() {
    // Uniform variates on [-√3, √3): σ = 1, so the standard error of the mean of n is 1/√n.
    let g = PairNoise::new(3, 0, 0, NoiseDistribution::Uniform);
    let mut series = BlockAverage::new();
    let n = 40_000;
    for i in 0..n {
        series.push(g.theta(i, i + 1));
    }
    let e = series.estimate(20).unwrap();
    let expected = 1.0 / (n as f64).sqrt();
    assert!(e.mean.abs() < 5.0 * expected);
    // With 20 blocks the error estimate itself scatters by 1/√(2·19) ≈ 16 %.
    assert!((e.error / expected - 1.0).abs() < 0.5, "error {} vs {expected}", e.error);
    assert!(series.estimate(1).is_err());
}

#[test]
fn ideal_gas_has_flat_radial_distribution() {
    let domain = Domain::periodic_cube(8.0).unwrap();
    let mut rdf = RadialDistribution::new(2.0, 20).unwrap();
    for seed in 0..20 {
        let p = init::random_fluid(&domain, 3.0, 1.0, seed).unwrap();
        rdf.sample(&p, &domain).unwrap();
    }
    for (r, g) in rdf.g().into_iter().skip(3) {
        assert!((g - 1.0).abs() < 0.05, "g({r}) = {g}");
    }
}

#[test]
fn kinetic_temperature_removes_three_degrees_of_freedom() {
    let domain = Domain::periodic_cube(5.0).unwrap();
    let p = init::random_fluid(&domain, 3.0, 1.7, 1).unwrap();
    assert!((kinetic_temperature(&p) - 1.7).abs() < 1e-12);
    assert_eq!(kinetic_temperature(&Particles::new(1).unwrap()), 0.0);
}

#[test]
fn lambda_outside_zero_one_is_rejected() {
    assert!(VelocityVerlet::new(0.01, 1.2).is_err());
    assert!(VelocityVerlet::new(0.01, -0.1).is_err());
    assert!(VelocityVerlet::new(0.01, 0.65).is_ok());
    let domain = Domain::periodic_cube(5.0).unwrap();
    let p = init::random_fluid(&domain, 3.0, 1.0, 1).unwrap();
    let e = Simulation::builder(p, domain).time_step(0.01).build().err().unwrap();
    assert!(matches!(e, SimError::Missing { setting: "seed" }));
}
