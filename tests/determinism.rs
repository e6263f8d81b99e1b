//! Bitwise determinism: the same seed gives the same final state for 1, 2 and 3 threads, inside
//! a pool or outside any, and for repeated runs; another seed gives another state.

mod common;
use common::fluid;

fn run_hash(seed: u64) -> u64 {
    // 8,000 particles: several blocks per phase, so two threads really share the work.
    let mut sim = fluid(20.0, 1.0, 25.0, 0.04, 0.65, seed);
    sim.run(300).unwrap();
    sim.particles().state_hash()
}

fn final_hash(threads: usize, seed: u64) -> u64 {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(|| run_hash(seed))
}

#[test]
fn same_state_for_any_thread_count_and_run() {
    let one = final_hash(1, 5);
    assert_eq!(one, final_hash(2, 5), "1 and 2 threads differ");
    assert_eq!(one, final_hash(2, 5), "two runs with the same seed differ");
    assert_eq!(one, final_hash(3, 5), "1 and 3 threads differ");
    // Called from outside any pool, the run moves onto the global pool's workers.
    assert_eq!(one, run_hash(5), "a run outside a pool differs");
    assert_ne!(one, final_hash(1, 6), "another seed gives the same state");
}

/// Grains with contact history (4,000 frictional spheres: eight blocks of rows, so two and three
/// threads share the contact sweep, each with its own staging of pending contacts) reach the
/// same state on 1, 2 and 3 threads.
#[test]
fn grains_reach_the_same_state_for_any_thread_count() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut sim = grain_column(40, 0.5, false, true, 0.1);
            sim.run(400).unwrap();
            let touching = sim.particles().angular_velocities().iter().filter(|w| w.length() > 1e-9).count();
            (sim.particles().state_hash(), touching)
        })
    };
    let (one, touching) = run(1);
    assert!(touching > 1_000, "only {touching} grains turned: too few contacts to test");
    assert_eq!(one, run(2).0, "1 and 2 threads differ");
    assert_eq!(one, run(3).0, "1 and 3 threads differ");
}

/// 600 frictional spheres (every one rotates) falling onto each other in a closed box, with
/// specular reflections at its faces; with `lambda` ≠ 0.5 the modified velocity-Verlet scheme
/// (forces kept for the prediction), with `inner` the contacts on 3 inner steps (r-RESPA).
fn falling_grains(lambda: f64, inner: bool) -> integrator::Simulation {
    falling_grains_folding(lambda, inner, true, 0.5)
}

/// [`falling_grains`], with the gravity (listed first) folded into the clearing of the forces
/// or evaluated at every step, and neighbour lists of the given skin.
fn falling_grains_folding(lambda: f64, inner: bool, fold: bool, skin: f64) -> integrator::Simulation {
    grain_column(6, lambda, inner, fold, skin)
}

/// [`falling_grains_folding`] with `layers` layers of 100 spheres, in a box 10 high for 6 layers
/// and taller by 1.1 a layer beyond.
fn grain_column(layers: usize, lambda: f64, inner: bool, fold: bool, skin: f64) -> integrator::Simulation {
    use dpdem::core::{Boundary, Domain, Gravity, PairField, ParticleInit, Particles, Reflection, Species};
    use dpdem::core::{SpeciesSet, Vec3};
    use dpdem::dem::{ContactLaw, DemKernel};
    use rand::{RngExt, SeedableRng};
    let law = ContactLaw::new(1.0e4, 0.4, 0.5).unwrap();
    let kernel = DemKernel::new(1).unwrap().with_grains(Species(0), 1.0, 0.5, 0.5).unwrap().with_law_for_all(law);
    let kernel = kernel.unwrap();
    let dt = kernel.stable_time_step().unwrap();
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(11);
    let mass = dpdem::dem::spring_dashpot::sphere_mass(0.5, 1.0).unwrap();
    let mut p = Particles::new(1).unwrap();
    for k in 0..100 * layers {
        let (i, j, l) = (k % 10, (k / 10) % 10, k / 100);
        let x = Vec3::new(0.1 + 1.05 * i as f64, 0.1 + 1.05 * j as f64, 0.1 + 1.1 * l as f64);
        let v = Vec3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
        p.push(ParticleInit::new(Species(0), x).radius(0.5).mass(mass).velocity(v)).unwrap();
    }
    let height = 10.0 + 1.1 * layers.saturating_sub(6) as f64;
    let domain = Domain::new(Vec3::ZERO, Vec3::new(12.0, 12.0, height), [Boundary::Closed; 3]).unwrap();
    let builder = integrator::Simulation::builder(p, domain)
        .time_step(2.9 * dt)
        .seed(2)
        .lambda(lambda)
        .reflect_at_closed_faces(Reflection::Specular)
        .fold_constant_forces(fold)
        .skin(skin)
        .force(Gravity::new(-2.0 * Vec3::Z, SpeciesSet::ALL).unwrap());
    let contacts = PairField::new(kernel).unwrap();
    let builder =
        if inner { builder.inner_steps(3).inner_force(contacts) } else { builder.time_step(dt).force(contacts) };
    builder.build().unwrap()
}

#[test]
fn a_run_is_its_steps_one_by_one_bit_for_bit() {
    // Within `run` each step's closing half kick and the next one's opening kick and drift are
    // one pass (so are r-RESPA's inner steps); stepping with `advance` does them apart.
    for (lambda, inner) in [(0.5, false), (0.65, false), (0.5, true)] {
        let (mut whole, mut stepped) = (falling_grains(lambda, inner), falling_grains(lambda, inner));
        whole.run(400).unwrap();
        for _ in 0..400 {
            stepped.advance().unwrap();
        }
        let (a, b) = (whole.particles(), stepped.particles());
        assert!(a.angular_velocities().iter().filter(|w| w.length() > 1e-6).count() > 300, "the grains turn");
        assert!(whole.reflections() > 0, "some grains reached a face");
        assert_eq!(a.state_hash(), b.state_hash(), "lambda {lambda}, inner steps {inner}");
        assert_eq!(whole.potential_energy(), stepped.potential_energy());
    }
}

/// A gravity listed first is folded into the clearing of the forces: the half kick that reads
/// a step's forces for the last time leaves the weights in their place and the field is not
/// evaluated again. The trajectory and the forces are the same bit for bit as evaluating it at
/// every step (the potential energy to rounding), through re-sorts, with and without the modified scheme's kept forces, and after
/// a grain was added through `particles_mut`.
#[test]
fn a_folded_gravity_gives_the_same_run_bit_for_bit() {
    use dpdem::core::{ParticleInit, Species, Vec3};
    for lambda in [0.5, 0.65] {
        let (mut folded, mut evaluated) =
            (falling_grains_folding(lambda, false, true, 0.02), falling_grains_folding(lambda, false, false, 0.02));
        for sim in [&mut folded, &mut evaluated] {
            sim.run(300).unwrap();
            // A grain added on top: the lists are rebuilt and the gravity folded again for it.
            let mass = sim.particles().masses()[0];
            let extra = ParticleInit::new(Species(0), Vec3::new(6.0, 6.0, 9.3)).radius(0.5).mass(mass);
            sim.particles_mut().push(extra).unwrap();
            sim.run(100).unwrap();
        }
        let (a, b) = (folded.particles(), evaluated.particles());
        assert_eq!(a.len(), 601);
        assert!(folded.neighbor().rebuild_count() > 3, "the run re-sorts the grains");
        assert_eq!(a.state_hash(), b.state_hash(), "lambda {lambda}");
        assert_eq!(a.forces(), b.forces(), "lambda {lambda}");
        // The folded energy is added after the other fields' terms, not before them.
        let (u, w) = (folded.potential_energy(), evaluated.potential_energy());
        assert!((u - w).abs() <= 1e-14 * w.abs(), "potential energy {u} against {w}");
        // The folded gravity was never evaluated; the other one at every step.
        let gravity_time = |sim: &integrator::Simulation| sim.timings().fields[0].1;
        assert_eq!(gravity_time(&folded), std::time::Duration::ZERO);
        assert!(gravity_time(&evaluated) > std::time::Duration::ZERO);
    }
}
