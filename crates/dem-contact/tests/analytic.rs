//! The spring-dashpot parameters against the exact damped-oscillator results of PHYSICS §2.1.

use dem_contact::spring_dashpot::*;

/// e_n, ζ, C_n/√(m_eff k_n), t_c ω₀ (PHYSICS §2.1 table).
const UNCLAMPED: [(f64, f64, f64, f64); 6] = [
    (0.30, 0.357857, 0.715714, 3.364395),
    (0.50, 0.215454, 0.430908, 3.217151),
    (0.70, 0.112808, 0.225617, 3.161775),
    (0.80, 0.070850, 0.141701, 3.149507),
    (0.90, 0.033518, 0.067037, 3.143359),
    (0.95, 0.016325, 0.032650, 3.142011),
];

/// e_n, restitution with the force clamped at zero, contact duration ω₀ t (PHYSICS §2.1 table).
const CLAMPED: [(f64, f64, f64); 3] = [(0.50, 0.55028, 2.77239), (0.70, 0.71820, 2.93422), (0.90, 0.90203, 3.07627)];

#[test]
fn damping_and_collision_time_match_the_exact_table() {
    // k_n = 4e4 and m_eff = 9 so that ω₀ = √(k/m) = 66.67: the table is in units of ω₀.
    let (k, m): (f64, f64) = (4.0e4, 9.0);
    let omega0 = (k / m).sqrt();
    for (e, zeta, c_ratio, tc_omega) in UNCLAMPED {
        assert!((damping_ratio(e).unwrap() - zeta).abs() < 1e-6, "zeta({e})");
        let c = normal_damping(e, m, k).unwrap();
        assert!((c / (m * k).sqrt() - c_ratio).abs() < 1e-6, "C_n({e})");
        let tc = collision_time(k, c, m).unwrap();
        assert!((tc * omega0 - tc_omega).abs() < 1e-6, "t_c({e}) = {}", tc * omega0);
        // The exact restitution of the unclamped contact is e itself.
        let z = damping_ratio(e).unwrap();
        assert!(((-std::f64::consts::PI * z / (1.0 - z * z).sqrt()).exp() - e).abs() < 1e-12);
    }
}

#[test]
fn clamped_force_gives_a_larger_restitution_and_a_shorter_contact() {
    for (e, e_clamped, t_omega) in CLAMPED {
        let c = clamped_contact(e).unwrap();
        assert!((c.restitution - e_clamped).abs() < 1e-5, "e_clamped({e}) = {}", c.restitution);
        assert!((c.duration_omega0 - t_omega).abs() < 1e-5, "t_sep({e}) = {}", c.duration_omega0);
        assert!(c.restitution > e);
    }
    assert_eq!(clamped_contact(1.0).unwrap().restitution, 1.0);
}

#[test]
fn stable_step_is_a_fiftieth_of_the_shortest_contact() {
    // Two Al grains of radius 3.5 (DPD units, mass density 2700/789 x 3): the lightest pair.
    let m = sphere_mass(3.5, 3.0 * 2700.0 / 789.0).unwrap();
    let (k, e) = (1.0e6, 0.5);
    let dt = stable_time_step(k, e, m, 50.0).unwrap();
    let tc = collision_time(k, normal_damping(e, m / 2.0, k).unwrap(), m / 2.0).unwrap();
    assert!((dt - tc / 50.0).abs() < 1e-15 * tc);
    // A wall contact (m_eff = m) lasts √2 longer than a contact of two such grains.
    let wall = effective_mass(m, f64::INFINITY).unwrap();
    let tc_wall = collision_time(k, normal_damping(e, wall, k).unwrap(), wall).unwrap();
    assert!((tc_wall / tc - 2f64.sqrt()).abs() < 1e-12);
}

#[test]
fn bad_parameters_are_typed_errors() {
    for e in [0.0, -0.2, 1.2, f64::NAN] {
        assert!(damping_ratio(e).is_err(), "e = {e}");
    }
    assert!(normal_damping(0.5, 1.0, 0.0).is_err());
    assert!(normal_damping(0.5, -1.0, 1.0).is_err());
    assert!(collision_time(1.0, 2.5, 1.0).is_err(), "overdamped");
    assert!(sphere_mass(0.0, 1.0).is_err());
    assert!(stable_time_step(1.0, 0.5, 1.0, 0.0).is_err());
    let err = damping_ratio(1.5).unwrap_err().to_string();
    assert!(err.contains("restitution") && err.contains("(0, 1]"), "{err}");
}
