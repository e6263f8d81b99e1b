//! The Yang & Yin fits against the reference values of PHYSICS §1 (4 significant figures), their
//! monotony over the accepted range, and errors outside it.

use coupling::fits::*;
use proptest::prelude::*;

fn close(a: f64, b: f64) -> bool {
    ((a - b) / b).abs() < 5e-4
}

#[test]
fn cutoff_matches_eq_20() {
    for (r, r_cut) in [
        (1.0, 1.618),
        (2.0, 2.867),
        (2.5, 3.4915),
        (3.0, 4.116),
        (3.5, 4.7405),
        (4.0, 5.365),
        (4.5, 5.9895),
        (5.0, 6.614),
    ] {
        assert!((cutoff(r).unwrap() - r_cut).abs() < 1e-12, "r_cut({r})");
    }
}

#[test]
fn density_fit_matches_the_reference_table() {
    for (rho, amplitude, slope, a_min) in [
        (3.0, 239.601, 0.3216, 775.8),
        (4.0, 157.880, 0.3438, 882.7),
        (5.0, 114.237, 0.3660, 1041.4),
        (6.0, 87.699, 0.3882, 1253.2),
        (8.0, 57.788, 0.4326, 1870.2),
    ] {
        let (a, b) = density_fit(rho).unwrap();
        assert!(close(a, amplitude) && close(b, slope), "A, B at rho = {rho}: {a}, {b}");
        let got = min_repulsion_for_density(rho, Eq19Reading::Amplitude).unwrap();
        assert!(close(got, a_min), "a_min(rho = {rho}) = {got}, table {a_min}");
    }
    // The alternative reading: 8.2e3, 2.13e4, 5.3e4 at rho = 3, 4, 5 (2 figures in PHYSICS §1.2).
    for (rho, a_min) in [(3.0, 8.2e3), (4.0, 2.13e4), (5.0, 5.3e4)] {
        let got = min_repulsion_for_density(rho, Eq19Reading::WholeRatio).unwrap();
        assert!(((got - a_min) / a_min).abs() < 0.02, "alternative a_min(rho = {rho}) = {got}");
    }
}

#[test]
fn radius_fit_matches_the_reference_table() {
    for (r, amplitude, slope, a_min) in [
        (1.0, 28.192, 0.483, 2025.0),
        (2.0, 5.9596, 0.764, 1.103e4),
        (2.5, 3.6136, 0.9045, 2.156e4),
        (3.0, 2.4012, 1.045, 3.799e4),
        (4.0, 1.2598, 1.326, 9.036e4),
        (5.0, 0.7639, 1.607, 1.593e5),
    ] {
        let (a, b) = radius_fit(r).unwrap();
        assert!(close(a, amplitude) && close(b, slope), "A, B at r = {r}: {a}, {b}");
        let got = min_repulsion_for_radius(r).unwrap();
        assert!(close(got, a_min), "a_min(r = {r}) = {got}, table {a_min}");
    }
}

#[test]
fn outside_the_range_is_an_error() {
    for r in [0.0, -1.0, 0.49, 7.01, f64::NAN] {
        assert!(cutoff(r).is_err() && min_repulsion_for_radius(r).is_err(), "r = {r}");
    }
    for rho in [0.0, 2.0, 10.5, f64::INFINITY] {
        assert!(min_repulsion_for_density(rho, Eq19Reading::Amplitude).is_err(), "rho = {rho}");
    }
}

proptest! {
    #[test]
    fn fits_are_monotone_over_their_range(a in 0.5..7.0f64, b in 0.5..7.0f64, p in 2.5..10.0f64, q in 2.5..10.0f64) {
        let (lo, hi) = (a.min(b), a.max(b));
        prop_assume!(hi - lo > 1e-9);
        prop_assert!(cutoff(hi).unwrap() > cutoff(lo).unwrap());
        prop_assert!(min_repulsion_for_radius(hi).unwrap() > min_repulsion_for_radius(lo).unwrap());
        let (lo, hi) = (p.min(q), p.max(q));
        prop_assume!(hi - lo > 1e-9);
        for reading in [Eq19Reading::Amplitude, Eq19Reading::WholeRatio] {
            prop_assert!(min_repulsion_for_density(hi, reading).unwrap() > min_repulsion_for_density(lo, reading).unwrap());
        }
    }
}
