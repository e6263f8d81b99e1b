//! The Yang & Yin fits of the reduced rough-sphere model (Phys. Rev. E 90, 033311, 2014; seed
//! §2.3.1, Eqs. 19-21), as reconstructed in `docs/physics.md` (PHYSICS §1).
//!
//! * Eq. 20: the solid-fluid cutoff r_cut = 1.249 r_S + 0.369 (exact as printed).
//! * Eqs. 19 and 21: the smallest solid-fluid repulsion that keeps the terminal velocity within
//!   3 % of Stokes' law, a_min = 10^(−B · ln(0.03 / A)), the inverse of a fitted error model
//!   ε(a) = A exp(−log₁₀(a)/B): in the fluid number density ρ (Eq. 19, A = 1178.460 ρ^−1.450,
//!   B = 0.0222 ρ + 0.255) or in the solid radius r (Eq. 21, A = 28.192 r^−2.242,
//!   B = 0.281 r + 0.202). The seed's extracted text garbles both; the second, less likely reading
//!   of Eq. 19 sits behind [`Eq19Reading`].
//!
//! Both fits were made for water (a_LL = 75/ρ); the seed reuses them for ethanol. Their validity
//! range is not published; these functions accept ρ in [2.5, 10] and r in [0.5, 7], where each fit
//! is monotone, and return an error outside.

use dpd_core::error::{CoreError, Result};

/// The tolerance both fits are solved for: 3 % error of the terminal velocity.
pub const TOLERANCE: f64 = 0.03;

/// Densities Eq. 19 accepts: where the fit is monotone (it has a minimum near ρ = 2.2) and DPD
/// fluids are run.
pub const DENSITY_RANGE: (f64, f64) = (2.5, 10.0);
/// Radii Eqs. 20 and 21 accept: where Eq. 21 is monotone (it peaks near r = 7.1; the seed's
/// grains have r = 2-4.5).
pub const RADIUS_RANGE: (f64, f64) = (0.5, 7.0);

/// How the garbled Eq. 19 is read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Eq19Reading {
    /// ln[0.03 / (1178.460 ρ^−1.450)]: the amplitude falls with resolution (preferred).
    #[default]
    Amplitude,
    /// ln[(0.03 / 1178.460) ρ^−1.450]: the power multiplies the whole ratio (gives ~10× larger
    /// a_min; kept for when the PRE body text can be checked).
    WholeRatio,
}

/// `value` if finite and within [lo, hi], else an out-of-range error naming `field` and `allowed`.
pub(crate) fn in_range(field: &'static str, value: f64, (lo, hi): (f64, f64), allowed: &'static str) -> Result<f64> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(value)
    } else {
        Err(CoreError::OutOfRange { field, value, allowed })
    }
}

/// Solid-fluid cutoff r_cut = 1.249 r_S + 0.369 (Eq. 20), for r_S in [0.5, 7].
///
/// ```
/// assert!((coupling::fits::cutoff(3.0).unwrap() - 4.116).abs() < 1e-12);
/// assert!(coupling::fits::cutoff(0.0).is_err());
/// ```
pub fn cutoff(radius: f64) -> Result<f64> {
    Ok(CUTOFF_SLOPE * in_range("solid radius r_S", radius, RADIUS_RANGE, "in [0.5, 7]")? + CUTOFF_OFFSET)
}

/// Slope of Eq. 20.
pub const CUTOFF_SLOPE: f64 = 1.249;
/// Offset of Eq. 20.
pub const CUTOFF_OFFSET: f64 = 0.369;

/// The fitted amplitude and slope (A, B) of Eq. 19 at fluid density `density`.
pub fn density_fit(density: f64) -> Result<(f64, f64)> {
    let rho = in_range("fluid density rho", density, DENSITY_RANGE, "in [2.5, 10] (where Eq. 19 is monotone)")?;
    Ok((1178.460 * rho.powf(-1.450), 0.0222 * rho + 0.255))
}

/// The fitted amplitude and slope (A, B) of Eq. 21 at solid radius `radius`.
pub fn radius_fit(radius: f64) -> Result<(f64, f64)> {
    let r = in_range("solid radius r_S", radius, RADIUS_RANGE, "in [0.5, 7] (where Eq. 21 is monotone)")?;
    Ok((28.192 * r.powf(-2.242), 0.281 * r + 0.202))
}

/// a_min from Eq. 19 at fluid number density `density` (775.8 at ρ = 3).
///
/// ```
/// use coupling::fits::{min_repulsion_for_density, Eq19Reading};
/// let a = min_repulsion_for_density(3.0, Eq19Reading::Amplitude).unwrap();
/// assert!((a - 775.8).abs() < 0.1);
/// ```
pub fn min_repulsion_for_density(density: f64, reading: Eq19Reading) -> Result<f64> {
    let (a, b) = density_fit(density)?;
    let ratio = match reading {
        Eq19Reading::Amplitude => TOLERANCE / a,
        Eq19Reading::WholeRatio => TOLERANCE / 1178.460 * density.powf(-1.450),
    };
    Ok(10f64.powf(-b * ratio.ln()))
}

/// a_min from Eq. 21 at solid radius `radius` (3.799e4 at r = 3).
pub fn min_repulsion_for_radius(radius: f64) -> Result<f64> {
    let (a, b) = radius_fit(radius)?;
    Ok(10f64.powf(-b * (TOLERANCE / a).ln()))
}
