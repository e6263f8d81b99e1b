//! Shared set-up of the facade tests: a periodic DPD fluid and a measurement run.
// Each test binary compiles this module and uses a subset of it.
#![allow(dead_code)]

use dpdem::integrator::observables::{Estimate, RadialDistribution, ThermoSampler};
use dpdem::prelude::*;

/// A one-species DPD fluid (γ = 4.5, k_BT = 1, r_c = 1) in a periodic cube.
pub fn fluid(edge: f64, density: f64, a: f64, dt: f64, lambda: f64, seed: u64) -> Simulation {
    let domain = Domain::periodic_cube(edge).unwrap();
    let particles = init::random_fluid(&domain, density, 1.0, seed).unwrap();
    let dpd = PairField::new(DpdKernel::fluid(DpdPair::new(a, 4.5, 1.0).unwrap(), 1.0).unwrap()).unwrap();
    Simulation::builder(particles, domain).time_step(dt).lambda(lambda).seed(seed).force(dpd).build().unwrap()
}

/// What a measurement run gives.
pub struct Measured {
    pub temperature: Estimate,
    pub pressure: Estimate,
    pub rdf_peak: (f64, f64),
    pub momentum_per_particle: f64,
}

/// Equilibrates, then samples T and p every 10 steps (20 blocks) and g(r) every 50.
pub fn measure(sim: &mut Simulation, equilibrate: u64, steps: u64) -> Measured {
    sim.run(equilibrate).unwrap();
    let mut sampler = ThermoSampler::new(10, 50, RadialDistribution::new(3.0, 300).unwrap());
    sampler.run(sim, steps, |_, _| {}).unwrap();
    Measured {
        temperature: sampler.temperature.estimate(20).unwrap(),
        pressure: sampler.pressure.estimate(20).unwrap(),
        rdf_peak: sampler.rdf.fitted_peak(0.05),
        momentum_per_particle: sim.particles().total_momentum().length() / sim.particles().len() as f64,
    }
}

/// |measured - reference| within the combined standard error plus 0.2 % of the reference.
pub fn assert_agrees(what: &str, measured: Estimate, reference: f64, reference_error: f64) {
    let tolerance = (measured.error.powi(2) + reference_error.powi(2)).sqrt() + 0.002 * reference.abs();
    let diff = (measured.mean - reference).abs();
    eprintln!("{what}: {:.5} ± {:.5} vs reference {reference} ± {reference_error} (|diff| {diff:.5}, tolerance {tolerance:.5})", measured.mean, measured.error);
    assert!(
        diff <= tolerance,
        "{what}: {:.5} ± {:.5} disagrees with {reference} ± {reference_error}",
        measured.mean,
        measured.error
    );
}
