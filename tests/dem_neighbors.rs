//! Polydisperse neighbour search: the DEM channel's cutoff is the largest sum of radii (plus the
//! lookahead), and the Verlet lists find every touching pair of grains with diameters 4 to 9
//! mixed, exactly as the brute-force search does, in periodic and closed boxes (listing each
//! row only out to its own contact range plus the skin).

use dpdem::core::{
    Boundary, BruteForce, ChannelId, Domain, ForceField, Neighbor, PairField, PairKernel, ParticleInit, Particles,
    Species, Vec3, VerletList,
};
use dpdem::dem::{ContactLaw, DemKernel};
use proptest::prelude::*;

/// The Verlet lists' skin.
const SKIN: f64 = 0.5;

fn kernel() -> DemKernel {
    DemKernel::new(2)
        .unwrap()
        .with_grains(Species(0), 2.7, 2.0, 4.5)
        .unwrap()
        .with_grains(Species(1), 0.95, 2.0, 4.5)
        .unwrap()
        .with_law_for_all(ContactLaw::new(1.0e5, 0.5, 0.3).unwrap())
        .unwrap()
}

/// Pairs (by stable id) whose spheres overlap.
fn touching(p: &Particles, domain: &Domain) -> Vec<(u32, u32)> {
    let (x, r, ids) = (p.positions(), p.radii(), p.ids());
    let mut v = Vec::new();
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            if domain.minimum_image(x[i] - x[j]).length() < r[i] + r[j] {
                v.push((ids[i].min(ids[j]), ids[i].max(ids[j])));
            }
        }
    }
    v.sort_unstable();
    v
}

fn listed(neighbor: &mut dyn Neighbor, p: &mut Particles, domain: &Domain) -> Vec<(u32, u32)> {
    let field = PairField::new(kernel()).unwrap();
    let specs = field.channels();
    assert_eq!(specs.len(), 1);
    assert!((specs[0].cutoff - (9.0 + 0.05)).abs() < 1e-12, "cutoff {}", specs[0].cutoff);
    let id = neighbor.add_channel(specs[0], domain).unwrap();
    assert_eq!(id, ChannelId(0));
    neighbor.update(p, domain).unwrap();
    let ids = p.ids();
    let mut v: Vec<_> = neighbor
        .pairs(id)
        .iter()
        .map(|(a, b)| (ids[a as usize], ids[b as usize]))
        .map(|(a, b)| (a.min(b), a.max(b)))
        .collect();
    v.sort_unstable();
    v
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]

    #[test]
    fn verlet_lists_find_every_touching_pair(
        edge in 20.0..45.0f64, count in 20usize..200, closed_z in any::<bool>(), seed in any::<u64>(),
    ) {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
        let z = if closed_z { Boundary::Closed } else { Boundary::Periodic };
        let domain = Domain::new(Vec3::ZERO, Vec3::splat(edge), [Boundary::Periodic, Boundary::Periodic, z]).unwrap();
        let mut p = Particles::new(2).unwrap();
        for k in 0..count {
            let x = Vec3::new(rng.random::<f64>(), rng.random::<f64>(), rng.random::<f64>()) * edge * 0.999;
            let radius = 2.0 + 2.5 * rng.random::<f64>();
            p.push(ParticleInit::new(Species((k % 2) as u16), x).radius(radius)).unwrap();
        }
        let expected = touching(&p, &domain);
        let by_brute = listed(&mut BruteForce::new(), &mut p.clone(), &domain);
        let by_verlet = listed(&mut VerletList::new(SKIN).unwrap(), &mut p.clone(), &domain);
        for pair in &expected {
            prop_assert!(by_verlet.binary_search(pair).is_ok(), "touching pair {pair:?} missing from the Verlet list");
            prop_assert!(by_brute.binary_search(pair).is_ok(), "touching pair {pair:?} missing from the brute-force list");
        }
        // The Verlet list holds every brute-force pair within the contact rule (r_a + r_b plus
        // the lookahead) and the skin: the rows of small grains stop there, not at the cutoff.
        let rule = kernel().radius_cutoff().unwrap();
        let within_rule_and_skin = |&(a, b): &(u32, u32)| {
            let (i, j) = (p.index_of(a).unwrap(), p.index_of(b).unwrap());
            let d = domain.minimum_image(p.positions()[i] - p.positions()[j]).length();
            d < rule.distance(p.radii()[i], p.radii()[j]) + SKIN
        };
        for pair in by_brute.iter().filter(|pair| within_rule_and_skin(pair)) {
            prop_assert!(by_verlet.binary_search(pair).is_ok(), "{pair:?} within the rule and skin but not listed");
        }
    }
}
