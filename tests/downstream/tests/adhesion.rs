//! The adhesion law through dpdem's exported checks, then composed with the DEM contacts in a
//! short simulation: two grains released at rest within range come together and stay in contact.

use adhesive_grains::Adhesion;
use dpdem::dem::{ContactLaw, DemKernel};
use dpdem::prelude::*;
use dpdem::testkit::field::{invariance, momentum_balance, Evaluation};
use dpdem::testkit::{check_pair, Claims, PairSpace, Separation};
use proptest::prelude::*;

const ADHESION: Adhesion = Adhesion { species: 1, strength: 50.0, range: 0.5, max_radius: 2.5 };

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// Third law, angular momentum, central, zero beyond R_i + R_j + range and continuous at
    /// it, F = -dU/dr, rotation and storage invariance, dissipation.
    #[test]
    fn adhesion_passes_the_pair_checks(
        pair in PairSpace::new(1)
            .radius(Species(0), 1.5, 2.5)
            .separation(Separation::Surfaces(-0.2, 1.0))
            .speed(2.0)
            .strategy()
    ) {
        check_pair(&ADHESION, &pair, &(), &Claims::central_potential())?;
    }
}

fn dem() -> DemKernel {
    DemKernel::new(1)
        .unwrap()
        .with_grains(Species(0), 1.0, 1.5, 2.5)
        .unwrap()
        .with_law_for_all(ContactLaw::new(1.0e4, 0.3, 0.5).unwrap())
        .unwrap()
}

/// Two grains of radius 2 and 2.5, surfaces 0.3 apart (within range), at rest.
fn two_grains() -> Particles {
    let mut p = Particles::new(1).unwrap();
    for (x, r) in [(5.0, 2.0), (9.8, 2.5)] {
        let mass = dpdem::dem::spring_dashpot::sphere_mass(r, 1.0).unwrap();
        p.push(ParticleInit::new(Species(0), Vec3::new(x, 7.0, 7.0)).radius(r).mass(mass)).unwrap();
    }
    p
}

#[test]
fn the_adhesion_field_balances_momentum_and_is_translation_invariant() {
    let domain = Domain::periodic_cube(14.0).unwrap();
    let field = || PairField::new(ADHESION);
    let at = Evaluation::default();
    invariance(field, &two_grains(), &domain, &at, Vec3::new(3.3, -6.1, 2.2)).unwrap();
    let closed = Domain::new(Vec3::ZERO, Vec3::splat(14.0), [Boundary::Closed; 3]).unwrap();
    momentum_balance(&mut field().unwrap(), &two_grains(), &closed, &at).unwrap();
}

#[test]
fn grains_released_within_range_stick_together() {
    let domain = Domain::periodic_cube(14.0).unwrap();
    let dt = dem().stable_time_step().unwrap();
    let forces = ForceSum::new().with(PairField::new(dem()).unwrap()).with(PairField::new(ADHESION).unwrap());
    let mut sim =
        Simulation::builder(two_grains(), domain.clone()).time_step(dt).seed(3).force(forces).build().unwrap();
    sim.run(20_000).unwrap();
    let p = sim.particles();
    let (a, b) = (p.index_of(0).unwrap(), p.index_of(1).unwrap());
    let gap = domain.minimum_image(p.positions()[a] - p.positions()[b]).length() - 4.5;
    // In contact, pressed in by the pull: overlap of about strength / k_n = 0.005.
    assert!(gap < 0.0 && gap > -0.02, "surface gap {gap}");
    let relative = (p.velocities()[a] - p.velocities()[b]).length();
    assert!(relative < 1e-2, "still moving apart or together at {relative}");
    assert!(p.total_momentum().length() < 1e-9, "momentum {}", p.total_momentum());
}
