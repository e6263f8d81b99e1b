//! Criterion benchmark of the cost of solids in a fluid: 24,000 DPD fluid particles (ρ = 3,
//! a = 25, γ = 4.5) alone in a periodic 20³ box, against the same 24,000 with 20 solids of
//! r_S = 4 (r_cut = 5.365, a_SL from Eq. 19) in a 20 × 20 × 52 column, whose extra height holds
//! the volume the solids exclude. Same Δt (0.005, below the solid-fluid limit), one thread, ten
//! steps per iteration; throughput in fluid particle-steps per second.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use dpdem::coupling::{Repulsion, SolidFluidKernel};
use dpdem::prelude::*;

const FLUID: Species = Species(0);
const SOLID: Species = Species(1);
const STEPS_PER_ITERATION: u64 = 10;
const DT: f64 = 0.005;

fn dpd() -> PairField<DpdKernel> {
    let kernel =
        DpdKernel::new(2, 1.0).unwrap().with_pair(FLUID, FLUID, DpdPair::new(25.0, 4.5, 1.0).unwrap()).unwrap();
    PairField::new(kernel).unwrap()
}

/// 24,000 fluid particles at ρ = 3 placed uniformly in the free volume of `domain` (outside the
/// solids' cutoffs), plus the solids.
fn system(domain: &Domain, solids: &[Vec3], radius: f64) -> Particles {
    let r_cut = dpdem::coupling::fits::cutoff(radius).unwrap();
    let free = |x: Vec3| solids.iter().all(|&s| domain.minimum_image(x - s).length() >= r_cut);
    let mut p = Particles::new(2).unwrap();
    for &s in solids {
        p.push(ParticleInit::new(SOLID, s).radius(radius).mass(2.7 * 3.0 * 268.1).inertia(0.0)).unwrap();
    }
    let mut seed = 0;
    while p.len() < 24_000 + solids.len() {
        let candidates = init::random_fluid(domain, 3.0, 1.0, seed).unwrap();
        seed += 1;
        for (x, v) in candidates.positions().iter().zip(candidates.velocities()) {
            if free(*x) && p.len() < 24_000 + solids.len() {
                p.push(ParticleInit::new(FLUID, *x).velocity(*v)).unwrap();
            }
        }
    }
    p
}

fn coupled_step(c: &mut Criterion) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let mut group = c.benchmark_group("fluid_24000_with_solids");
    group.sample_size(10);
    group.throughput(Throughput::Elements(24_000 * STEPS_PER_ITERATION));

    let alone_box = Domain::periodic_cube(20.0).unwrap();
    let mut alone = pool.install(|| {
        let p = system(&alone_box, &[], 4.0);
        let mut sim = Simulation::builder(p, alone_box.clone()).time_step(DT).seed(1).force(dpd()).build().unwrap();
        sim.run(100).unwrap();
        sim
    });
    group.bench_function("fluid_alone", |b| b.iter(|| pool.install(|| alone.run(STEPS_PER_ITERATION).unwrap())));

    let column = Domain::periodic(Vec3::new(20.0, 20.0, 52.0)).unwrap();
    let solids: Vec<Vec3> = (0..20)
        .map(|k| Vec3::new(5.0 + 10.0 * (k % 2) as f64, 5.0 + 10.0 * ((k / 2) % 2) as f64, 5.2 + 10.4 * (k / 4) as f64))
        .collect();
    let mut coupled = pool.install(|| {
        let p = system(&column, &solids, 4.0);
        let coupling = SolidFluidKernel::new(2, 3.0, 1.0, 4.5)
            .unwrap()
            .with_fluid(FLUID)
            .unwrap()
            .with_solid(SOLID, 4.0, 4.0, Repulsion::DensityFit(Default::default()))
            .unwrap();
        let mut sim = Simulation::builder(p, column.clone())
            .time_step(DT)
            .seed(1)
            .force(dpd())
            .force(coupling.field().unwrap())
            .build()
            .unwrap();
        sim.run(100).unwrap();
        sim
    });
    group.bench_function("fluid_with_20_solids", |b| {
        b.iter(|| pool.install(|| coupled.run(STEPS_PER_ITERATION).unwrap()))
    });
    group.finish();
}

criterion_group!(benches, coupled_step);
criterion_main!(benches);
