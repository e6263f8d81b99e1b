//! Property tests of the DPD pair kernel (proptest): Newton's third law, central force, cutoff,
//! F^C = -dU/dr, noise symmetry, w^D = (w^R)², non-negative dissipation, r = 0 guard.

use dpd_core::dpd::{weights, DpdKernel, DpdPair};
use dpd_core::noise::{NoiseDistribution, PairNoise};
use dpd_core::{Domain, Pair, PairKernel, PairResult, Site, Species, StepContext, Vec3};
use proptest::prelude::*;

fn kernel(a: f64, gamma: f64, rc: f64, step: u64, seed: u64) -> DpdKernel {
    let mut k = DpdKernel::fluid(DpdPair::new(a, gamma, rc).unwrap(), 1.0).unwrap();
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

fn vec3(range: f64) -> impl Strategy<Value = Vec3> {
    (-range..range, -range..range, -range..range).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

/// A separation strictly inside (0, rc).
fn separation(rc: f64) -> impl Strategy<Value = Vec3> {
    (vec3(1.0).prop_filter("non-zero direction", |d| d.length() > 1e-3), 0.001..0.999f64)
        .prop_map(move |(d, s)| d.normalize() * (s * rc))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn newtons_third_law(a in 0.0..100.0f64, gamma in 0.0..10.0f64, rc in 0.5..2.0f64,
                         r in separation(1.0), v in vec3(5.0), ids in (0u32..1000, 1000u32..2000),
                         step in 0u64..1_000_000, seed in any::<u64>()) {
        let k = kernel(a, gamma, rc, step, seed);
        let p = pair(r * rc, v, ids.0, ids.1);
        let f_ij = k.evaluate(&p, &mut ());
        let f_ji = k.evaluate(&p.swapped(), &mut ());
        prop_assert_eq!(f_ij.force, -f_ji.force);
        prop_assert_eq!(f_ij.energy, f_ji.energy);
        prop_assert_eq!(f_ij.virial, f_ji.virial);
    }

    #[test]
    fn force_is_central(a in 0.0..100.0f64, gamma in 0.0..10.0f64, r in separation(1.0),
                        v in vec3(5.0), step in 0u64..1000) {
        let k = kernel(a, gamma, 1.0, step, 3);
        let p = pair(r, v, 4, 9);
        let f = k.evaluate(&p, &mut ()).force;
        prop_assert!(f.cross(p.r).length() <= 1e-12 * (f.length() * p.dist).max(1e-300));
        // The virial is r · F for a central force.
        prop_assert!((k.evaluate(&p, &mut ()).virial - p.r.dot(f)).abs() <= 1e-12 * (1.0 + f.length()));
    }

    #[test]
    fn zero_at_and_beyond_cutoff(rc in 0.5..2.0f64, beyond in 0.0..3.0f64, dir in vec3(1.0), v in vec3(5.0)) {
        prop_assume!(dir.length() > 1e-3);
        let k = kernel(25.0, 4.5, rc, 1, 1);
        let p = pair(dir.normalize() * (rc + beyond), v, 1, 2);
        prop_assert_eq!(k.evaluate(&p, &mut ()), PairResult::default());
        prop_assert_eq!(k.cutoff(Species(0), Species(0)), Some(rc));
    }

    #[test]
    fn conservative_force_is_minus_energy_gradient(a in 1.0..100.0f64, rc in 0.5..2.0f64, s in 0.01..0.99f64) {
        // gamma = 0 and kT = 0 leave the conservative part alone.
        let mut k = DpdKernel::fluid(DpdPair::new(a, 0.0, rc).unwrap(), 0.0).unwrap();
        let domain = Domain::periodic_cube(10.0).unwrap();
        k.begin_step(&StepContext::new(0, 0.01, 0, &domain));
        let r = s * rc;
        let h = 1e-6 * rc;
        let energy = |d: f64| k.evaluate(&pair(Vec3::new(d, 0.0, 0.0), Vec3::ZERO, 0, 1), &mut ()).energy;
        let du_dr = (energy(r + h) - energy(r - h)) / (2.0 * h);
        let f = k.evaluate(&pair(Vec3::new(r, 0.0, 0.0), Vec3::ZERO, 0, 1), &mut ()).force.x;
        prop_assert!((f + du_dr).abs() <= 1e-6 * a, "F = {f}, -dU/dr = {}", -du_dr);
        prop_assert!((f - a * (1.0 - r / rc)).abs() <= 1e-12 * a);
    }

    #[test]
    fn noise_is_symmetric(a in any::<u32>(), b in any::<u32>(), seed in any::<u64>(), stream in any::<u64>(),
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

    #[test]
    fn dissipation_is_never_negative(gamma in 0.0..10.0f64, r in separation(1.0), v in vec3(5.0)) {
        let k = kernel(25.0, gamma, 1.0, 0, 0);
        let c = k.components(&pair(r, v, 0, 1));
        // Power of the dissipative force on the relative motion: F^D e · v <= 0.
        prop_assert!(c.dissipative * r.normalize().dot(v) <= 0.0);
    }
}

#[test]
fn coincident_particles_get_no_force() {
    let k = kernel(25.0, 4.5, 1.0, 0, 0);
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
