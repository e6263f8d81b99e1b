//! Criterion benchmark of the cost of solids in a fluid: 24,000 DPD fluid particles (ρ = 3,
//! a = 25, γ = 4.5) alone in a periodic 20³ box, against the same 24,000 with 20 solids of
//! r_S = 4 (r_cut = 5.365, a_SL from Eq. 19) in a 20 × 20 × 52.3 column, whose extra height
//! holds the volume the solids exclude (the fluid fills the rest at ρ = 3, ~24,000 particles).
//! Same Δt (0.005, below the solid-fluid limit), one thread, ten steps per iteration; throughput
//! in fluid particle-steps per second.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use dpdem::core::{Accumulators, ChannelId, Channels, StepContext};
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

/// Fluid at ρ = 3 filling the free volume of `domain` (outside the solids' cutoffs), plus the
/// solids.
fn system(domain: &Domain, solids: &[Vec3], radius: f64) -> Particles {
    let r_cut = dpdem::coupling::fits::cutoff(radius).unwrap();
    let free = |x: Vec3| solids.iter().all(|&s| domain.minimum_image(x - s).length() >= r_cut);
    let mut p = Particles::new(2).unwrap();
    for &s in solids {
        p.push(ParticleInit::new(SOLID, s).radius(radius).mass(2.7 * 3.0 * 268.1).inertia(0.0)).unwrap();
    }
    let candidates = init::random_fluid(domain, 3.0, 1.0, 1).unwrap();
    for (x, v) in candidates.positions().iter().zip(candidates.velocities()) {
        if free(*x) {
            p.push(ParticleInit::new(FLUID, *x).velocity(*v)).unwrap();
        }
    }
    p
}

fn solid_fluid() -> SolidFluidKernel {
    SolidFluidKernel::new(2, 3.0, 1.0, 4.5)
        .unwrap()
        .with_fluid(FLUID)
        .unwrap()
        .with_solid(SOLID, 4.0, 4.0, Repulsion::DensityFit(Default::default()))
        .unwrap()
}

fn coupled_step(c: &mut Criterion) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let mut group = c.benchmark_group("fluid_24000_with_solids");
    group.sample_size(10);

    let alone_box = Domain::periodic_cube(20.0).unwrap();
    let mut alone = pool.install(|| {
        let p = system(&alone_box, &[], 4.0);
        let mut sim = Simulation::builder(p, alone_box.clone()).time_step(DT).seed(1).force(dpd()).build().unwrap();
        sim.run(100).unwrap();
        sim
    });
    group.throughput(Throughput::Elements(alone.particles().len() as u64 * STEPS_PER_ITERATION));
    group.bench_function("fluid_alone", |b| b.iter(|| pool.install(|| alone.run(STEPS_PER_ITERATION).unwrap())));

    // 20.0 × 20.0 × 52.3: the free volume outside the 20 cutoffs holds ~24,000 fluid particles.
    let column = Domain::periodic(Vec3::new(20.0, 20.0, 52.3)).unwrap();
    let solids: Vec<Vec3> = (0..20)
        .map(|k| Vec3::new(5.0 + 10.0 * (k % 2) as f64, 5.0 + 10.0 * ((k / 2) % 2) as f64, 5.2 + 10.4 * (k / 4) as f64))
        .collect();
    let mut coupled = pool.install(|| {
        let p = system(&column, &solids, 4.0);
        let coupling = solid_fluid();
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
    let fluid = coupled.particles().len() - solids.len();
    eprintln!("fluid particles: {} alone, {fluid} with the solids", alone.particles().len());
    group.throughput(Throughput::Elements(fluid as u64 * STEPS_PER_ITERATION));
    group.bench_function("fluid_with_20_solids", |b| {
        b.iter(|| pool.install(|| coupled.run(STEPS_PER_ITERATION).unwrap()))
    });

    // The solid-fluid force evaluation alone on the column's configuration (one evaluation per
    // iteration; throughput in solid-fluid pairs listed).
    let mut particles = coupled.particles().clone();
    let mut field = solid_fluid().field().unwrap();
    let mut neighbor = VerletList::new(0.5).unwrap();
    let ids: Vec<ChannelId> = field.channels().into_iter().map(|s| neighbor.add_channel(s, &column).unwrap()).collect();
    neighbor.update(&mut particles, &column).unwrap();
    let pairs = neighbor.pairs(ids[0]).len() as u64;
    eprintln!("solid-fluid pairs listed: {pairs}");
    let mut force = vec![Vec3::ZERO; particles.len()];
    let ctx = StepContext::new(1, DT, 1, &column);
    group.throughput(Throughput::Elements(pairs));
    group.bench_function("solid_fluid_forces_only", |b| {
        b.iter(|| {
            let mut out = Accumulators { force: &mut force, torque: &mut [], energy: 0.0, virial: 0.0 };
            field.accumulate(&ctx, &particles.view(), Channels::new(&neighbor, &ids), &mut out).unwrap();
            out.virial
        })
    });
    group.finish();
}

criterion_group!(benches, coupled_step);
criterion_main!(benches);
