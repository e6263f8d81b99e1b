//! Property tests of the solid-fluid kernel: Newton's third law, central (no torque on the
//! solid), zero at and beyond the grain's own cutoff, F^C = −dU/dr, dissipation ≤ 0, and the
//! typed errors of its constructor and check.

use coupling::fits;
use coupling::solid_fluid::{Repulsion, SolidFluidKernel};
use dpd_core::{Domain, Pair, PairKernel, PairResult, Site, Species, StepContext, Vec3};
use proptest::prelude::*;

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

fn site(index: usize, id: u32, species: u16, radius: f64) -> Site {
    Site { index, id, species: Species(species), mass: 1.0, radius, angular_velocity: Vec3::ZERO }
}

fn vec3(range: f64) -> impl Strategy<Value = Vec3> {
    (-range..range, -range..range, -range..range).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

/// Solid i (radius r_s) and fluid j at r.
fn pair(r: Vec3, v: Vec3, r_s: f64) -> Pair {
    Pair { r, dist: r.length(), v, i: site(0, 5, 1, r_s), j: site(1, 17, 0, 0.0) }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn third_law_and_central(a in 800.0..1.0e5f64, r_s in 2.0..4.5f64, r in vec3(7.0), v in vec3(3.0)) {
        prop_assume!(r.length() > 1e-3);
        let k = kernel(a, 1.0);
        let ij = k.evaluate(&pair(r, v, r_s), &mut ());
        let ji = k.evaluate(&pair(r, v, r_s).swapped(), &mut ());
        prop_assert!((ij.force + ji.force).length() <= 1e-12 * (1.0 + ij.force.length()));
        // Central: along r, so no torque on the solid about its centre, and none reported.
        prop_assert!(ij.force.cross(r).length() <= 1e-9 * (1.0 + ij.force.length() * r.length()));
        prop_assert_eq!(ij.torque_i, Vec3::ZERO);
        prop_assert_eq!(ij.torque_j, Vec3::ZERO);
    }

    #[test]
    fn zero_at_and_beyond_the_grains_cutoff(a in 800.0..1.0e5f64, r_s in 2.0..4.5f64, dir in vec3(1.0), extra in 0.0..3.0f64, v in vec3(3.0)) {
        prop_assume!(dir.length() > 0.1);
        let r_cut = fits::cutoff(r_s).unwrap();
        let k = kernel(a, 1.0);
        let res = k.evaluate(&pair(dir.normalize() * (r_cut + extra), v, r_s), &mut ());
        prop_assert_eq!(res, PairResult::default());
        // The radius-dependent cutoff the adapter applies is Eq. 20 per grain.
        prop_assert!((k.radius_cutoff().unwrap().distance(r_s, 0.0) - r_cut).abs() < 1e-12);
    }

    #[test]
    fn conservative_force_is_minus_the_energy_gradient(a in 800.0..1.0e5f64, r_s in 2.0..4.5f64, frac in 0.05..0.95f64) {
        let k = kernel(a, 0.0); // no noise
        let r_cut = fits::cutoff(r_s).unwrap();
        let d = frac * r_cut;
        let energy = |d: f64| k.evaluate(&pair(Vec3::new(d, 0.0, 0.0), Vec3::ZERO, r_s), &mut ()).energy;
        let h = 1e-6;
        let gradient = (energy(d + h) - energy(d - h)) / (2.0 * h);
        let f = k.evaluate(&pair(Vec3::new(d, 0.0, 0.0), Vec3::ZERO, r_s), &mut ()).force.x;
        prop_assert!((f + gradient).abs() <= 1e-6 * a, "F {f} vs -dU/dr {}", -gradient);
    }

    #[test]
    fn dissipative_part_never_adds_energy(r_s in 2.0..4.5f64, r in vec3(6.0), v in vec3(3.0)) {
        prop_assume!(r.length() > 1e-3);
        // k_BT = 0: no random part; a = 0 would be rejected, so subtract the conservative part.
        let k = kernel(1000.0, 0.0);
        let moving = k.evaluate(&pair(r, v, r_s), &mut ()).force;
        let still = k.evaluate(&pair(r, Vec3::ZERO, r_s), &mut ()).force;
        prop_assert!((moving - still).dot(v) <= 1e-12);
    }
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
    let k = base.with_solid(Species(1), 2.0, 4.5, Repulsion::RadiusFit).unwrap();
    assert!((k.repulsion(Species(1)).unwrap() - fits::min_repulsion_for_radius(4.5).unwrap()).abs() < 1e-9);
}
