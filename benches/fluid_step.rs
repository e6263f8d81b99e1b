//! Criterion benchmarks of the DPD fluid at ρ = 3, a = 25, γ = 4.5, Δt = 0.04 (the LAMMPS
//! `in.dpd` input) with Verlet skins 0.5 and 0 (a rebuild at every step, the faster policy for
//! this fluid): ten full steps per iteration (forces, neighbour upkeep with its rebuilds,
//! integration), on one and on two threads, for 3,000 to 192,000 particles.
//! Throughput is reported in particle-steps ("elements") per second.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use dpdem::prelude::*;

const STEPS_PER_ITERATION: u64 = 10;

fn fluid(edge: f64, skin: f64) -> Simulation {
    let domain = Domain::periodic_cube(edge).unwrap();
    let particles = init::random_fluid(&domain, 3.0, 1.0, 2024).unwrap();
    let dpd = PairField::new(DpdKernel::fluid(DpdPair::new(25.0, 4.5, 1.0).unwrap(), 1.0).unwrap()).unwrap();
    let mut sim = Simulation::builder(particles, domain).time_step(0.04).seed(7).skin(skin).force(dpd).build().unwrap();
    sim.run(200).unwrap(); // leave the random start, reach the steady rebuild rate
    sim
}

fn fluid_step(c: &mut Criterion) {
    for (threads, skin) in [(1, 0.5), (2, 0.5), (1, 0.0), (2, 0.0)] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let mut group = c.benchmark_group(format!("dpd_fluid_{threads}thread_skin{skin}"));
        group.sample_size(10);
        for edge in [10.0, 20.0, 40.0] {
            let mut sim = pool.install(|| fluid(edge, skin));
            let n = sim.particles().len() as u64;
            group.throughput(Throughput::Elements(n * STEPS_PER_ITERATION));
            group.bench_with_input(BenchmarkId::from_parameter(n), &(), |b, _| {
                b.iter(|| pool.install(|| sim.run(STEPS_PER_ITERATION).unwrap()))
            });
        }
        group.finish();
    }
}

criterion_group!(benches, fluid_step);
criterion_main!(benches);
