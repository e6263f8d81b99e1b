//! A poured bed of polydisperse Al and HDPE spheres (D = 4-9) settles on its floor: no sphere
//! passes the wall, the kinetic energy falls below 10⁻⁶ of its peak, overlaps stay small. The
//! 500-grain acceptance run is `cargo run --release --example poured_bed -- --json` (figures in
//! docs/validation.md); this is the same pour with 150 grains in a narrower column.

use dpdem::validation::bed::{pour, BedSetup};

#[test]
fn poured_bed_settles_on_the_floor() {
    let setup = BedSetup { grains: 150, width: 33.0, ..BedSetup::default() };
    let o = pour(&setup, |_, _| {}).unwrap();
    assert_eq!(o.grains, 150);
    assert!(o.steps < setup.max_steps, "did not settle within {} steps: {o:?}", setup.max_steps);
    assert!(o.final_kinetic_energy < 1e-6 * o.peak_kinetic_energy, "{o:?}");
    // No sphere passed (or sank deep into) the floor; a settled bed carries only small overlaps.
    assert!(o.lowest_centre > 0.9, "{o:?}");
    assert!(o.final_overlap < 0.01, "{o:?}");
    // Stiff enough that no contact, not even an impact during the pour, overlaps by 1 %.
    assert!(o.peak_overlap < 0.01 && o.peak_wall_overlap < 0.01, "{o:?}");
    // A packed bed: every grain touches others on average more than twice (coordination > 4).
    assert!(2.0 * o.contacts as f64 / o.grains as f64 > 4.0, "{o:?}");
    // Its height fits a random packing of the grains' volume (fraction 0.5-0.65) in the column.
    let (particles, _) = dpdem::validation::bed::initial_packing(&setup).unwrap();
    let volume: f64 = particles.radii().iter().map(|r| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3)).sum();
    let fraction = volume / (setup.width * setup.width * o.bed_height);
    assert!((0.4..0.7).contains(&fraction), "bed packing fraction {fraction} ({o:?})");
}
