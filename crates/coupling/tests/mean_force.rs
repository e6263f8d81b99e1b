//! Property tests of the mean-force correction (the shared checks of `testkit`: Newton's third
//! law, central, zero beyond its range and continuous at it, rotation invariance), F = −dU/dr, the table's opposite at its own radii, Derjaguin scaling for other
//! radii, and the typed errors of the table.

use coupling::mean_force::{MeanForceCorrection, MeanForceTable};
use dpd_core::{Pair, PairKernel, PairResult, Site, Species, Vec3};
use proptest::prelude::*;
use testkit::{check_pair, Claims, PairSpace, Separation};

/// A depletion-like table: attraction at contact, a repulsive bump, zero at gap 1.8 (the shape
/// measured for two HDPE grains of r_S = 1.2 in the seed's ethanol, docs/physics.md).
fn table() -> MeanForceTable {
    let gaps = vec![0.0, 0.3, 0.6, 0.9, 1.05, 1.2, 1.4, 1.8];
    let forces = vec![-85.0, -56.0, -19.0, 11.0, 17.0, 1.5, -6.0, 0.0];
    MeanForceTable::new(gaps, forces, (1.2, 1.2)).unwrap()
}

fn kernel() -> MeanForceCorrection {
    MeanForceCorrection::new(3).unwrap().with_table(Species(1), Species(2), table(), (1.5, 1.5)).unwrap()
}

fn site(id: u32, species: u16, radius: f64) -> Site {
    Site { index: id as usize, id, species: Species(species), mass: 1.0, radius, angular_velocity: Vec3::ZERO }
}

fn pair(r: Vec3, r_i: f64, r_j: f64) -> Pair {
    Pair { r, dist: r.length(), v: Vec3::ZERO, i: site(3, 1, r_i), j: site(8, 2, r_j) }
}

/// Grains of species 1 and 2 (radii 1-1.5), from overlapping to beyond the table's range.
fn pairs() -> BoxedStrategy<Pair> {
    let (a, b) = (Species(1), Species(2));
    PairSpace::new(3)
        .species(&[a, b], &[a, b])
        .radius(a, 1.0, 1.5)
        .radius(b, 1.0, 1.5)
        .separation(Separation::Surfaces(-0.2, 2.5))
        .strategy()
}

fn direction() -> impl Strategy<Value = Vec3> {
    (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64)
        .prop_map(|(x, y, z)| Vec3::new(x, y, z))
        .prop_filter("not too short", |v| v.length() > 0.1)
        .prop_map(|v| v.normalize())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// The shared checks: third law (species exchanged too), angular momentum, central,
    /// cutoff (zero beyond R_i + R_j + range, vanishing at it), rotation, storage independence.
    #[test]
    fn the_correction_passes_the_pair_checks(p in pairs()) {
        check_pair(&kernel(), &p, &(), &Claims::central())?;
    }

    #[test]
    fn zero_at_and_beyond_its_range(dir in direction(), extra in 0.0..3.0f64, r_i in 1.0..1.5f64, r_j in 1.0..1.5f64) {
        let k = kernel();
        let res = k.evaluate(&pair(dir * (r_i + r_j + 1.8 + extra), r_i, r_j), &mut ());
        prop_assert_eq!(res, PairResult::default());
        prop_assert!((k.radius_cutoff().unwrap().distance(r_i, r_j) - (r_i + r_j + 1.8)).abs() < 1e-12);
        // Continuous at the range: just inside, the force is small.
        let inside = k.evaluate(&pair(dir * (r_i + r_j + 1.8 - 1e-9), r_i, r_j), &mut ());
        prop_assert!(inside.force.length() < 1e-6);
    }

    #[test]
    fn force_is_minus_the_energy_gradient(gap in -0.3..1.79f64, r_i in 1.0..1.5f64, r_j in 1.0..1.5f64) {
        let k = kernel();
        let at = |d: f64| k.evaluate(&pair(Vec3::new(d, 0.0, 0.0), r_i, r_j), &mut ());
        let d = r_i + r_j + gap;
        let h = 1e-6;
        let gradient = (at(d + h).energy - at(d - h).energy) / (2.0 * h);
        // The energy is piecewise quadratic with a continuous slope: the central difference is
        // exact within a segment and off by at most h × (slope jump) across a node.
        prop_assert!((at(d).force.x + gradient).abs() <= 1e-6 * (1.0 + at(d).force.x.abs()) + 1e-3,
            "F {} vs -dU/dr {}", at(d).force.x, -gradient);
    }

    #[test]
    fn derjaguin_scaling(gap in 0.0..1.8f64, r_i in 1.0..1.5f64, r_j in 1.0..1.5f64) {
        let k = kernel();
        let own = k.push(Species(1), Species(2), gap, 1.2, 1.2);
        let other = k.push(Species(1), Species(2), gap, r_i, r_j);
        let factor = (r_i * r_j / (r_i + r_j)) / 0.6;
        prop_assert!((other - factor * own).abs() <= 1e-12 * (1.0 + own.abs()));
    }
}

#[test]
fn the_correction_is_the_tables_opposite_at_its_nodes() {
    let k = kernel();
    let t = table();
    for (g, f) in t.gaps().iter().zip(t.forces()) {
        let res = k.evaluate(&pair(Vec3::new(2.4 + g, 0.0, 0.0), 1.2, 1.2), &mut ());
        assert!((res.force.x + f).abs() < 1e-9, "gap {g}: {} vs {}", res.force.x, -f);
    }
    // Overlapping grains get the contact value.
    let res = k.evaluate(&pair(Vec3::new(2.3, 0.0, 0.0), 1.2, 1.2), &mut ());
    assert!((res.force.x - 85.0).abs() < 1e-9);
    // The energy at contact is the integral of the push out to the range (trapezoids).
    let gaps = t.gaps();
    let integral: f64 =
        (0..gaps.len() - 1).map(|k| -0.5 * (t.forces()[k] + t.forces()[k + 1]) * (gaps[k + 1] - gaps[k])).sum();
    let contact = k.evaluate(&pair(Vec3::new(2.4, 0.0, 0.0), 1.2, 1.2), &mut ()).energy;
    assert!((contact - integral).abs() < 1e-9, "{contact} vs {integral}");
    // Uncorrected species pairs feel nothing.
    let mut same = pair(Vec3::new(2.5, 0.0, 0.0), 1.2, 1.2);
    same.j.species = Species(1);
    assert_eq!(k.evaluate(&same, &mut ()), PairResult::default());
    assert_eq!(k.cutoff(Species(1), Species(1)), None);
}

#[test]
fn bad_tables_are_refused_with_the_field() {
    let refuse = |gaps: Vec<f64>, forces: Vec<f64>, radii: (f64, f64)| {
        MeanForceTable::new(gaps, forces, radii).expect_err("must be refused").to_string()
    };
    assert!(refuse(vec![0.0, 0.5, 0.4], vec![-1.0, 0.0, 0.0], (1.0, 1.0)).contains("increasing"));
    assert!(refuse(vec![0.0, 1.0], vec![-1.0, 2.0], (1.0, 1.0)).contains("last gap"));
    assert!(refuse(vec![0.0, 1.0], vec![0.0], (1.0, 1.0)).contains("length"));
    assert!(refuse(vec![-0.1, 1.0], vec![1.0, 0.0], (1.0, 1.0)).contains(">= 0"));
    assert!(refuse(vec![0.0, 1.0], vec![f64::NAN, 0.0], (1.0, 1.0)).contains("finite"));
    assert!(refuse(vec![0.0, 1.0], vec![-1.0, 0.0], (0.0, 1.0)).contains("radius"));
    let e = MeanForceCorrection::new(2).unwrap().with_table(Species(1), Species(2), table(), (1.5, 1.5));
    assert!(e.expect_err("species 2 of 2").to_string().contains("species"));
}
