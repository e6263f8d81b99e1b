//! Criterion benchmarks of the DPD fluid: one full step (forces, neighbour upkeep, integration)
//! at ρ = 3, a = 25, γ = 4.5, Δt = 0.04, on one thread, for several system sizes.
//! Throughput is reported in particle-steps ("elements") per second.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use dpdem::prelude::*;

fn fluid(edge: f64, skin: f64) -> Simulation {
    let domain = Domain::periodic_cube(edge).unwrap();
    let particles = init::random_fluid(&domain, 3.0, 1.0, 2024).unwrap();
    let dpd = PairField::new(DpdKernel::fluid(DpdPair::new(25.0, 4.5, 1.0).unwrap(), 1.0).unwrap()).unwrap();
    let mut sim = Simulation::builder(particles, domain).time_step(0.04).seed(7).skin(skin).force(dpd).build().unwrap();
    sim.run(100).unwrap(); // leave the random start, reach the steady rebuild rate
    sim
}

fn fluid_step(c: &mut Criterion) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let mut group = c.benchmark_group("dpd_fluid_step_1thread");
    group.sample_size(10);
    for edge in [10.0, 20.0, 40.0] {
        let mut sim = pool.install(|| fluid(edge, 0.5));
        group.throughput(Throughput::Elements(sim.particles().len() as u64));
        group.bench_with_input(BenchmarkId::from_parameter(sim.particles().len()), &(), |b, _| {
            b.iter(|| pool.install(|| sim.advance().unwrap()))
        });
    }
    group.finish();
}

criterion_group!(benches, fluid_step);
criterion_main!(benches);
