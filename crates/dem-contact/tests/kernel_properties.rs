//! Property tests of the DEM contact law over random pairs, velocities, spins, radii, masses,
//! histories and parameters, through the shared checks of `testkit`: Newton's third law with the
//! history's orientation, angular momentum, the Coulomb bound, rotation invariance, cutoff,
//! dissipation >= 0, the elastic energy's gradient; and the law's own details (the Coulomb limit
//! of the stored spring, no force without contact).

use dem_contact::{ContactHistory, ContactLaw, ContactTiming, DemKernel, LaneWidth};
use dpd_core::{Domain, Pair, PairKernel, PairResult, Site, Species, StepContext, Vec3};
use proptest::prelude::*;
use testkit::{check_pair, strategy, Claims};

fn vec3(range: f64) -> impl Strategy<Value = Vec3> {
    (-range..range, -range..range, -range..range).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

fn site(index: usize, id: u32, species: u16, mass: f64, radius: f64, angular_velocity: Vec3) -> Site {
    Site { index, id, species: Species(species), mass, radius, angular_velocity }
}

fn unit() -> impl Strategy<Value = Vec3> {
    vec3(1.0).prop_filter("non-degenerate", |v| v.length() > 0.1).prop_map(|v| v.normalize())
}

#[derive(Debug, Clone)]
struct Case {
    kernel: DemKernel,
    dt: f64,
    pair: Pair,
    history: ContactHistory,
}

fn kernel(k_n: f64, e: f64, mu: f64, timing: ContactTiming, dt: f64) -> DemKernel {
    let mut kernel = DemKernel::new(2)
        .unwrap()
        .with_grains(Species(0), 1.0, 2.0, 4.5)
        .unwrap()
        .with_grains(Species(1), 1.0, 2.0, 4.5)
        .unwrap()
        .with_law_for_all(ContactLaw::new(k_n, e, mu).unwrap())
        .unwrap()
        .with_timing(timing);
    let domain = Domain::periodic_cube(100.0).unwrap();
    kernel.begin_step(&StepContext::new(1, dt, 0, &domain));
    kernel
}

/// Random contacts: overlaps from slightly apart to 5 % of the smaller radius, any orientation,
/// time steps long enough that contacts also begin within the step before the spheres touch.
fn case(timing: ContactTiming) -> impl Strategy<Value = Case> {
    let law = (1.0e3..1.0e6f64, 0.05..1.0f64, 0.0..1.5f64, 1.0e-4..2.0e-2f64);
    let bodies = (2.0..4.5f64, 2.0..4.5f64, 1.0..1000.0f64, 1.0..1000.0f64, 0u16..2, 0u16..2);
    let motion = (unit(), -0.01..0.05f64, vec3(2.0), vec3(2.0), vec3(2.0));
    let memory = (vec3(0.01), proptest::option::of(-2.0..2.0f64), 0.0..1.0e3f64);
    (law, bodies, motion, memory).prop_map(
        move |((k_n, e, mu, dt), (ri, rj, mi, mj, si, sj), (n, depth, v, wi, wj), (xi, previous, force))| {
            let overlap = depth * ri.min(rj);
            let dist = ri + rj - overlap;
            Case {
                kernel: kernel(k_n, e, mu, timing, dt),
                dt,
                pair: Pair { r: dist * n, dist, v, i: site(0, 3, si, mi, ri, wi), j: site(1, 8, sj, mj, rj, wj) },
                // A spring left by the previous step lies in its tangent plane (near this one's):
                // a spring along the normal has no tangent direction to turn into.
                history: ContactHistory {
                    displacement: xi - xi.dot(n) * n,
                    previous_approach: previous,
                    previous_normal_force: force,
                },
            }
        },
    )
}

fn timing() -> impl Strategy<Value = ContactTiming> {
    prop_oneof![Just(ContactTiming::WithinStep), Just(ContactTiming::StepPoints)]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// Third law (ξ reversed when seen from j), angular momentum, cutoff, rotation, storage
    /// independence and the Coulomb bound, over two successive evaluations where the history
    /// matters. (Dissipation is checked below: a stored spring may release its energy.)
    #[test]
    fn the_contact_passes_the_pair_checks(c in timing().prop_flat_map(case)) {
        let mu = c.kernel.law(c.pair.i.species, c.pair.j.species).unwrap().friction();
        check_pair(&c.kernel, &c.pair, &c.history, &Claims { friction: Some(mu), dissipative: false, ..Claims::default() })?;
    }

    /// A fresh contact at the step points: the dashpots and the sliding friction do no positive
    /// work on the relative motion, spins included. (Within the step the spring acts over the
    /// part of the step in contact, which depends on the velocity, so the split into a part at
    /// rest and a velocity-dependent part does not apply.)
    #[test]
    fn a_fresh_contact_dissipates(c in case(ContactTiming::StepPoints)) {
        testkit::pair::dissipation(&c.kernel, &c.pair, &ContactHistory::default())?;
    }

    /// At rest and at the step points (no dashpot estimate), a fresh contact's force is −∇ of
    /// its elastic energy ½ k_n δ². Pairs within 10⁻⁴ of touching are left out: there U'' jumps
    /// from 0 to k_n, and the check's central difference (step 10⁻⁶ |r|) straddling the jump is
    /// off by about k_n h / 4 while F and U are 0 (a flaw of the estimate, not of the law).
    #[test]
    fn at_rest_the_force_is_the_elastic_energy_gradient(c in case(ContactTiming::StepPoints)) {
        let overlap = c.pair.i.radius + c.pair.j.radius - c.pair.dist;
        prop_assume!(overlap.abs() > 1e-4 * c.pair.dist);
        testkit::pair::potential(&c.kernel, &c.pair, &ContactHistory::default())?;
    }

    /// |F_t| ≤ μ |F_n| always, and the tangential force is tangential.
    #[test]
    fn coulomb_limit_holds(c in timing().prop_flat_map(case)) {
        let mut h = c.history;
        let parts = c.kernel.contact(&c.pair, &mut h, c.dt, 0.5 * c.dt);
        let mu = c.kernel.law(c.pair.i.species, c.pair.j.species).unwrap().friction();
        let (f_t, f_n) = (parts.tangential_force.length(), parts.normal_force.length());
        prop_assert!(f_t <= mu * f_n * (1.0 + 1e-12) + 1e-12, "F_t {f_t} > mu F_n {}", mu * f_n);
        prop_assert!(parts.tangential_force.dot(parts.normal).abs() <= 1e-9 * (1.0 + f_t));
        prop_assert!(h.displacement.dot(parts.normal).abs() <= 1e-9 * (1.0 + h.displacement.length()));
    }

    /// Any rotation of the pair, its spins and its spring turns the forces and torques alike.
    #[test]
    fn invariant_under_rotation(c in timing().prop_flat_map(case), q in strategy::rotation()) {
        testkit::pair::rotation_invariance(&c.kernel, &c.pair, &c.history, q)?;
    }

    /// Pairs that do not touch feel nothing and keep no spring: at the step points any δ ≤ 0;
    /// within the step, any δ ≤ 0 at rest, and any pair farther apart than the lookahead.
    #[test]
    fn no_force_without_contact(c in case(ContactTiming::StepPoints), gap in 0.0..1.0f64, at_rest in any::<bool>()) {
        let apart = |pair: &Pair, extra: f64| {
            let dist = pair.i.radius + pair.j.radius + extra;
            Pair { r: pair.r / pair.dist * dist, dist, ..*pair }
        };
        let mut h = c.history;
        prop_assert_eq!(c.kernel.evaluate(&apart(&c.pair, gap), &mut h), PairResult::default());
        prop_assert_eq!(h.displacement, Vec3::ZERO);
        let within = c.kernel.clone().with_timing(ContactTiming::WithinStep);
        let mut far = apart(&c.pair, 0.05 + gap);
        let mut h = c.history;
        prop_assert_eq!(within.evaluate(&far, &mut h), PairResult::default());
        prop_assert_eq!(h, ContactHistory::default());
        if at_rest {
            far = apart(&c.pair, 0.05 * gap);
            far.v = Vec3::ZERO;
            far.i.angular_velocity = Vec3::ZERO;
            far.j.angular_velocity = Vec3::ZERO;
            let mut h = ContactHistory { previous_approach: Some(0.0), ..Default::default() };
            prop_assert_eq!(within.evaluate(&far, &mut h).force, Vec3::ZERO);
        }
    }
}

/// A kernel with three laws (grains among themselves, grains on fixed grains, grains on a wall),
/// each with its own damping rule, and one batch of pairs mixing them.
fn mixed_kernel(timing: ContactTiming, clamped: bool, dt: f64) -> DemKernel {
    let mut kernel = DemKernel::new(3)
        .unwrap()
        .with_grains(Species(0), 1.0, 2.0, 4.5)
        .unwrap()
        .with_fixed_grains(Species(1), 1.0, 2.0, 4.5)
        .unwrap()
        .with_wall(Species(2))
        .unwrap()
        .with_law(Species(0), Species(0), ContactLaw::new(2.0e4, 0.4, 0.6).unwrap())
        .unwrap()
        .with_law(Species(0), Species(1), ContactLaw::with_damping_rate(5.0e4, 30.0, 0.3).unwrap())
        .unwrap()
        .with_law(
            Species(0),
            Species(2),
            ContactLaw::with_damping_coefficient(1.0e4, 20.0, 0.8).unwrap().with_tangential_damping(2.0).unwrap(),
        )
        .unwrap()
        .with_timing(timing);
    if clamped {
        kernel = kernel.with_contact_end(dem_contact::ContactEnd::ClampedForce);
    }
    let domain = Domain::periodic_cube(100.0).unwrap();
    kernel.begin_step(&StepContext::new(1, dt, 0, &domain));
    kernel
}

fn mixed_pair() -> impl Strategy<Value = (Pair, ContactHistory)> {
    let bodies = (2.0..4.5f64, 2.0..4.5f64, 1.0..1000.0f64, 0u16..4, any::<bool>(), 0u32..100, 0u32..100);
    let motion = (unit(), -0.05..0.05f64, vec3(2.0), vec3(2.0), vec3(2.0));
    let memory = (vec3(0.01), proptest::option::of(-2.0..2.0f64), 0.0..1.0e3f64);
    (bodies, motion, memory).prop_map(
        |((ri, rj, mi, kind, flip, a, b), (n, depth, v, wi, wj), (xi, previous, force))| {
            // Kinds: two grains, a grain and a fixed grain, a grain and a wall (radius 0, infinite
            // mass), and two fixed grains (no law).
            let (sj, rj, mj) = match kind {
                0 => (0, rj, 2.0 * mi),
                1 => (1, rj, 3.0 * mi),
                2 => (2, 0.0, f64::INFINITY),
                _ => (1, rj, mi),
            };
            let si = if kind == 3 { 1 } else { 0 };
            let dist = (ri + rj) * (1.0 - depth);
            let (id_i, id_j) = (a, a + 1 + b);
            let pair =
                Pair { r: dist * n, dist, v, i: site(0, id_i, si, mi, ri, wi), j: site(1, id_j, sj, mj, rj, wj) };
            let history = ContactHistory {
                displacement: xi - xi.dot(n) * n,
                previous_approach: previous,
                previous_normal_force: force,
            };
            if flip {
                (pair.swapped(), ContactHistory { displacement: -history.displacement, ..history })
            } else {
                (pair, history)
            }
        },
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// A batch of up to 32 pairs of mixed laws, orientations, contact states and histories
    /// (lanes of one law and of several, a partial last group) gives bit for bit what each pair
    /// gives alone.
    #[test]
    fn a_batch_is_bitwise_its_pairs_one_by_one(
        timing in timing(),
        clamped in any::<bool>(),
        dt in 1.0e-4..2.0e-2f64,
        pairs in proptest::collection::vec(mixed_pair(), 1..=32),
    ) {
        let (pairs, histories): (Vec<Pair>, Vec<ContactHistory>) = pairs.into_iter().unzip();
        // One law throughout (the lanes' law read once).
        let same: Vec<usize> = (0..pairs.len()).filter(|&k| pairs[k].i.species == pairs[k].j.species).collect();
        let pick = |k: &usize| (pairs[*k], histories[*k]);
        let (same_pairs, same_histories): (Vec<Pair>, Vec<ContactHistory>) = same.iter().map(pick).unzip();
        // Every lane width this CPU runs (eight and four lanes, or fewer) and one at a time.
        for width in [LaneWidth::Widest, LaneWidth::AtMostFour, LaneWidth::One] {
            let kernel = mixed_kernel(timing, clamped, dt).with_lane_width(width);
            testkit::pair::batch_consistency(&kernel, &pairs, &histories)?;
            testkit::pair::batch_consistency(&kernel, &same_pairs, &same_histories)?;
        }
    }
}

#[test]
fn resting_contact_feels_exactly_the_spring_force() {
    // A contact that did not move since the last step (approach rate 0 then and now) carries
    // k_n δ, not a spring weakened by the end-of-step velocity estimate.
    let k = kernel(1.0e5, 0.3, 0.5, ContactTiming::WithinStep, 1.0e-3);
    let site = |id, radius| Site {
        index: id as usize,
        id,
        species: Species(0),
        mass: 50.0,
        radius,
        angular_velocity: Vec3::ZERO,
    };
    let pair = Pair { r: Vec3::new(0.0, 0.0, 4.99), dist: 4.99, v: Vec3::ZERO, i: site(0, 2.5), j: site(1, 2.5) };
    let mut h = ContactHistory { previous_approach: Some(0.0), previous_normal_force: 1.0e3, ..Default::default() };
    let res = k.evaluate(&pair, &mut h);
    assert!((res.force.z - 1.0e5 * 0.01).abs() < 1e-9, "{}", res.force.z);
}

/// A number for the history comparison: ordinary values, both zeros and NaN.
fn any_value() -> impl Strategy<Value = f64> {
    prop_oneof![Just(0.0), Just(-0.0), Just(f64::NAN), Just(1.5), -2.0f64..2.0]
}

fn any_history() -> impl Strategy<Value = ContactHistory> {
    ((any_value(), any_value(), any_value()), proptest::option::of(any_value()), any_value()).prop_map(
        |((x, y, z), previous_approach, previous_normal_force)| ContactHistory {
            displacement: Vec3::new(x, y, z),
            previous_approach,
            previous_normal_force,
        },
    )
}

proptest! {
    /// The histories' comparison (written without branches, for the sweep's test against "no
    /// contact") is `==` field by field: −0 equals 0, NaN equals nothing, and None only None.
    #[test]
    fn histories_compare_field_by_field(a in any_history(), b in any_history(), same in any::<bool>()) {
        let b = if same { a } else { b };
        let expected = a.displacement == b.displacement
            && a.previous_approach == b.previous_approach
            && a.previous_normal_force == b.previous_normal_force;
        prop_assert_eq!(a == b, expected);
        prop_assert_eq!(a == ContactHistory::default(), expected_default(&a));
    }
}

/// Whether `h` is "no contact" by the fields' own comparisons.
fn expected_default(h: &ContactHistory) -> bool {
    h.displacement == Vec3::ZERO && h.previous_approach.is_none() && h.previous_normal_force == 0.0
}
