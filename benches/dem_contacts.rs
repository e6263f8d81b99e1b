//! Criterion benchmarks of DEM contacts in the poured bed of 500 Al/HDPE spheres (D = 4-9,
//! `examples/poured_bed.rs` defaults), taken after 150,000 steps of the pour (the bed formed,
//! ~1,100 contacts): the contact evaluation alone (grain pairs and floor, throughput in listed
//! grain pairs per second) and full steps (throughput in grain-steps per second), on one
//! thread. Contacts per second = contacts × evaluations per second; the bench prints the
//! contact count.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use dpdem::core::{Accumulators, ChannelId, Channels, ForceField, Neighbor, PairField, StepContext, Vec3, VerletList};
use dpdem::validation::bed::{simulation, BedSetup};

const POUR_STEPS: u64 = 150_000;
const STEPS_PER_ITERATION: u64 = 10;

fn dem_contacts(c: &mut Criterion) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let (mut sim, kernel, _) = pool.install(|| simulation(&BedSetup::default())).unwrap();
    pool.install(|| sim.run(POUR_STEPS)).unwrap();
    let mut group = c.benchmark_group("dem_bed_500");
    group.sample_size(20);

    // Contact evaluation alone, on the bed's configuration (the same step each time, so the
    // committed history is the same every iteration).
    let mut particles = sim.particles().clone();
    let domain = sim.domain().clone();
    let mut field = PairField::new(kernel).unwrap();
    let mut neighbor = VerletList::new(0.5).unwrap();
    let ids: Vec<ChannelId> = field.channels().into_iter().map(|s| neighbor.add_channel(s, &domain).unwrap()).collect();
    neighbor.update(&mut particles, &domain).unwrap();
    let pairs = neighbor.pairs(ids[0]).len() as u64;
    let contacts = overlapping(&particles, &domain);
    eprintln!("dem_bed_500: {} grains, {pairs} listed grain pairs, {contacts} contacts", particles.len());
    let mut force = vec![Vec3::ZERO; particles.len()];
    let mut torque = vec![Vec3::ZERO; particles.len()];
    let ctx = StepContext::new(POUR_STEPS, sim.scheme().dt(), 1, &domain);
    group.throughput(Throughput::Elements(pairs));
    group.bench_function("contact_evaluation", |b| {
        b.iter(|| {
            let mut out = Accumulators { force: &mut force, torque: &mut torque, energy: 0.0, virial: 0.0 };
            field.accumulate(&ctx, &particles.view(), Channels::new(&neighbor, &ids), &mut out).unwrap();
            out.energy
        })
    });

    group.throughput(Throughput::Elements(sim.particles().len() as u64 * STEPS_PER_ITERATION));
    group.bench_function("full_step", |b| b.iter(|| pool.install(|| sim.run(STEPS_PER_ITERATION).unwrap())));
    group.finish();
}

fn overlapping(p: &dpdem::core::Particles, domain: &dpdem::core::Domain) -> usize {
    let (x, r) = (p.positions(), p.radii());
    (0..p.len())
        .map(|i| (i + 1..p.len()).filter(|&j| domain.minimum_image(x[i] - x[j]).length() < r[i] + r[j]).count())
        .sum()
}

criterion_group!(benches, dem_contacts);
criterion_main!(benches);
