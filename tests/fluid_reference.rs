//! The DPD fluid against LAMMPS run on this machine with the same model (`../shared/lammps/
//! in.dpd_thermo`: ρ = 3, a = 25, γ = 4.5, k_BT = 1, 24,000 particles, plain velocity-Verlet,
//! pressure from the full DPD virial). dpdem uses 3,000 particles (box 10³) and its pressure
//! includes the same parts: kinetic + conservative + dissipative + random virial.

mod common;
use common::{assert_agrees, fluid, measure};

/// dt = 0.04, λ = 0.5 (LAMMPS: T = 1.0283 ± 0.0003, p = 23.843 ± 0.002, g(r) peak 1.153 at 0.86),
/// 10⁴ steps in all, after which the total momentum must still be zero to round-off.
#[test]
fn fluid_at_dt_004_matches_lammps() {
    let mut sim = fluid(10.0, 3.0, 25.0, 0.04, 0.5, 101);
    let m = measure(&mut sim, 2000, 8000);
    assert_eq!(sim.step(), 10_000);
    assert_agrees("T (dt 0.04)", m.temperature, 1.0283, 0.0003);
    assert_agrees("p (dt 0.04)", m.pressure, 23.843, 0.002);
    let (r, g) = m.rdf_peak;
    eprintln!("g(r) peak: r = {r:.4}, g = {g:.4} (LAMMPS 0.86, 1.153)");
    assert!((r - 0.86).abs() <= 0.02, "g(r) peak at {r}");
    assert!((g - 1.153).abs() <= 0.005 * 1.153, "g(r) peak height {g}");
    eprintln!("|P| per particle after 1e4 steps: {:.3e}", m.momentum_per_particle);
    assert!(m.momentum_per_particle < 1e-9);
}

/// dt = 0.01, λ = 0.5 (LAMMPS: T = 1.0050 ± 0.0007, p = 23.697 ± 0.004).
#[test]
fn fluid_at_dt_001_matches_lammps() {
    let mut sim = fluid(10.0, 3.0, 25.0, 0.01, 0.5, 202);
    let m = measure(&mut sim, 1000, 6000);
    assert_agrees("T (dt 0.01)", m.temperature, 1.0050, 0.0007);
    assert_agrees("p (dt 0.01)", m.pressure, 23.697, 0.004);
    // Within 0.3 % of the discretisation-free p = 23.64 (PHYSICS §3.1) at this small step.
    assert!((m.pressure.mean - 23.64).abs() < 0.003 * 23.64, "p = {}", m.pressure.mean);
}

/// Groot & Warren's λ = 0.65 keeps k_BT within 1.5 % of 1 at dt = 0.04.
#[test]
fn lambda_065_controls_temperature_at_dt_004() {
    let mut sim = fluid(10.0, 3.0, 25.0, 0.04, 0.65, 303);
    let m = measure(&mut sim, 1000, 6000);
    eprintln!("T (lambda 0.65, dt 0.04) = {:.5} ± {:.5}", m.temperature.mean, m.temperature.error);
    assert!((m.temperature.mean - 1.0).abs() < 0.015);
}

/// Ethanol at fixed a = 95/3: κ⁻¹ = (∂p/∂ρ)/k_BT from ρ = 2.8 and 3.2 within 5 % of 20.2, and
/// the ρ = 3 state against LAMMPS (p = 29.308 ± 0.003, T = 1.0051) at dt = 0.01.
#[test]
fn ethanol_compressibility_and_pressure() {
    let a = 95.0 / 3.0;
    let pressure_at =
        |density: f64, equilibrate, steps| measure(&mut fluid(10.0, density, a, 0.01, 0.5, 404), equilibrate, steps);
    let low = pressure_at(2.8, 1000, 3000).pressure;
    let high = pressure_at(3.2, 1000, 3000).pressure;
    let kappa_inverse = (high.mean - low.mean) / 0.4;
    eprintln!("ethanol kappa^-1 = {kappa_inverse:.3} (p(2.8) = {:.4}, p(3.2) = {:.4})", low.mean, high.mean);
    assert!((kappa_inverse - 20.2).abs() < 0.05 * 20.2);
    let at3 = pressure_at(3.0, 1000, 4000);
    assert_agrees("ethanol p (rho 3, dt 0.01)", at3.pressure, 29.308, 0.003);
    assert_agrees("ethanol T (rho 3, dt 0.01)", at3.temperature, 1.0051, 0.0007);
}
