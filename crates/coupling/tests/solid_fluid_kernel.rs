//! Property tests of the solid-fluid kernel, through the shared checks of `testkit`: Newton's
//! third law, central (no torque on the solid), zero at and beyond the grain's own cutoff and
//! continuous at it, F^C = -dU/dr, rotation invariance, dissipation >= 0, the random force's
//! symmetry and variance; and the typed errors of its constructor and check.

use coupling::fits;
use coupling::solid_fluid::{Repulsion, SolidFluidKernel};
use dpd_core::{Domain, Pair, PairKernel, Site, Species, StepContext, Vec3};
use proptest::prelude::*;
use testkit::noise::{noise_statistics, noise_symmetry, NoiseRun};
use testkit::{check_pair, Claims, PairSpace, Separation};

fn kernel(a: f64, kt: f64) -> SolidFluidKernel {
    let mut k = SolidFluidKernel::new(2, 3.0, kt, 4.5)
        .unwrap()
        .with_fluid(Species(0))
        .unwrap()
        .with_solid(Species(1), 2.0, 4.5, Repulsion::Value(a))
        .unwrap();
    let domain = Domain::periodic_cube(100.0).unwrap();
    k.begin_step(&StepContext::new(7, 0.002, 11, &domain));
    k
}

/// A grain of species 1 (radius 2-4.5) and a fluid particle, either one as i, from touching to
/// well beyond the largest grain's cutoff (Eq. 20: 5.99).
fn pairs() -> BoxedStrategy<Pair> {
    let (fluid, solid) = (Species(0), Species(1));
    let grain_first = PairSpace::new(2).species(&[solid], &[fluid]);
    let fluid_first = PairSpace::new(2).species(&[fluid], &[solid]);
    let shape = |space: PairSpace| {
        space.radius(solid, 2.0, 4.5).mass(solid, 30.0, 400.0).separation(Separation::Centres(0.01, 8.0)).speed(3.0)
    };
    prop_oneof![shape(grain_first).strategy(), shape(fluid_first).strategy()].boxed()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn the_kernel_passes_the_pair_checks(a in 800.0..1.0e5f64, kt in 0.0..2.0f64, p in pairs()) {
        check_pair(&kernel(a, kt), &p, &(), &Claims::central())?;
        // The radius-dependent cutoff the adapter applies is Eq. 20 per grain.
        let r_s = p.i.radius.max(p.j.radius);
        prop_assert!((testkit::pair::effective_cutoff(&kernel(a, kt), &p).unwrap() - fits::cutoff(r_s).unwrap()).abs() < 1e-12);
    }

    #[test]
    fn a_cutoff_rule_of_the_users_replaces_eq_20(
        slope in 1.2..1.6f64,
        offset in 0.0..0.5f64,
        a in 800.0..1.0e5f64,
        p in pairs(),
    ) {
        let mut k = SolidFluidKernel::new(2, 3.0, 1.0, 4.5).unwrap().with_fluid(Species(0)).unwrap()
            .with_cutoff_rule(slope, offset).unwrap()
            .with_solid(Species(1), 2.0, 4.5, Repulsion::Value(a)).unwrap();
        let domain = Domain::periodic_cube(100.0).unwrap();
        k.begin_step(&StepContext::new(7, 0.002, 11, &domain));
        check_pair(&k, &p, &(), &Claims::central())?;
        let r_s = p.i.radius.max(p.j.radius);
        prop_assert!((testkit::pair::effective_cutoff(&k, &p).unwrap() - (slope * r_s + offset)).abs() < 1e-12);
        // The neighbour channel reaches the largest grain's cutoff, the time step the smallest's.
        prop_assert!((k.channel().cutoff - (slope * 4.5 + offset)).abs() < 1e-12);
        let dt = 0.1 * ((slope * 2.0 + offset) / a).sqrt();
        prop_assert!((k.stable_time_step(1.0).unwrap() - dt).abs() < 1e-12 * dt);
    }

    #[test]
    fn without_noise_the_force_is_the_energy_gradient(a in 800.0..1.0e5f64, p in pairs()) {
        check_pair(&kernel(a, 0.0), &p, &(), &Claims::central_potential())?;
    }
}

/// The random force: symmetric, variance sigma^2 w_R^2 / dt with sigma^2 = 2 gamma k_BT and
/// w_R = 1 - r / r_cut(r_S), uncorrelated in time and between pairs.
#[test]
fn the_random_force_has_the_fluctuation_dissipation_variance() {
    let (kt, gamma, r_s, r) = (1.0, 4.5, 3.0, 3.4);
    let mut k = kernel(1000.0, kt);
    let site = |id, species, radius| Site {
        index: 0,
        id,
        species: Species(species),
        mass: 1.0,
        radius,
        angular_velocity: Vec3::ZERO,
    };
    let p = Pair { r: Vec3::new(0.0, r, 0.0), dist: r, v: Vec3::ZERO, i: site(9, 1, r_s), j: site(2, 0, 0.0) };
    let run = NoiseRun { dt: 0.002, ..NoiseRun::default() };
    noise_symmetry(&mut k, &p, &run).unwrap();
    let w = 1.0 - r / fits::cutoff(r_s).unwrap();
    noise_statistics(&mut k, &p, &run, 2.0 * gamma * kt * w * w / run.dt).unwrap();
}

#[test]
fn bad_parameters_are_typed_errors() {
    let base = SolidFluidKernel::new(2, 3.0, 1.0, 4.5).unwrap().with_fluid(Species(0)).unwrap();
    for r in [0.0, -2.0, 8.0] {
        assert!(base.clone().with_solid(Species(1), r, 4.5, Repulsion::RadiusFit).is_err(), "min radius {r}");
    }
    assert!(base.clone().with_solid(Species(1), 3.0, 2.0, Repulsion::RadiusFit).is_err());
    assert!(base.clone().with_solid(Species(1), 2.0, 4.5, Repulsion::Value(500.0)).is_err());
    assert!(base.clone().with_solid(Species(5), 2.0, 4.5, Repulsion::RadiusFit).is_err());
    assert!(SolidFluidKernel::new(2, 0.0, 1.0, 4.5).is_err());
    assert!(SolidFluidKernel::new(2, 3.0, 1.0, -1.0).is_err());
    for (slope, offset) in [(0.9, 0.0), (3.5, 0.0), (f64::NAN, 0.0), (1.3, -0.1), (1.3, 4.0), (1.0, 0.0)] {
        assert!(base.clone().with_cutoff_rule(slope, offset).is_err(), "cutoff rule {slope} r_S + {offset}");
    }
    let k = base.with_solid(Species(1), 2.0, 4.5, Repulsion::RadiusFit).unwrap();
    assert!((k.repulsion(Species(1)).unwrap() - fits::min_repulsion_for_radius(4.5).unwrap()).abs() < 1e-9);
}
