//! The DPD fluid's viscosity from periodic Poiseuille flow (ρ = 3, a = 25, γ = 4.5, k_BT = 1):
//! within the 0.80-1.00 band of DPD simulations (kinetic theory: 0.957) with a parabolic
//! profile. The acceptance figure is the larger run of `examples/poiseuille.rs` in
//! docs/validation.md; this is an 8 × 8 × 20 box for 10,000 sampled steps.

use dpdem::core::Vec3;
use dpdem::validation::viscosity::{poiseuille, PoiseuilleSetup};

#[test]
fn poiseuille_viscosity_of_water() {
    let setup = PoiseuilleSetup { edges: Vec3::new(8.0, 8.0, 20.0), steps: 10_000, ..PoiseuilleSetup::default() };
    let o = poiseuille(&setup).unwrap();
    assert!((0.80..=1.00).contains(&o.viscosity), "eta = {} ± {}", o.viscosity, o.viscosity_err);
    assert!(o.viscosity_err < 0.05, "{o:?}");
    assert!(o.r_squared > 0.99, "R² = {}", o.r_squared);
    // The two halves flow in opposite directions with equal speed.
    let (up, down): (Vec<_>, Vec<_>) = o.profile.iter().partition(|(z, _)| *z < 10.0);
    let mean = |v: &Vec<&(f64, f64)>| v.iter().map(|p| p.1).sum::<f64>() / v.len() as f64;
    assert!(mean(&up) > 0.0 && mean(&down) < 0.0 && (mean(&up) + mean(&down)).abs() < 0.1 * mean(&up));
}
