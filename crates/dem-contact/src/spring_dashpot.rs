//! Parameters of the linear spring-dashpot contact (seed Eqs. 12, 15-18, corrected).
//!
//! The normal overlap δ of a contact obeys m_eff δ̈ + C_n δ̇ + k_n δ = 0 while the spheres touch:
//! a damped oscillator with natural frequency ω₀ = √(k_n/m_eff) and damping ratio
//! ζ = C_n / (2√(m_eff k_n)). If the contact ends when δ returns to zero (the damping force may
//! pull), the restitution is exactly e = exp(−πζ/√(1−ζ²)), which inverts to the corrected Eq. 15,
//! and the contact lasts t_c = π/ω_d, ω_d = ω₀√(1−ζ²) (corrected Eq. 18). Units are whatever the
//! caller uses consistently (DPD units in dpdem).

use dpd_core::error::{require_positive, CoreError, Result};

/// The damping ratio ζ = −ln e / √(π² + ln² e) that gives restitution `e` in (0, 1].
pub fn damping_ratio(restitution: f64) -> Result<f64> {
    if !(restitution > 0.0 && restitution <= 1.0) {
        return Err(CoreError::OutOfRange { field: "restitution e_n", value: restitution, allowed: "in (0, 1]" });
    }
    let l = restitution.ln();
    Ok(-l / (std::f64::consts::PI.powi(2) + l * l).sqrt())
}

/// Normal damping C_n = −2 ln(e) √(m_eff k_n) / √(ln² e + π²) (corrected seed Eq. 15; the seed
/// prints it without the minus sign, which makes C_n negative).
pub fn normal_damping(restitution: f64, effective_mass: f64, normal_stiffness: f64) -> Result<f64> {
    let zeta = damping_ratio(restitution)?;
    require_positive("effective mass", effective_mass)?;
    require_positive("normal stiffness k_n", normal_stiffness)?;
    Ok(2.0 * zeta * (effective_mass * normal_stiffness).sqrt())
}

/// Effective mass m_i m_j / (m_i + m_j); a wall (m_j = ∞) gives m_i.
pub fn effective_mass(m_i: f64, m_j: f64) -> Result<f64> {
    require_positive("mass m_i", m_i)?;
    if m_j == f64::INFINITY {
        return Ok(m_i);
    }
    require_positive("mass m_j", m_j)?;
    Ok(m_i * m_j / (m_i + m_j))
}

/// Collision time t_c = π / √(k_n/m_eff − C_n²/(4 m_eff²)) (corrected seed Eq. 18; the seed prints
/// it without the root and the reciprocal). Fails for an overdamped contact (no rebound).
pub fn collision_time(normal_stiffness: f64, normal_damping: f64, effective_mass: f64) -> Result<f64> {
    require_positive("normal stiffness k_n", normal_stiffness)?;
    require_positive("effective mass", effective_mass)?;
    dpd_core::error::require_non_negative("normal damping C_n", normal_damping)?;
    let omega2 = normal_stiffness / effective_mass - normal_damping.powi(2) / (4.0 * effective_mass.powi(2));
    if omega2 <= 0.0 {
        return Err(CoreError::OutOfRange {
            field: "normal damping C_n",
            value: normal_damping,
            allowed: "< 2 sqrt(m_eff k_n) (an overdamped contact never separates)",
        });
    }
    Ok(std::f64::consts::PI / omega2.sqrt())
}

/// What a contact whose normal force is clamped at zero (never attractive, like LAMMPS's
/// `limit_damping`) really does: the spheres separate when k_n δ + C_n δ̇ = 0, before δ returns
/// to zero, with a restitution larger than the unclamped `restitution`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClampedContact {
    /// The restitution actually obtained.
    pub restitution: f64,
    /// The contact duration, in units of 1/ω₀ = √(m_eff/k_n).
    pub duration_omega0: f64,
}

/// The outcome of a clamped-force contact designed for restitution `restitution` by
/// [`normal_damping`] (exact solution of the damped oscillator; the separation instant by
/// bisection to round-off).
pub fn clamped_contact(restitution: f64) -> Result<ClampedContact> {
    let zeta = damping_ratio(restitution)?;
    let wd = (1.0 - zeta * zeta).sqrt();
    // With ω₀ = 1 and unit approach speed: δ = e^{−ζt} sin(ω_d t)/ω_d, and
    // δ̇ = e^{−ζt} (cos ω_d t − ζ sin(ω_d t)/ω_d).
    let overlap = |t: f64| (-zeta * t).exp() * (wd * t).sin() / wd;
    let rate = |t: f64| (-zeta * t).exp() * ((wd * t).cos() - zeta * (wd * t).sin() / wd);
    let force = |t: f64| overlap(t) + 2.0 * zeta * rate(t);
    // The force is positive at t = 0+ (δ̇ = 1) and non-positive at t = π/ω_d (δ = 0, δ̇ < 0).
    let (mut lo, mut hi) = (0.0, std::f64::consts::PI / wd);
    if zeta == 0.0 {
        return Ok(ClampedContact { restitution: 1.0, duration_omega0: hi });
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if force(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let t = 0.5 * (lo + hi);
    Ok(ClampedContact { restitution: -rate(t), duration_omega0: t })
}

/// The largest stable time step t_c / `steps_per_contact` (the seed uses 50) for contacts of
/// stiffness k_n and restitution e between grains whose lightest member has mass
/// `lightest_mass`: the shortest contact is between two of the lightest grains
/// (m_eff = m/2; a wall contact has m_eff = m and lasts longer).
pub fn stable_time_step(
    normal_stiffness: f64,
    restitution: f64,
    lightest_mass: f64,
    steps_per_contact: f64,
) -> Result<f64> {
    require_positive("steps per contact", steps_per_contact)?;
    let m_eff = 0.5 * require_positive("lightest grain mass", lightest_mass)?;
    let c_n = normal_damping(restitution, m_eff, normal_stiffness)?;
    Ok(collision_time(normal_stiffness, c_n, m_eff)? / steps_per_contact)
}

/// Mass of a sphere of `radius` and mass `density` (4/3 π r³ ρ).
pub fn sphere_mass(radius: f64, density: f64) -> Result<f64> {
    Ok(4.0 / 3.0
        * std::f64::consts::PI
        * require_positive("radius", radius)?.powi(3)
        * require_positive("density", density)?)
}
