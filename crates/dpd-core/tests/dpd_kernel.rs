//! Property tests of the DPD pair kernel, through the shared checks of `testkit`: Newton's
//! third law, central force, cutoff, F^C = -dU/dr, rotation invariance, dissipation >= 0, noise
//! symmetry and variance; and the kernel's own details (w^D = (w^R)^2, r = 0 guard, sigma/sqrt(dt)).

use dpd_core::dpd::{weights, DpdKernel, DpdPair};
use dpd_core::noise::{NoiseDistribution, PairNoise};
use dpd_core::{Domain, Pair, PairKernel, PairResult, Site, Species, StepContext, Vec3};
use proptest::prelude::*;
use testkit::noise::{noise_statistics, noise_symmetry, NoiseRun};
use testkit::{check_pair, strategy, Claims, PairSpace, Separation};

fn kernel(a: f64, gamma: f64, rc: f64, kt: f64, step: u64, seed: u64) -> DpdKernel {
    let mut k = DpdKernel::fluid(DpdPair::new(a, gamma, rc).unwrap(), kt).unwrap();
    let domain = Domain::periodic_cube(10.0).unwrap();
    k.begin_step(&StepContext::new(step, 0.04, seed, &domain));
    k
}

fn site(index: usize, id: u32) -> Site {
    Site { index, id, species: Species(0), mass: 1.0, radius: 0.0, angular_velocity: Vec3::ZERO }
}

fn pair(r: Vec3, v: Vec3, id_i: u32, id_j: u32) -> Pair {
    Pair { r, dist: r.length(), v, i: site(0, id_i), j: site(1, id_j) }
}

/// Pairs from nearly coincident to twice the largest cutoff tried, moving at up to 5 per axis.
fn pairs() -> BoxedStrategy<Pair> {
    PairSpace::new(1).separation(Separation::Centres(0.001, 4.0)).speed(5.0).strategy()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// The full kernel (conservative, dissipative, random): third law, angular momentum,
    /// central, cutoff, rotation, storage independence, dissipation.
    #[test]
    fn the_kernel_passes_the_pair_checks(a in 0.0..100.0f64, gamma in 0.0..10.0f64, rc in 0.5..2.0f64,
                                         kt in 0.0..3.0f64, p in pairs(), step in 0u64..1_000_000, seed in any::<u64>()) {
        check_pair(&kernel(a, gamma, rc, kt, step, seed), &p, &(), &Claims::central())?;
    }

    /// Without noise the force at rest is -dU/dr of the energy it reports, a (1 - r/r_c).
    #[test]
    fn without_noise_the_force_is_the_energy_gradient(a in 1.0..100.0f64, gamma in 0.0..10.0f64, rc in 0.5..2.0f64,
                                                      p in pairs()) {
        let k = kernel(a, gamma, rc, 0.0, 0, 0);
        check_pair(&k, &p, &(), &Claims::central_potential())?;
        let at_rest = Pair { v: Vec3::ZERO, ..p };
        let expected = a * weights(p.dist, rc).0;
        prop_assert!((k.evaluate(&at_rest, &mut ()).force.dot(p.r / p.dist) - expected).abs() <= 1e-12 * a);
    }

    /// Rotations other than check_pair's own.
    #[test]
    fn invariant_under_any_rotation(p in pairs(), q in strategy::rotation(), step in 0u64..1000) {
        testkit::pair::rotation_invariance(&kernel(25.0, 4.5, 1.0, 1.0, step, 5), &p, &(), q)?;
    }

    #[test]
    fn pair_noise_is_symmetric(a in any::<u32>(), b in any::<u32>(), seed in any::<u64>(), stream in any::<u64>(),
                               step in any::<u64>()) {
        for dist in [NoiseDistribution::Uniform, NoiseDistribution::Gaussian] {
            let g = PairNoise::new(seed, stream, step, dist);
            prop_assert_eq!(g.theta(a, b).to_bits(), g.theta(b, a).to_bits());
            prop_assert!(g.theta(a, b).is_finite());
        }
    }

    #[test]
    fn dissipative_weight_is_random_weight_squared(r in 0.0..3.0f64, rc in 0.5..2.0f64) {
        let (wr, wd) = weights(r, rc);
        prop_assert_eq!(wd, wr * wr);
        prop_assert!((0.0..=1.0).contains(&wr));
        if r >= rc { prop_assert_eq!(wr, 0.0); }
    }
}

/// The random force: symmetric at every step, variance sigma^2 w_R^2 / dt along r, with sigma^2 =
/// 2 gamma k_BT, uncorrelated in time and between pairs; for both noise distributions.
#[test]
fn the_random_force_has_the_fluctuation_dissipation_variance() {
    let run = NoiseRun { dt: 0.04, ..NoiseRun::default() };
    let (gamma, kt, r) = (4.5, 1.3, 0.35);
    for distribution in [NoiseDistribution::Uniform, NoiseDistribution::Gaussian] {
        let mut k = DpdKernel::fluid(DpdPair::new(25.0, gamma, 1.0).unwrap(), kt).unwrap().with_noise(distribution);
        let p = pair(Vec3::new(0.2, -0.1, 0.2).normalize() * r, Vec3::new(0.3, 0.1, -0.2), 12, 40);
        noise_symmetry(&mut k, &p, &run).unwrap();
        let expected = 2.0 * gamma * kt * (1.0 - r).powi(2) / run.dt;
        noise_statistics(&mut k, &p, &run, expected).unwrap();
    }
}

#[test]
fn coincident_particles_get_no_force() {
    let k = kernel(25.0, 4.5, 1.0, 1.0, 0, 0);
    let r = k.evaluate(&pair(Vec3::ZERO, Vec3::X, 0, 1), &mut ());
    assert_eq!(r, PairResult::default());
}

#[test]
fn random_force_scales_with_sigma_over_sqrt_dt() {
    // kT = 2, gamma = 4.5 -> sigma = 3 sqrt(2); at dt = 0.04 the random magnitude is sigma w θ / 0.2.
    let mut k = DpdKernel::fluid(DpdPair::new(0.0, 4.5, 1.0).unwrap(), 2.0).unwrap();
    let domain = Domain::periodic_cube(10.0).unwrap();
    k.begin_step(&StepContext::new(5, 0.04, 11, &domain));
    let p = pair(Vec3::new(0.5, 0.0, 0.0), Vec3::ZERO, 3, 8);
    let theta = k.noise().theta(3, 8);
    let expected = (2.0f64 * 4.5 * 2.0).sqrt() * 0.5 * theta / 0.2;
    assert!((k.components(&p).random - expected).abs() < 1e-12);
}

#[test]
fn water_and_ethanol_helpers() {
    use dpd_core::dpd::*;
    assert!((water_repulsion(3.0, 1.0).unwrap() - 25.0).abs() < 1e-12);
    assert!((ethanol_repulsion(3.0, 1.0).unwrap() - 95.0 / 3.0).abs() < 1e-12);
    // kappa^-1 = 1 + 2 alpha a rho / kT: the helper inverts it.
    let a = repulsion_for_compressibility(16.0, 4.0, 1.0).unwrap();
    assert!((1.0 + 2.0 * GROOT_WARREN_ALPHA * a * 4.0 - 16.0).abs() < 1e-12);
    assert!(water_repulsion(0.0, 1.0).is_err());
    assert!(ethanol_repulsion(-3.0, 1.0).is_err());
    assert!(repulsion_for_compressibility(0.5, 3.0, 1.0).is_err());
}
