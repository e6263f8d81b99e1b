//! Cell and Verlet lists against the brute-force reference on random boxes: several sizes,
//! densities, cutoffs and boundary kinds, with particles on the box faces, species groups,
//! cross-group channels and boxes too small for a half stencil.

use dpd_core::neighbor::{CellList, ChannelSpec, Groups, PairList, SpeciesSet};
use dpd_core::{
    Boundary, BruteForce, Domain, Neighbor, ParticleInit, Particles, RadiusCutoff, Species, Vec3, VerletList,
};
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// Random particles of three species; some sit exactly on the lower faces, some just below the upper ones.
fn random_particles(domain: &Domain, n: usize, seed: u64) -> Particles {
    random_particles_of(domain, n, seed, |k| k % 3)
}

/// [`random_particles`] with particle k of species `species(k)` (below 3).
fn random_particles_of(domain: &Domain, n: usize, seed: u64, species: impl Fn(usize) -> usize) -> Particles {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut p = Particles::new(3).unwrap();
    let (lo, len) = (domain.lo(), domain.lengths());
    for k in 0..n {
        let mut u = Vec3::new(rng.random(), rng.random(), rng.random());
        match k % 10 {
            0 => u.x = 0.0,
            1 => u.y = 1.0 - 1e-12,
            2 => u.z = 0.0,
            _ => {}
        }
        p.push(ParticleInit::new(Species(species(k) as u16), lo + u * len)).unwrap();
    }
    p
}

fn brute(p: &Particles, domain: &Domain, spec: &ChannelSpec) -> Vec<(u32, u32)> {
    let mut list = PairList::default();
    BruteForce::build(p, domain, spec, &mut list);
    list.canonical_pairs()
}

fn cells(p: &Particles, domain: &Domain, spec: &ChannelSpec) -> Vec<(u32, u32)> {
    let mut list = PairList::default();
    CellList::new().build(p, domain, spec, spec.cutoff, &mut list);
    list.canonical_pairs()
}

fn domain_of(edges: Vec3, closed_z: bool) -> Domain {
    let z = if closed_z { Boundary::Closed } else { Boundary::Periodic };
    Domain::new(
        Vec3::new(-1.0, 2.0, 0.5),
        Vec3::new(-1.0, 2.0, 0.5) + edges,
        [Boundary::Periodic, Boundary::Periodic, z],
    )
    .unwrap()
}

fn groups() -> impl Strategy<Value = Groups> {
    prop_oneof![
        Just(Groups::Within(SpeciesSet::ALL)),
        Just(Groups::Within(SpeciesSet::of(&[Species(0), Species(2)]))),
        Just(Groups::Between(SpeciesSet::of(&[Species(1)]), SpeciesSet::of(&[Species(0), Species(2)]))),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Linked cells give exactly the brute-force pair set.
    #[test]
    fn cell_list_equals_brute_force(ex in 2.0..9.0f64, ey in 2.0..9.0f64, ez in 2.0..9.0f64,
                                    density in 0.5..4.0f64, cutoff in 0.3..1.0f64, closed_z in any::<bool>(),
                                    groups in groups(), excluded in 0u64..8, seed in any::<u64>()) {
        let domain = domain_of(Vec3::new(ex, ey, ez), closed_z);
        let n = (density * domain.volume()) as usize;
        let p = random_particles(&domain, n, seed);
        let spec = ChannelSpec::within(SpeciesSet::ALL, cutoff).excluding(SpeciesSet(excluded));
        let spec = ChannelSpec { groups, ..spec };
        prop_assert_eq!(cells(&p, &domain, &spec), brute(&p, &domain, &spec));
    }

    /// The Verlet list (with skin and re-sorting) holds every pair within the cutoff after the
    /// particles moved, rebuilding when needed, and never lists a pair twice.
    #[test]
    fn verlet_list_covers_brute_force_after_moves(edge in 3.0..8.0f64, skin in 0.0..0.6f64, step in 0.01..0.4f64,
                                                 seed in any::<u64>()) {
        let domain = Domain::periodic_cube(edge).unwrap();
        let mut p = random_particles(&domain, (3.0 * domain.volume()) as usize, seed);
        let spec = ChannelSpec::within(SpeciesSet::ALL, 1.0);
        let mut verlet = VerletList::new(skin).unwrap();
        let id = verlet.add_channel(spec, &domain).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ 1);
        for round in 0..8 {
            verlet.update(&mut p, &domain).unwrap();
            let listed = verlet.pairs(id).canonical_pairs();
            let mut dedup = listed.clone();
            dedup.dedup();
            prop_assert_eq!(dedup.len(), listed.len(), "a pair is listed twice");
            let exact = brute(&p, &domain, &spec);
            let missing: Vec<_> = exact.iter().filter(|q| listed.binary_search(q).is_err()).collect();
            prop_assert!(missing.is_empty(), "round {}: {} pairs missing", round, missing.len());
            // Move every particle by up to `step` / 2 along each axis: small steps leave the
            // lists in place for several rounds, large ones force rebuilds.
            for x in p.positions_mut() {
                *x += Vec3::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5) * step;
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// Channels holding nearly every particle search the re-sort's grid (through more of its
    /// cells for a longer cutoff, where the box holds enough of them) and drop the few others
    /// (grains) from the rows whose stencil holds one: every list is still exactly the
    /// brute-force one, whether a build searched the grid or binned its own cells.
    #[test]
    fn channels_of_nearly_every_particle_on_the_resort_grid_are_exact(edge in 9.5..13.0f64, every in 9usize..300,
                                                                     seed in any::<u64>()) {
        let domain = domain_of(Vec3::new(edge, 0.8 * edge, edge), true);
        let mut p = random_particles_of(&domain, (3.0 * domain.volume()) as usize, seed,
                                        |k| if k % every == 0 { 1 } else { 0 });
        let (fluid, grains) = (SpeciesSet::of(&[Species(0)]), SpeciesSet::of(&[Species(1)]));
        let specs = [
            ChannelSpec::between(grains, fluid, 3.7),
            ChannelSpec::within(fluid, 1.0),
            ChannelSpec::within(grains, 2.5),
            ChannelSpec::within(fluid, 2.2),
            ChannelSpec::between(grains, fluid, 1.8),
        ];
        let mut verlet = VerletList::new(0.0).unwrap();
        let ids: Vec<_> = specs.iter().map(|&spec| verlet.add_channel(spec, &domain).unwrap()).collect();
        for round in 0..2 {
            verlet.update(&mut p, &domain).unwrap();
            for (spec, &id) in specs.iter().zip(&ids) {
                prop_assert_eq!(verlet.pairs(id).canonical_pairs(), brute(&p, &domain, spec), "round {}: {:?}", round, spec);
            }
            for x in p.positions_mut() {
                x.x += 0.3;
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// A few grains of several radii searching a fluid through three layers of the re-sort's
    /// cells under a solid-fluid radius rule: each grain's stencil is cut to its own search
    /// radius around it, and each row still lists exactly the fluid particles closer than
    /// rule(its radius, the largest fluid radius) + skin, on periodic and closed axes.
    #[test]
    fn grain_rows_cut_to_their_own_radius_on_the_resort_grid_are_exact(edge in 8.0..11.0f64, every in 9usize..200,
                                                                       skin in 0.0..0.3f64, closed_z in any::<bool>(),
                                                                       seed in any::<u64>()) {
        let domain = domain_of(Vec3::new(edge, 0.9 * edge, edge), closed_z);
        let fluid_only = random_particles_of(&domain, (3.0 * domain.volume()) as usize, seed, |_| 0);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x5eed);
        let mut p = Particles::new(2).unwrap();
        for (k, &x) in fluid_only.positions().iter().enumerate() {
            let init = if k % every == 0 {
                ParticleInit::new(Species(1), x).radius(0.3 + 1.3 * rng.random::<f64>())
            } else {
                ParticleInit::new(Species(0), x)
            };
            p.push(init).unwrap();
        }
        let (grains, fluid) = (SpeciesSet::of(&[Species(1)]), SpeciesSet::of(&[Species(0)]));
        let rule = RadiusCutoff { slope: 1.249, offset: 0.369 };
        // Reaches 2.4-2.7: three layers of cells 1 + skin wide, searched on the grid the fluid's
        // channel (the finest) leaves.
        let cutoff = rule.distance(1.6, 0.0);
        let spec = ChannelSpec::between(grains, fluid, cutoff).with_radius_rule(Some(rule));
        let mut verlet = VerletList::new(skin).unwrap();
        let _fluid = verlet.add_channel(ChannelSpec::within(fluid, 1.0), &domain).unwrap();
        let id = verlet.add_channel(spec, &domain).unwrap();
        verlet.update(&mut p, &domain).unwrap();
        let largest_fluid = (0..p.len()).filter(|&i| p.species()[i] == Species(0)).map(|i| p.radii()[i]).fold(0.0, f64::max);
        let radius = cutoff + skin;
        let within_bound = |a: usize, b: usize| {
            let bound = (rule.distance(p.radii()[a], largest_fluid) + skin).max(0.0);
            domain.minimum_image(p.positions()[a] - p.positions()[b]).length_squared() < (bound * bound).min(radius * radius)
        };
        let expected: Vec<(u32, u32)> = brute(&p, &domain, &ChannelSpec::between(grains, fluid, radius))
            .into_iter()
            .filter(|&(a, b)| {
                let (grain, other) = if p.species()[a as usize] == Species(1) { (a, b) } else { (b, a) };
                within_bound(grain as usize, other as usize)
            })
            .collect();
        prop_assert!(!expected.is_empty());
        prop_assert_eq!(verlet.pairs(id).canonical_pairs(), expected);
    }
}

/// Checks that every pair of a direct row of `list` within `cutoff` (by the minimum image) is
/// its own minimum image, bitwise; returns how many rows are direct.
fn check_direct_rows(list: &PairList, p: &Particles, domain: &Domain, cutoff: f64) -> Result<usize, TestCaseError> {
    let x = p.positions();
    let mut direct = 0;
    for i in 0..list.particle_count() {
        if !list.is_direct(i) {
            continue;
        }
        direct += 1;
        for &j in &list.partners()[list.row(i)] {
            let d = x[i] - x[j as usize];
            let image = domain.minimum_image(d);
            if image.length() < cutoff {
                prop_assert_eq!(d, image, "row {} partner {}: a direct row needs an image", i, j);
            }
        }
    }
    Ok(direct)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// The rows a Verlet list marks direct need no minimum image while the list stands (the
    /// particles moving within the skin), with or without re-sorting, closed or periodic z, for
    /// species groups and cross-group channels; in boxes five cells wide many rows are direct.
    #[test]
    fn direct_rows_need_no_minimum_image(ex in 3.0..9.0f64, ey in 3.0..9.0f64, ez in 3.0..9.0f64,
                                         skin in 0.0..0.5f64, closed_z in any::<bool>(), sort in any::<bool>(),
                                         groups in groups(), seed in any::<u64>()) {
        let domain = domain_of(Vec3::new(ex, ey, ez), closed_z);
        let mut p = random_particles(&domain, (3.0 * domain.volume()) as usize, seed);
        let spec = ChannelSpec { groups, ..ChannelSpec::within(SpeciesSet::ALL, 0.8) };
        let mut verlet = VerletList::new(skin).unwrap();
        if !sort {
            verlet = verlet.without_sorting();
        }
        let id = verlet.add_channel(spec, &domain).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ 7);
        for _ in 0..6 {
            verlet.update(&mut p, &domain).unwrap();
            let list = verlet.pairs(id);
            let direct = check_direct_rows(list, &p, &domain, spec.cutoff)?;
            let wide = (0..3).all(|k| !domain.is_periodic(k) || domain.lengths()[k] >= 5.0 * (spec.cutoff + skin));
            if wide && groups == Groups::Within(SpeciesSet::ALL) {
                prop_assert!(direct * 8 > list.particle_count(), "{} direct rows of {}", direct, list.particle_count());
            }
            let (lo, hi) = (domain.lo().z, domain.lo().z + domain.lengths().z);
            for x in p.positions_mut() {
                *x += Vec3::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5) * 0.3;
                if closed_z {
                    x.z = x.z.clamp(lo, hi - 1e-9);
                }
            }
        }
    }

    /// Particles stored cell by cell (as a re-sort leaves them) but some outside the periodic box
    /// by a box length: the build must not scan them in place as if inside, and still finds
    /// exactly the brute-force pairs.
    #[test]
    fn sorted_particles_partly_outside_the_box_give_the_brute_force_pairs(edge in 3.5..8.0f64, groups in groups(),
            seed in any::<u64>(), shifted in 0usize..7, excluded in 0u64..8) {
        let domain = Domain::periodic_cube(edge).unwrap();
        let mut p = random_particles(&domain, (3.0 * domain.volume()) as usize, seed);
        let spec = ChannelSpec { groups, ..ChannelSpec::within(SpeciesSet::ALL, 1.0).excluding(SpeciesSet(excluded)) };
        let mut verlet = VerletList::new(0.0).unwrap();
        verlet.add_channel(spec, &domain).unwrap();
        prop_assert!(verlet.update(&mut p, &domain).unwrap().reordered);
        let n = p.len();
        for x in p.positions_mut().iter_mut().skip(shifted * n / 7).step_by(5) {
            x.y -= edge;
        }
        prop_assert_eq!(cells(&p, &domain, &spec), brute(&p, &domain, &spec));
    }

    /// A box whose lower corner is not the origin, where wrapping a position just below it gives
    /// one that wraps again (lo + u rounds up to hi): the re-sort's grid cannot be scanned in
    /// place, and the build falls back to binned copies with the pairs still exact.
    #[test]
    fn a_re_sort_whose_wrapped_positions_wrap_again_gives_the_brute_force_pairs(seed in any::<u64>(), skin in 0.0..0.4f64) {
        let lo = Vec3::splat(1.1);
        let domain = Domain::new(lo, lo + Vec3::splat(5.0), [Boundary::Periodic; 3]).unwrap();
        let unstable = (1..10_000)
            .map(|k| Vec3::new(lo.x - k as f64 * 1e-16, 3.0, 3.0))
            .find(|&x| domain.wrap(domain.wrap(x)) != domain.wrap(x));
        prop_assert!(unstable.is_some(), "no position found whose wrap wraps again");
        let mut p = random_particles(&domain, 375, seed);
        p.positions_mut()[11] = unstable.unwrap();
        let spec = ChannelSpec::within(SpeciesSet::ALL, 1.0);
        let mut verlet = VerletList::new(skin).unwrap();
        let id = verlet.add_channel(spec, &domain).unwrap();
        prop_assert!(verlet.update(&mut p, &domain).unwrap().reordered);
        let listed: Vec<_> = verlet.pairs(id).canonical_pairs();
        let distance = |a: u32, b: u32| domain.minimum_image(p.positions()[a as usize] - p.positions()[b as usize]).length();
        let within: Vec<_> = listed.iter().copied().filter(|&(a, b)| distance(a, b) < spec.cutoff).collect();
        prop_assert_eq!(within, brute(&p, &domain, &spec));
    }

    /// A cell list built from positions outside the periodic box (half the particles one box
    /// length off along x) marks no row direct whose partners' separations need an image.
    #[test]
    fn rows_over_unwrapped_positions_are_not_direct(edge in 4.0..8.0f64, groups in groups(), seed in any::<u64>()) {
        let domain = Domain::periodic_cube(edge).unwrap();
        let mut p = random_particles(&domain, (3.0 * domain.volume()) as usize, seed);
        for x in p.positions_mut().iter_mut().step_by(2) {
            x.x += edge;
        }
        let spec = ChannelSpec { groups, ..ChannelSpec::within(SpeciesSet::ALL, 1.0) };
        let mut list = PairList::default();
        CellList::new().build(&p, &domain, &spec, spec.cutoff, &mut list);
        check_direct_rows(&list, &p, &domain, spec.cutoff)?;
    }
}

/// The rebuild check over many particles (its pieces of 4,096): the two largest displacements
/// decide, whether they lie in one piece or in two, whichever holds the larger, and when the two
/// are equal.
#[test]
fn the_two_largest_displacements_decide_across_and_within_pieces() {
    let domain = Domain::periodic_cube(20.0).unwrap();
    let particles = random_particles(&domain, 20_000, 4);
    // (storage index after the first build's re-sort, move), and whether they exceed the skin.
    let cases: [(&[(usize, f64)], bool); 8] = [
        (&[(100, 0.39)], false),
        (&[(100, 0.39), (15_000, 0.005)], false),
        (&[(100, 0.2), (15_000, 0.21)], true),
        (&[(15_000, 0.2), (100, 0.21)], true),
        (&[(100, 0.2), (101, 0.21)], true),
        (&[(100, 0.21), (15_000, 0.21)], true),
        (&[(4_000, 0.21), (4_001, 0.21)], true),
        (&[(100, 0.1), (15_000, 0.1), (19_999, 0.25), (4_096, 0.14)], false),
    ];
    for (moves, exceeds) in cases {
        let mut p = particles.clone();
        let mut verlet = VerletList::new(0.4).unwrap();
        verlet.add_channel(ChannelSpec::within(SpeciesSet::ALL, 1.0), &domain).unwrap();
        assert!(verlet.update(&mut p, &domain).unwrap().rebuilt);
        for &(i, by) in moves {
            p.positions_mut()[i].z += by;
        }
        assert_eq!(verlet.update(&mut p, &domain).unwrap().rebuilt, exceeds, "moves {moves:?}");
    }
}

#[test]
fn verlet_skips_rebuild_for_small_moves_and_rebuilds_for_large_ones() {
    let domain = Domain::periodic_cube(6.0).unwrap();
    let mut p = random_particles(&domain, 500, 9);
    let mut verlet = VerletList::new(0.4).unwrap();
    verlet.add_channel(ChannelSpec::within(SpeciesSet::ALL, 1.0), &domain).unwrap();
    assert!(verlet.update(&mut p, &domain).unwrap().rebuilt);
    // One particle may move almost the whole skin while the others stand still...
    p.positions_mut()[3].x += 0.39;
    assert!(!verlet.update(&mut p, &domain).unwrap().rebuilt);
    // ...but two moving by 0.2 and 0.21 together exceed it.
    p.positions_mut()[3].x -= 0.19;
    p.positions_mut()[8].y -= 0.21;
    let report = verlet.update(&mut p, &domain).unwrap();
    assert!(report.rebuilt && report.reordered);
    assert_eq!(verlet.rebuild_count(), 2);
    let perm = verlet.last_permutation().unwrap();
    let mut sorted = perm.to_vec();
    sorted.sort_unstable();
    assert_eq!(sorted, (0..500).collect::<Vec<u32>>());
}

#[test]
fn the_list_is_the_same_for_any_thread_count() {
    let domain = Domain::periodic_cube(12.0).unwrap();
    let p = random_particles(&domain, 5000, 33);
    let spec = ChannelSpec::within(SpeciesSet::ALL, 1.3);
    let build = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut list = PairList::default();
            CellList::new().build(&p, &domain, &spec, spec.cutoff, &mut list);
            list
        })
    };
    let one = build(1);
    assert!(one.len() > 10_000 && one.phase_count() > 1);
    let direct = |list: &PairList| (0..list.particle_count()).map(|i| list.is_direct(i)).collect::<Vec<_>>();
    // Nine cells a side: 54 % of the cells have a half stencil inside the box (a tenth of the
    // particles lie on each of three faces).
    assert!(direct(&one).iter().filter(|&&d| d).count() > 2000);
    for threads in [2, 3] {
        let other = build(threads);
        assert_eq!(one, other);
        assert_eq!(direct(&one), direct(&other), "direct rows on {threads} threads");
    }
}

#[test]
fn rebuilding_on_several_threads_gives_the_one_thread_list_whatever_the_last_build_held() {
    // A rebuild on several threads sizes each piece of rows' region of the partner array by the
    // pairs the same rows had at the last build. A uniform box, then a dense clump of the first
    // rows, then of the last rows, then a uniform box again: regions overflow by far or are
    // left nearly empty, pieces move down and up when the regions are closed up.
    let domain = Domain::periodic_cube(12.0).unwrap();
    let uniform = random_particles(&domain, 6000, 35);
    let clumped = |rows: std::ops::Range<usize>| {
        let mut p = uniform.clone();
        let lo = domain.lo();
        for x in &mut p.positions_mut()[rows] {
            *x = lo + (*x - lo) * 0.25;
        }
        p
    };
    let configurations = [uniform.clone(), clumped(0..1500), clumped(4500..6000), random_particles(&domain, 6000, 36)];
    let spec = ChannelSpec::within(SpeciesSet::ALL, 1.1);
    let direct = |list: &PairList| (0..list.particle_count()).map(|i| list.is_direct(i)).collect::<Vec<_>>();
    let fresh_on_one_thread: Vec<PairList> = configurations
        .iter()
        .map(|p| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
            let mut list = PairList::default();
            pool.install(|| CellList::new().build(p, &domain, &spec, spec.cutoff, &mut list));
            list
        })
        .collect();
    let counts: Vec<usize> = fresh_on_one_thread.iter().map(PairList::len).collect();
    assert!(counts[1] > 2 * counts[0] && counts[2] > 2 * counts[0], "clumps hold most pairs: {counts:?}");
    for threads in [2, 3] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let (mut cells, mut list) = (CellList::new(), PairList::default());
        for round in 0..2 {
            for (k, p) in configurations.iter().enumerate() {
                pool.install(|| cells.build(p, &domain, &spec, spec.cutoff, &mut list));
                let reference = &fresh_on_one_thread[k];
                assert_eq!(&list, reference, "configuration {k}, round {round}, {threads} threads");
                assert_eq!(direct(&list), direct(reference), "direct rows of configuration {k}, {threads} threads");
                assert_eq!(list.canonical_pairs(), brute(p, &domain, &spec));
            }
        }
    }
}

#[test]
fn binning_in_parallel_pieces_gives_the_same_cells_and_lists() {
    // 9,000 particles bin in three pieces on three threads; a cross-group channel bins only
    // species 0 and 2, so the pieces hold unbinned particles too.
    let domain = Domain::periodic_cube(12.0).unwrap();
    let p = random_particles(&domain, 9000, 34);
    let between = ChannelSpec::between(SpeciesSet::of(&[Species(1)]), SpeciesSet::of(&[Species(0), Species(2)]), 1.1);
    let within = ChannelSpec::within(SpeciesSet::ALL, 0.9);
    let build = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut cells = CellList::new();
            [&between, &within].map(|spec| {
                let mut list = PairList::default();
                cells.build(&p, &domain, spec, spec.cutoff, &mut list);
                (list, cells.order().to_vec())
            })
        })
    };
    let one = build(1);
    assert_eq!(one[0].0.canonical_pairs(), brute(&p, &domain, &between));
    assert_eq!(one[0].1.len(), 6000, "species 0 and 2 binned");
    assert_eq!(one[1].1.len(), 9000);
    for threads in [2, 3] {
        assert_eq!(one, build(threads), "lists and cell order on {threads} threads");
    }
}

#[test]
fn small_periodic_boxes_use_the_full_stencil_correctly() {
    // Two and one cells along some axes: offsets -1 and +1 alias; each pair must still appear once.
    for edges in [Vec3::new(2.0, 2.5, 7.0), Vec3::new(2.0, 2.0, 2.0), Vec3::new(5.9, 2.1, 3.0)] {
        let domain = Domain::periodic(edges).unwrap();
        let p = random_particles(&domain, 200, 4);
        for cutoff in [0.7, 1.0] {
            let spec = ChannelSpec::within(SpeciesSet::ALL, cutoff);
            assert_eq!(cells(&p, &domain, &spec), brute(&p, &domain, &spec), "edges {edges}");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// A fluid channel whose particles are nearly all (one solid in 16 or 40 here): the Verlet
    /// list builds it on the re-sort's grid of every particle and drops the solids from each
    /// row, even when a coarser channel was added first. The list is pair for pair, in order,
    /// the one a fresh build over the fluid's own cells gives, and holds no solid.
    #[test]
    fn a_fluid_channel_among_few_solids_is_built_on_the_resort_grid(edge in 5.5..9.0f64, skin in 0.0..0.5f64,
                                                                   one_in in prop_oneof![Just(16usize), Just(40)],
                                                                   seed in any::<u64>()) {
        let domain = Domain::periodic_cube(edge).unwrap();
        let n = (3.0 * domain.volume()) as usize;
        let mut p = random_particles_of(&domain, n, seed, |k| usize::from(k % one_in == 5));
        let (fluid, solid) = (SpeciesSet::of(&[Species(0)]), SpeciesSet::of(&[Species(1)]));
        let fluid_spec = ChannelSpec::within(fluid, 1.0);
        let mut verlet = VerletList::new(skin).unwrap();
        verlet.add_channel(ChannelSpec::between(solid, fluid, 2.2), &domain).unwrap();
        let ff = verlet.add_channel(fluid_spec, &domain).unwrap();
        verlet.update(&mut p, &domain).unwrap();
        let listed: Vec<(u32, u32)> = verlet.pairs(ff).iter().collect();
        let mut fresh = PairList::default();
        CellList::new().build(&p, &domain, &fluid_spec, 1.0 + skin, &mut fresh);
        prop_assert_eq!(&listed, &fresh.iter().collect::<Vec<_>>());
        prop_assert!(listed.iter().all(|&(a, b)| p.species()[a as usize] == Species(0) && p.species()[b as usize] == Species(0)));
        let wide = ChannelSpec::within(fluid, 1.0 + skin);
        prop_assert_eq!(verlet.pairs(ff).canonical_pairs(), brute(&p, &domain, &wide));
    }
}

#[test]
fn a_long_cross_group_cutoff_leaves_the_fluid_channel_alone() {
    // Species 1 = a few "solids" with a 3.0 range to the fluid; the fluid-fluid channel keeps r_c = 1.
    let domain = Domain::periodic_cube(8.0).unwrap();
    let p = random_particles(&domain, 1500, 21);
    let fluid = SpeciesSet::of(&[Species(0), Species(2)]);
    let solid = SpeciesSet::of(&[Species(1)]);
    let mut verlet = VerletList::new(0.3).unwrap();
    let mut q = p.clone();
    let ff = verlet.add_channel(ChannelSpec::within(fluid, 1.0), &domain).unwrap();
    let sf = verlet.add_channel(ChannelSpec::between(solid, fluid, 3.0), &domain).unwrap();
    verlet.update(&mut q, &domain).unwrap();
    let fluid_pairs = verlet.pairs(ff).canonical_pairs();
    // Within 1.0 + skin only: nothing in the fluid list is farther than 1.3.
    for &(a, b) in &fluid_pairs {
        let d = domain.minimum_image(q.positions()[a as usize] - q.positions()[b as usize]).length();
        assert!(d < 1.3 + 1e-12);
    }
    assert_eq!(
        brute(&q, &domain, &ChannelSpec::between(solid, fluid, 3.0)).len(),
        verlet
            .pairs(sf)
            .iter()
            .filter(|&(a, b)| {
                domain.minimum_image(q.positions()[a as usize] - q.positions()[b as usize]).length() < 3.0
            })
            .count()
    );
    for (a, b) in verlet.pairs(sf).iter() {
        assert_eq!(q.species()[a as usize], Species(1));
        assert_ne!(q.species()[b as usize], Species(1));
    }
}

#[test]
fn bad_channels_are_rejected() {
    let domain = Domain::periodic(Vec3::new(10.0, 1.9, 10.0)).unwrap();
    let mut verlet = VerletList::new(0.3).unwrap();
    assert!(matches!(
        verlet.add_channel(ChannelSpec::within(SpeciesSet::ALL, 1.0), &domain),
        Err(dpd_core::CoreError::BoxTooSmall { axis: 'y', .. })
    ));
    let cube = Domain::periodic_cube(10.0).unwrap();
    let overlapping = ChannelSpec::between(SpeciesSet::of(&[Species(0)]), SpeciesSet::ALL, 1.0);
    assert!(matches!(
        verlet.add_channel(overlapping, &cube),
        Err(dpd_core::CoreError::OverlappingGroups { species: 0 })
    ));
    assert!(verlet.add_channel(ChannelSpec::within(SpeciesSet::ALL, 0.0), &cube).is_err());
    assert!(VerletList::new(-0.1).is_err());
}

#[test]
fn particles_outside_a_closed_axis_are_an_error() {
    let domain = domain_of(Vec3::splat(5.0), true);
    let mut p = random_particles(&domain, 50, 2);
    p.positions_mut()[7].z = domain.hi().z + 0.5;
    let mut verlet = VerletList::new(0.3).unwrap();
    verlet.add_channel(ChannelSpec::within(SpeciesSet::ALL, 1.0), &domain).unwrap();
    assert!(matches!(verlet.update(&mut p, &domain), Err(dpd_core::CoreError::OutsideBox { id: 7, axis: 'z', .. })));
}

/// The memory report counts at least what the arrays must hold: per particle its id, species,
/// position, velocity, force, mass, inverse mass and radius; per listed pair its partner index.
#[test]
fn heap_bytes_cover_the_particle_arrays_and_the_pair_list() {
    use dpd_core::{init, ChannelSpec, Domain, Neighbor, SpeciesSet, VerletList};
    let domain = Domain::periodic_cube(8.0).unwrap();
    let mut particles = init::random_fluid(&domain, 3.0, 1.0, 4).unwrap();
    let mut lists = VerletList::new(0.5).unwrap();
    let channel = lists.add_channel(ChannelSpec::within(SpeciesSet::ALL, 1.0), &domain).unwrap();
    lists.update(&mut particles, &domain).unwrap();
    let n = particles.len();
    assert!(particles.heap_bytes() >= n * (4 + 2 + 3 * 24 + 3 * 8));
    let pairs = lists.pairs(channel).len();
    assert!(pairs > 10 * n, "{pairs} pairs for {n} particles");
    assert!(lists.heap_bytes() >= 4 * pairs + 24 * n, "{} bytes", lists.heap_bytes());
}

#[test]
fn rebuilds_on_two_threads_keep_one_copy_of_the_partners() {
    // Each piece of rows of a parallel rebuild writes into its own region of the list's partner
    // array: the grid rebuilt on two threads holds no second copy of the partners, only a few
    // overflowing rows at most, over a grid built on one.
    let domain = Domain::periodic_cube(16.0).unwrap();
    let spec = ChannelSpec::within(SpeciesSet::ALL, 1.5);
    let on = |threads: usize| rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    let (mut cells, mut list) = (CellList::new(), PairList::default());
    for seed in 0..4 {
        let p = random_particles(&domain, 12_000, 40 + seed);
        on(2).install(|| cells.build(&p, &domain, &spec, spec.cutoff, &mut list));
        let mut one_thread = CellList::new();
        on(1).install(|| one_thread.build(&p, &domain, &spec, spec.cutoff, &mut PairList::default()));
        let (grid, alone, partners) = (cells.heap_bytes(), one_thread.heap_bytes(), 4 * list.len());
        assert!(
            grid < alone + partners / 16,
            "build {seed}: grid {grid} bytes (one thread {alone}), partners {partners}"
        );
    }
}

#[test]
fn a_radius_rule_keeps_every_interacting_pair_and_drops_those_beyond_rule_and_skin() {
    // Grains (species 1) of radii 0.2-1.2 among point particles: a solid-fluid rule (the grain's
    // range grows with its radius) and a contact rule (the sum of the radii) within the grains.
    let domain = Domain::periodic_cube(14.0).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(77);
    let mut p = Particles::new(2).unwrap();
    for k in 0..3000 {
        let x = domain.lo() + Vec3::new(rng.random(), rng.random(), rng.random()) * domain.lengths();
        let init = if k % 10 == 0 {
            ParticleInit::new(Species(1), x).radius(0.2 + rng.random::<f64>())
        } else {
            ParticleInit::new(Species(0), x)
        };
        p.push(init).unwrap();
    }
    let (grains, fluid) = (SpeciesSet::of(&[Species(1)]), SpeciesSet::of(&[Species(0)]));
    let skin = 0.3;
    let solid_fluid = RadiusCutoff { slope: 1.249, offset: 0.369 };
    let contact = RadiusCutoff { slope: 1.0, offset: 0.0 };
    let largest = p.radii().iter().copied().fold(0.0, f64::max);
    // The largest partner radius: the fluid's 0 between groups, the largest grain's within.
    for (spec, rule, largest_partner) in [
        (ChannelSpec::between(grains, fluid, solid_fluid.distance(largest, 0.0)), solid_fluid, 0.0),
        (ChannelSpec::within(grains, contact.distance(largest, largest)), contact, largest),
    ] {
        let spec = spec.with_radius_rule(Some(rule));
        let mut list = PairList::default();
        CellList::new().build(&p, &domain, &spec, spec.cutoff + skin, &mut list);
        let listed = list.canonical_pairs();
        let distance =
            |a: u32, b: u32| domain.minimum_image(p.positions()[a as usize] - p.positions()[b as usize]).length();
        let rule_of = |a: u32, b: u32| rule.distance(p.radii()[a as usize], p.radii()[b as usize]);
        // Every pair the rule lets interact is listed ...
        let interacting: Vec<(u32, u32)> =
            brute(&p, &domain, &spec).into_iter().filter(|&(a, b)| distance(a, b) < rule_of(a, b)).collect();
        assert!(interacting.len() > 100, "{}", interacting.len());
        assert!(interacting.iter().all(|pair| listed.binary_search(pair).is_ok()));
        // ... and none beyond rule(its larger radius, the largest partner) + skin (between the
        // groups, its own rule + skin), nor beyond cutoff + skin.
        for &(a, b) in &listed {
            let larger = p.radii()[a as usize].max(p.radii()[b as usize]);
            assert!(distance(a, b) < rule.distance(larger, largest_partner) + skin);
            assert!(distance(a, b) < spec.cutoff + skin);
        }
        // The small grains' rows are cut: fewer pairs than the cutoff alone would list.
        let uncut = cells(&p, &domain, &ChannelSpec { radius_rule: None, cutoff: spec.cutoff + skin, ..spec });
        assert!(listed.len() < uncut.len() * 3 / 4, "{} of {}", listed.len(), uncut.len());
    }
}
