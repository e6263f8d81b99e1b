//! The generic pair adapter: Verlet and brute-force neighbours give the same forces (and, for a
//! law with history and torques, the same contacts and torques), forces sum to zero, composed
//! fields add up, species-pair tables and cross-group channels are honoured.

use dpd_core::dpd::{DpdKernel, DpdPair};
use dpd_core::{
    init, Accumulators, BruteForce, ChannelId, Channels, Domain, ForceField, ForceSum, Neighbor, PairField,
    ParticleInit, Particles, Species, SpeciesSet, StepContext, Vec3, VerletList,
};

/// Forces, energy and virial of `field` on `particles` through the neighbour structure `neighbor`.
fn evaluate(
    field: &mut dyn ForceField,
    particles: &mut Particles,
    domain: &Domain,
    mut neighbor: impl Neighbor,
) -> (Vec<Vec3>, f64, f64) {
    let ids: Vec<ChannelId> = field.channels().into_iter().map(|s| neighbor.add_channel(s, domain).unwrap()).collect();
    neighbor.update(particles, domain).unwrap();
    let mut force = vec![Vec3::ZERO; particles.len()];
    let mut out = Accumulators { force: &mut force, torque: &mut [], energy: 0.0, virial: 0.0 };
    let ctx = StepContext::new(3, 0.04, 99, domain);
    field.accumulate(&ctx, &particles.view(), Channels::new(&neighbor, &ids), &mut out).unwrap();
    let (energy, virial) = (out.energy, out.virial);
    // Report in stable-id order so different storage orders compare.
    let by_id = (0..particles.len() as u32).map(|id| force[particles.index_of(id).unwrap()]).collect();
    (by_id, energy, virial)
}

fn dpd(a: f64, gamma: f64, kt: f64) -> PairField<DpdKernel> {
    PairField::new(DpdKernel::fluid(DpdPair::new(a, gamma, 1.0).unwrap(), kt).unwrap()).unwrap()
}

#[test]
fn verlet_and_brute_force_give_the_same_forces_which_sum_to_zero() {
    let domain = Domain::periodic_cube(7.0).unwrap();
    let fluid = init::random_fluid(&domain, 3.0, 1.0, 17).unwrap();
    let (f_v, e_v, w_v) =
        evaluate(&mut dpd(25.0, 4.5, 1.0), &mut fluid.clone(), &domain, VerletList::new(0.4).unwrap());
    let (f_b, e_b, w_b) = evaluate(&mut dpd(25.0, 4.5, 1.0), &mut fluid.clone(), &domain, BruteForce::new());
    let scale = f_b.iter().map(|f| f.length()).fold(0.0, f64::max);
    for (a, b) in f_v.iter().zip(&f_b) {
        assert!((*a - *b).length() <= 1e-12 * scale, "{a} vs {b}");
    }
    assert!((e_v - e_b).abs() <= 1e-10 * e_b.abs());
    assert!((w_v - w_b).abs() <= 1e-10 * w_b.abs());
    let total: Vec3 = f_v.iter().copied().sum();
    assert!(total.length() < 1e-10 * scale, "net force {total}");
}

#[test]
fn composed_fields_add_up() {
    // Conservative parts only (gamma = 0, kT = 0): a = 10 plus a = 15 is a = 25.
    let domain = Domain::periodic_cube(6.0).unwrap();
    let fluid = init::random_fluid(&domain, 3.0, 1.0, 5).unwrap();
    let mut sum = ForceSum::new().with(dpd(10.0, 0.0, 0.0)).with(dpd(15.0, 0.0, 0.0));
    let (f_sum, e_sum, _) = evaluate(&mut sum, &mut fluid.clone(), &domain, VerletList::new(0.3).unwrap());
    let (f_one, e_one, _) =
        evaluate(&mut dpd(25.0, 0.0, 0.0), &mut fluid.clone(), &domain, VerletList::new(0.3).unwrap());
    for (a, b) in f_sum.iter().zip(&f_one) {
        assert!((*a - *b).length() <= 1e-12 * (1.0 + b.length()));
    }
    assert!((e_sum - e_one).abs() <= 1e-10 * e_one);
}

#[test]
fn species_pair_table_sets_strength_and_range() {
    // 0-0: a = 25, r_c = 1;  0-1: a = 50, r_c = 0.8;  1-1: no interaction.
    let kernel = DpdKernel::new(2, 0.0)
        .unwrap()
        .with_pair(Species(0), Species(0), DpdPair::new(25.0, 0.0, 1.0).unwrap())
        .unwrap()
        .with_pair(Species(0), Species(1), DpdPair::new(50.0, 0.0, 0.8).unwrap())
        .unwrap();
    let domain = Domain::periodic_cube(10.0).unwrap();
    let force_between = |a: u16, b: u16, r: f64| {
        let mut p = Particles::new(2).unwrap();
        p.push(ParticleInit::new(Species(a), Vec3::splat(5.0))).unwrap();
        p.push(ParticleInit::new(Species(b), Vec3::new(5.0 + r, 5.0, 5.0))).unwrap();
        let mut field = PairField::new(kernel.clone()).unwrap();
        evaluate(&mut field, &mut p, &domain, VerletList::new(0.2).unwrap()).0[1].x
    };
    assert!((force_between(0, 0, 0.9) - 25.0 * 0.1).abs() < 1e-12);
    assert_eq!(force_between(0, 1, 0.9), 0.0);
    assert!((force_between(1, 0, 0.5) - 50.0 * (1.0 - 0.5 / 0.8)).abs() < 1e-12);
    assert_eq!(force_between(1, 1, 0.5), 0.0);
}

/// Species without any pair among themselves (here 1 and 2, as the frozen grains of a granular
/// base) are excluded from the field's list among themselves, as LAMMPS's `neigh_modify exclude`
/// does; species 0 still lists its pairs with both, and the forces are those of the brute force.
#[test]
fn species_that_never_interact_among_themselves_are_not_listed_together() {
    let pair = DpdPair::new(25.0, 0.0, 1.0).unwrap();
    let mut kernel = DpdKernel::new(3, 0.0).unwrap().with_pair(Species(0), Species(0), pair).unwrap();
    for s in [1, 2] {
        kernel = kernel.with_pair(Species(0), Species(s), pair).unwrap();
    }
    let field = PairField::new(kernel).unwrap();
    assert_eq!(field.channels()[0].excluded, SpeciesSet::of(&[Species(1), Species(2)]));
    let domain = Domain::periodic_cube(6.0).unwrap();
    let fluid = init::random_fluid(&domain, 3.0, 1.0, 9).unwrap();
    let mut p = Particles::new(3).unwrap();
    for (k, x) in fluid.positions().iter().enumerate() {
        p.push(ParticleInit::new(Species((k % 3) as u16), *x)).unwrap();
    }
    let mut verlet = VerletList::new(0.3).unwrap();
    let id = verlet.add_channel(field.channels()[0], &domain).unwrap();
    verlet.update(&mut p, &domain).unwrap();
    let species = p.species();
    let pairs = verlet.pairs(id).canonical_pairs();
    assert!(pairs.iter().all(|&(a, b)| species[a as usize] == Species(0) || species[b as usize] == Species(0)));
    assert!(pairs.iter().any(|&(a, b)| species[a as usize] != species[b as usize]));
    let (f_v, e_v, _) = evaluate(&mut PairField::new(field.kernel().clone()).unwrap(), &mut p.clone(), &domain, verlet);
    let (f_b, e_b, _) =
        evaluate(&mut PairField::new(field.kernel().clone()).unwrap(), &mut p, &domain, BruteForce::new());
    assert!(f_v.iter().zip(&f_b).all(|(a, b)| (*a - *b).length() <= 1e-12 * (1.0 + b.length())));
    assert!((e_v - e_b).abs() <= 1e-10 * e_b.abs());
}

#[test]
fn cross_group_field_acts_only_between_the_groups() {
    let domain = Domain::periodic_cube(10.0).unwrap();
    let mut p = Particles::new(2).unwrap();
    for (s, x) in [(0, 5.0), (0, 5.5), (1, 6.0)] {
        p.push(ParticleInit::new(Species(s), Vec3::new(x, 5.0, 5.0))).unwrap();
    }
    let kernel = DpdKernel::new(2, 0.0)
        .unwrap()
        .with_pair(Species(0), Species(0), DpdPair::new(10.0, 0.0, 1.0).unwrap())
        .unwrap()
        .with_pair(Species(0), Species(1), DpdPair::new(10.0, 0.0, 1.5).unwrap())
        .unwrap();
    let mut field = PairField::between(kernel, SpeciesSet::of(&[Species(1)]), SpeciesSet::of(&[Species(0)])).unwrap();
    let (f, _, _) = evaluate(&mut field, &mut p, &domain, VerletList::new(0.2).unwrap());
    // Particle 1 (x = 5.5) and particle 0 (x = 5) feel only the solid at x = 6, not each other.
    assert!((f[0].x + 10.0 * (1.0 - 1.0 / 1.5)).abs() < 1e-12);
    assert!((f[1].x + 10.0 * (1.0 - 0.5 / 1.5)).abs() < 1e-12);
    assert!((f[2].x - 10.0 * ((1.0 - 1.0 / 1.5) + (1.0 - 0.5 / 1.5))).abs() < 1e-12);
}

/// The shared field checks on the full DPD fluid (noise on): the forces sum to zero, and do
/// not change when the fluid is translated through the periodic box or stored in reverse.
#[test]
fn the_dpd_field_passes_the_field_checks() {
    use testkit::field::{invariance, momentum_balance, Evaluation};
    let domain = Domain::periodic_cube(5.0).unwrap();
    let fluid = init::random_fluid(&domain, 3.0, 1.0, 23).unwrap();
    let at = Evaluation { dt: 0.04, ..Evaluation::default() };
    momentum_balance(&mut dpd(25.0, 4.5, 1.0), &fluid, &domain, &at).unwrap();
    invariance(|| Ok(dpd(25.0, 4.5, 1.0)), &fluid, &domain, &at, Vec3::new(1.7, -2.9, 0.45)).unwrap();
    // In a closed box the torques about the origin balance as well.
    let closed = Domain::new(Vec3::ZERO, Vec3::splat(5.0), [dpd_core::Boundary::Closed; 3]).unwrap();
    momentum_balance(&mut dpd(25.0, 4.5, 1.0), &fluid, &closed, &at).unwrap();
}

/// A pair list built for other particles, or a force accumulator too short, is refused with a
/// typed error naming what does not fit, before any write (the sweep's writes rely on it).
#[test]
fn mismatched_lists_and_accumulators_are_refused() {
    let domain = Domain::periodic_cube(5.0).unwrap();
    let mut particles = init::random_fluid(&domain, 3.0, 1.0, 5).unwrap();
    let mut field = dpd(25.0, 4.5, 1.0);
    let mut neighbor = VerletList::new(0.3).unwrap();
    let ids: Vec<ChannelId> = field.channels().into_iter().map(|s| neighbor.add_channel(s, &domain).unwrap()).collect();
    neighbor.update(&mut particles, &domain).unwrap();
    let ctx = StepContext::new(3, 0.04, 99, &domain);
    let field_error = |particles: &Particles, force: &mut [Vec3], field: &mut PairField<DpdKernel>| {
        let mut out = Accumulators { force, torque: &mut [], energy: 0.0, virial: 0.0 };
        match field.accumulate(&ctx, &particles.view(), Channels::new(&neighbor, &ids), &mut out) {
            Err(dpd_core::CoreError::OutOfRange { field, .. }) => Some(field),
            Err(other) => panic!("unexpected error {other}"),
            Ok(()) => None,
        }
    };
    let n = particles.len();
    assert_eq!(field_error(&particles, &mut vec![Vec3::ZERO; n], &mut field), None);
    assert_eq!(field_error(&particles, &mut vec![Vec3::ZERO; n - 1], &mut field), Some("force accumulator length"));
    // The same list handed the particles with one more pushed.
    let mut more = particles.clone();
    more.push(ParticleInit::new(Species(0), Vec3::splat(1.0))).unwrap();
    assert_eq!(field_error(&more, &mut vec![Vec3::ZERO; n + 1], &mut field), Some("particle count of the pair list"));
}

/// A law with history and torques for the adapter's bookkeeping: the pair remembers how many
/// steps it has been within range, and that count scales its force.
struct Aging {
    range: f64,
}

impl dpd_core::PairKernel for Aging {
    type History = f64;
    fn species_count(&self) -> u16 {
        1
    }
    fn cutoff(&self, _: Species, _: Species) -> Option<f64> {
        Some(self.range)
    }
    fn evaluate(&self, pair: &dpd_core::Pair, steps: &mut f64) -> dpd_core::PairResult {
        if pair.dist >= self.range {
            *steps = 0.0;
            return dpd_core::PairResult::default();
        }
        *steps += 1.0;
        let force = (1.0 + 0.1 * *steps) * (self.range - pair.dist) * pair.r / pair.dist
            + 0.01 * pair.i.angular_velocity.cross(pair.r);
        let lever = -0.5 * pair.r;
        dpd_core::PairResult {
            force,
            torque_i: lever.cross(force),
            torque_j: lever.cross(-force),
            energy: *steps,
            virial: pair.r.dot(force),
        }
    }
}

/// Forces and torques by stable id, the contacts each step read, and the longest row, of
/// `steps` steps of the aging law on rotating particles through `neighbor`, the particles
/// moving between steps.
fn aging_run(particles: &Particles, domain: &Domain, mut neighbor: impl Neighbor, steps: u64) -> AgingSteps {
    let mut field = PairField::new(Aging { range: 2.0 }).unwrap();
    let ids: Vec<ChannelId> = field.channels().into_iter().map(|s| neighbor.add_channel(s, domain).unwrap()).collect();
    let mut p = particles.clone();
    let mut out = Vec::new();
    for step in 0..steps {
        for k in 0..p.len() {
            let id = p.ids()[k] as f64;
            p.positions_mut()[k] += 0.04 * Vec3::new((id + step as f64).sin(), (2.0 * id).cos(), (0.5 * id).sin());
        }
        neighbor.update(&mut p, domain).unwrap();
        let longest = (0..p.len()).map(|i| neighbor.pairs(ids[0]).row(i).len()).max().unwrap_or(0);
        let (mut force, mut torque) = (vec![Vec3::ZERO; p.len()], vec![Vec3::ZERO; p.len()]);
        let mut acc = Accumulators { force: &mut force, torque: &mut torque, energy: 0.0, virial: 0.0 };
        let ctx = StepContext::new(step, 0.01, 5, domain);
        field.accumulate(&ctx, &p.view(), Channels::new(&neighbor, &ids), &mut acc).unwrap();
        let by_id = |v: &[Vec3]| (0..p.len() as u32).map(|id| v[p.index_of(id).unwrap()]).collect::<Vec<_>>();
        // The contacts this step read: committed by the step before, of pairs now in range (a
        // list holds on to contacts only while it lists their pair).
        let x = |id: u32| p.positions()[p.index_of(id).unwrap()];
        let mut read = field.history().1;
        read.retain(|e| domain.minimum_image(x(e.low) - x(e.high)).length() < 2.0);
        out.push((by_id(&force), by_id(&torque), read, longest));
    }
    out
}

type AgingSteps = Vec<(Vec<Vec3>, Vec<Vec3>, Vec<dpd_core::HistoryEntry<f64>>, usize)>;

/// Rotating particles at `density` in `domain` (seeded), for the aging law.
fn spinning_fluid(domain: &Domain, density: f64, seed: u64) -> Particles {
    let fluid = init::random_fluid(domain, density, 1.0, seed).unwrap();
    let mut p = Particles::new(1).unwrap();
    for (k, &x) in fluid.positions().iter().enumerate() {
        let spin = Vec3::new((k as f64).sin(), (k as f64).cos(), 0.3);
        p.push(ParticleInit::new(Species(0), x).inertia(1.0).angular_velocity(spin)).unwrap();
    }
    p
}

/// Runs of the aging law through two lists agree: the same contacts read at every step (more
/// than `least` after the first step: most pairs in range; some in contact since the start),
/// and the same forces and torques.
fn assert_same_runs(verlet: &AgingSteps, brute: &AgingSteps, least: usize) {
    for (step, (v, b)) in verlet.iter().zip(brute).enumerate() {
        assert!(v.2 == b.2, "step {step}: the contacts read differ ({} against {})", v.2.len(), b.2.len());
        if step > 0 {
            assert!(v.2.len() > least && v.2.iter().any(|e| e.state == step as f64), "step {step}: {}", v.2.len());
        }
        let scale = b.0.iter().map(|f| f.length()).fold(0.0, f64::max);
        for (a, c) in v.0.iter().zip(&b.0).chain(v.1.iter().zip(&b.1)) {
            assert!((*a - *c).length() <= 1e-11 * scale, "step {step}: {a} vs {c}");
        }
    }
}

#[test]
fn a_law_with_history_and_torques_gets_the_same_contacts_and_forces_through_any_list() {
    // Rows far longer than the sweep's batch of pending pairs (32), so a row's pairs are
    // evaluated in several batches and batches span rows.
    let domain = Domain::periodic_cube(7.0).unwrap();
    let p = spinning_fluid(&domain, 3.0, 23);
    let verlet = aging_run(&p, &domain, VerletList::new(0.5).unwrap(), 5);
    let brute = aging_run(&p, &domain, BruteForce::new(), 5);
    assert!(verlet[0].3 > 3 * 32, "longest Verlet row {}", verlet[0].3);
    assert_same_runs(&verlet, &brute, 20 * p.len());
}

/// In a box of several cells a side, the cell list's rows alternate between runs that are
/// direct (their separations taken without the minimum image) and runs that are not, several
/// to a block of the schedule: the sweep's windows split at each change and still read the
/// same contacts and give the same forces as the brute-force list, whose rows all image.
#[test]
fn a_law_with_history_gets_the_same_contacts_through_direct_and_imaged_rows() {
    let domain = Domain::periodic_cube(16.0).unwrap();
    let p = spinning_fluid(&domain, 1.0, 29);
    let mut list = VerletList::new(0.5).unwrap();
    let channel = list.add_channel(PairField::new(Aging { range: 2.0 }).unwrap().channels()[0], &domain).unwrap();
    list.update(&mut p.clone(), &domain).unwrap();
    let pairs = list.pairs(channel);
    let changes = (1..p.len()).filter(|&i| pairs.is_direct(i) != pairs.is_direct(i - 1)).count();
    assert!(changes > 2 * p.len().div_ceil(512), "{changes} changes of the direct flag over {} rows", p.len());
    let verlet = aging_run(&p, &domain, VerletList::new(0.5).unwrap(), 5);
    let brute = aging_run(&p, &domain, BruteForce::new(), 5);
    // About 17 pairs a particle in range at density 1.
    assert_same_runs(&verlet, &brute, 10 * p.len());
}

/// A law with history scans its list slot by slot and needs the row of each slot, which every
/// channel it declares asks for: a list built without them is refused with a typed error.
#[test]
fn a_law_with_history_refuses_a_list_without_slot_rows() {
    let domain = Domain::periodic_cube(5.0).unwrap();
    let mut particles = init::random_fluid(&domain, 3.0, 1.0, 8).unwrap();
    let mut field = PairField::new(Aging { range: 1.0 }).unwrap().named("aging");
    assert!(field.channels().iter().all(|spec| spec.slot_rows));
    for (asks, refused) in [(true, false), (false, true)] {
        let mut neighbor = BruteForce::new();
        let ids: Vec<ChannelId> = (field.channels().into_iter())
            .map(|spec| neighbor.add_channel(spec.with_slot_rows(asks), &domain).unwrap())
            .collect();
        neighbor.update(&mut particles, &domain).unwrap();
        assert_eq!(neighbor.pairs(ids[0]).slot_rows().is_some(), asks);
        let mut force = vec![Vec3::ZERO; particles.len()];
        let mut out = Accumulators { force: &mut force, torque: &mut [], energy: 0.0, virial: 0.0 };
        let ctx = StepContext::new(3, 0.01, 99, &domain);
        match field.accumulate(&ctx, &particles.view(), Channels::new(&neighbor, &ids), &mut out) {
            Err(dpd_core::CoreError::MissingSlotRows { field }) => assert!(refused && field == "aging"),
            Err(other) => panic!("unexpected error {other}"),
            Ok(()) => assert!(!refused),
        }
    }
}

/// A law with history whose evaluation runs a whole other sweep of a law with history on its own
/// thread (as a kernel doing pair work of its own would): the inner sweeps find the thread's
/// staging of pending pairs in use by the outer one and work without it.
struct Nesting {
    inner: Box<dyn Fn() -> Vec<Vec3> + Send + Sync>,
    inner_results: std::sync::Mutex<Vec<Vec<Vec3>>>,
}

impl dpd_core::PairKernel for Nesting {
    type History = f64;
    fn species_count(&self) -> u16 {
        1
    }
    fn cutoff(&self, _: Species, _: Species) -> Option<f64> {
        Some(1.0)
    }
    fn evaluate(&self, pair: &dpd_core::Pair, steps: &mut f64) -> dpd_core::PairResult {
        if pair.dist >= 1.0 {
            *steps = 0.0;
            return dpd_core::PairResult::default();
        }
        *steps += 1.0;
        let mut results = self.inner_results.lock().unwrap();
        if results.len() < 3 {
            results.push((self.inner)());
        }
        let force = (1.0 - pair.dist) * pair.r / pair.dist;
        dpd_core::PairResult { force, virial: pair.r.dot(force), ..Default::default() }
    }
}

#[test]
fn a_sweep_with_history_nested_in_another_on_one_thread_gives_its_own_results() {
    let domain = Domain::periodic_cube(6.0).unwrap();
    let inner_particles = init::random_fluid(&domain, 3.0, 1.0, 31).unwrap();
    // The inner sweep: the aging law over a fluid, from no history (a new field each time).
    let inner_domain = domain.clone();
    let inner = move || {
        let mut p = inner_particles.clone();
        let mut field = PairField::new(Aging { range: 1.5 }).unwrap();
        evaluate(&mut field, &mut p, &inner_domain, VerletList::new(0.3).unwrap()).0
    };
    let alone = inner();
    assert!(alone.iter().any(|f| f.length() > 0.0));
    let outer_particles = init::random_fluid(&domain, 3.0, 1.0, 32).unwrap();
    let mut nesting = PairField::new(Nesting { inner: Box::new(inner), inner_results: Default::default() }).unwrap();
    let mut outer = outer_particles.clone();
    let nested = evaluate(&mut nesting, &mut outer, &domain, VerletList::new(0.3).unwrap());
    // The outer forces are those of the same law without the nesting.
    let mut plain = PairField::new(Nesting { inner: Box::new(Vec::new), inner_results: Default::default() }).unwrap();
    let mut outer = outer_particles.clone();
    assert_eq!(nested, evaluate(&mut plain, &mut outer, &domain, VerletList::new(0.3).unwrap()));
    let results = nesting.kernel().inner_results.lock().unwrap();
    assert_eq!(results.len(), 3);
    assert!(results.iter().all(|r| *r == alone), "a nested sweep gave other forces");
}
