//! A DPD fluid between two walls (periodic x, y; walls in z): every particle stays in, the walls
//! take no net momentum, the centre of mass stays put, and the density within 2 r_c of the walls
//! stays near the bulk. The 10⁵-step acceptance run is `examples/fluid_column.rs`
//! (docs/validation.md); this is an 8 × 8 × 12 column for 4,000 steps.

use dpdem::core::Vec3;
use dpdem::validation::column::{column, ColumnSetup};

#[test]
fn walled_column_keeps_its_fluid() {
    let setup =
        ColumnSetup { edges: Vec3::new(8.0, 8.0, 12.0), steps: 4000, sample_every: 20, ..ColumnSetup::default() };
    let o = column(&setup).unwrap();
    assert_eq!(o.particles.0, o.particles.1);
    assert_eq!(o.escaped, 0);
    assert!(o.reflections > 0, "the walls were never reached");
    assert!((o.bulk_density / 3.0 - 1.0).abs() < 0.03, "bulk density {}", o.bulk_density);
    // Total momentum stays at thermal size (a leak would grow it step after step).
    assert!(o.momentum_excursion < 5.0, "{o:?}");
    assert!(o.centre_offset.abs() < 0.05, "{o:?}");
    for &(z, ratio) in &o.wall_profile {
        let band = if z < 0.4 { 0.45 } else { 0.1 };
        assert!((ratio - 1.0).abs() < band, "density/bulk {ratio} at {z} from the wall");
    }
}
