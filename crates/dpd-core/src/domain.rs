//! The simulation box: an axis-aligned cuboid with a boundary kind per axis, minimum image and
//! wrapping. Lengths are in DPD units (fluid cutoff r_c = 1).

use crate::error::{require_finite, CoreError, Result};
use crate::Vec3;

/// How a particle that crossed a closed face is sent back (see [`Domain::reflect`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reflection {
    /// Mirror the position, reverse the normal velocity: a slip wall.
    Specular,
    /// Mirror the position, reverse the whole velocity: a no-slip wall on average.
    BounceBack,
}

/// What happens at the two faces of the box along one axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Boundary {
    /// Periodic images: a particle leaving at `hi` re-enters at `lo`; pair distances use the minimum image.
    Periodic,
    /// Closed: particles must stay inside `[lo, hi]`; something else (a wall force, or the
    /// simulation's reflection at the faces) keeps them there.
    Closed,
}

/// Axis names used in messages.
pub const AXIS_NAMES: [char; 3] = ['x', 'y', 'z'];

/// 1.5 · 2⁵²: adding and subtracting it rounds a double of magnitude below 2⁵¹ to the nearest
/// integer (ties to even) under the default rounding mode, without a branch or a call (baseline
/// x86-64 has no rounding instruction): [`Domain::minimum_image`]'s count of periods.
pub(crate) const IMAGE_ROUNDING: f64 = 6_755_399_441_055_744.0;

/// An axis-aligned simulation box.
#[derive(Debug, Clone, PartialEq)]
pub struct Domain {
    lo: Vec3,
    hi: Vec3,
    length: Vec3,
    /// The edge on periodic axes, 0 on closed ones, and its inverse (0 on closed axes): the
    /// minimum image then needs no branch, neither on the kind of axis nor on the displacement.
    period: Vec3,
    inverse_period: Vec3,
    boundary: [Boundary; 3],
}

impl Domain {
    /// A box spanning `lo..hi` with the given boundary kind per axis (x, y, z).
    ///
    /// ```
    /// use dpd_core::{Boundary, Domain, Vec3};
    /// let column = Domain::new(Vec3::ZERO, Vec3::new(10.0, 10.0, 40.0),
    ///     [Boundary::Periodic, Boundary::Periodic, Boundary::Closed]).unwrap();
    /// assert_eq!(column.volume(), 4000.0);
    /// ```
    pub fn new(lo: Vec3, hi: Vec3, boundary: [Boundary; 3]) -> Result<Self> {
        for k in 0..3 {
            require_finite("box lower corner", lo[k])?;
            require_finite("box upper corner", hi[k])?;
            if hi[k] <= lo[k] {
                return Err(CoreError::OutOfRange {
                    field: "box length (hi - lo)",
                    value: hi[k] - lo[k],
                    allowed: "> 0 on every axis",
                });
            }
        }
        let length = hi - lo;
        let (mut period, mut inverse_period) = (Vec3::ZERO, Vec3::ZERO);
        for k in 0..3 {
            if boundary[k] == Boundary::Periodic {
                (period[k], inverse_period[k]) = (length[k], 1.0 / length[k]);
            }
        }
        Ok(Self { lo, hi, length, period, inverse_period, boundary })
    }

    /// A fully periodic box `[0, L_x) x [0, L_y) x [0, L_z)`.
    pub fn periodic(lengths: Vec3) -> Result<Self> {
        Self::new(Vec3::ZERO, lengths, [Boundary::Periodic; 3])
    }

    /// A fully periodic cube of edge `edge`.
    pub fn periodic_cube(edge: f64) -> Result<Self> {
        Self::periodic(Vec3::splat(edge))
    }

    /// Lower corner.
    pub fn lo(&self) -> Vec3 {
        self.lo
    }

    /// Upper corner.
    pub fn hi(&self) -> Vec3 {
        self.hi
    }

    /// Edge lengths.
    pub fn lengths(&self) -> Vec3 {
        self.length
    }

    /// Volume.
    pub fn volume(&self) -> f64 {
        self.length.x * self.length.y * self.length.z
    }

    /// Boundary kind along `axis` (0, 1, 2).
    pub fn boundary(&self, axis: usize) -> Boundary {
        self.boundary[axis]
    }

    /// Whether `axis` is periodic.
    pub fn is_periodic(&self, axis: usize) -> bool {
        self.boundary[axis] == Boundary::Periodic
    }

    /// Minimum-image form of a displacement `d`: along each periodic axis, `d` less the nearest
    /// whole number of edges (closed axes unchanged). Exact: the result is `d`, `d - L` or
    /// `d + L` (or another multiple) computed in one rounding, so it is bitwise what a test
    /// against ±L/2 gives wherever the two agree, i.e. everywhere but at |d| = L/2 itself.
    #[inline(always)]
    pub fn minimum_image(&self, d: Vec3) -> Vec3 {
        let periods = (d * self.inverse_period + Vec3::splat(IMAGE_ROUNDING)) - Vec3::splat(IMAGE_ROUNDING);
        d - periods * self.period
    }

    /// The edge per axis (0 on closed axes) and its inverse (0 on closed axes): the two vectors
    /// [`Domain::minimum_image`] computes with, for code that images in lanes.
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    pub(crate) fn image_periods(&self) -> (Vec3, Vec3) {
        (self.period, self.inverse_period)
    }

    /// Maps a position into the primary box along periodic axes (closed axes unchanged).
    pub fn wrap(&self, mut x: Vec3) -> Vec3 {
        for k in 0..3 {
            if self.is_periodic(k) {
                let l = self.length[k];
                let mut u = x[k] - self.lo[k];
                if !(0.0..l).contains(&u) {
                    u -= l * (u / l).floor();
                    if u >= l {
                        u = 0.0;
                    }
                    x[k] = self.lo[k] + u;
                }
            }
        }
        x
    }

    /// Reflects a particle that crossed a face of a closed axis back into the box (mirror
    /// position); reverses the normal velocity component (`Reflection::Specular`) or the whole
    /// velocity (`Reflection::BounceBack`, no slip on average). Returns whether it reflected.
    #[inline]
    pub fn reflect(&self, x: &mut Vec3, v: &mut Vec3, rule: Reflection) -> bool {
        let mut reflected = false;
        for k in 0..3 {
            if self.is_periodic(k) {
                continue;
            }
            let (lo, hi) = (self.lo[k], self.hi[k]);
            let crossed = if x[k] < lo {
                x[k] = 2.0 * lo - x[k];
                true
            } else if x[k] > hi {
                x[k] = 2.0 * hi - x[k];
                true
            } else {
                false
            };
            if crossed {
                reflected = true;
                match rule {
                    Reflection::Specular => v[k] = -v[k],
                    Reflection::BounceBack => *v = -*v,
                }
            }
        }
        reflected
    }

    /// Checks that an interaction range fits the box: every periodic edge must be at least
    /// twice `range`, so that minimum image picks the only interacting copy.
    pub fn check_range(&self, range: f64) -> Result<()> {
        for k in 0..3 {
            if self.is_periodic(k) && self.length[k] < 2.0 * range {
                return Err(CoreError::BoxTooSmall { axis: AXIS_NAMES[k], length: self.length[k], range });
            }
        }
        Ok(())
    }

    /// Whether `x` lies inside the box (bounds included) along every closed axis.
    pub fn contains(&self, x: Vec3) -> bool {
        self.closed_axis_outside(x).is_none()
    }

    /// Checks that particle `id` at `x` lies inside the box along the closed axes (the error
    /// names the axis and the bounds).
    pub fn check_inside(&self, id: u32, x: Vec3) -> Result<()> {
        match self.closed_axis_outside(x) {
            None => Ok(()),
            Some(k) => {
                Err(CoreError::OutsideBox { id, axis: AXIS_NAMES[k], coordinate: x[k], lo: self.lo[k], hi: self.hi[k] })
            }
        }
    }

    /// The first closed axis along which `x` lies outside the box, if any.
    fn closed_axis_outside(&self, x: Vec3) -> Option<usize> {
        (0..3).find(|&k| !self.is_periodic(k) && !(self.lo[k]..=self.hi[k]).contains(&x[k]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimum_image_picks_nearest_copy() {
        let d = Domain::periodic(Vec3::new(10.0, 8.0, 6.0)).unwrap();
        let m = d.minimum_image(Vec3::new(9.0, -5.0, 2.9));
        assert_eq!(m, Vec3::new(-1.0, 3.0, 2.9));
    }

    #[test]
    fn closed_axis_is_not_imaged() {
        let d = Domain::new(Vec3::ZERO, Vec3::splat(10.0), [Boundary::Periodic, Boundary::Periodic, Boundary::Closed])
            .unwrap();
        assert_eq!(d.minimum_image(Vec3::new(0.0, 0.0, 9.0)).z, 9.0);
        assert_eq!(d.wrap(Vec3::new(11.0, -1.0, 12.0)), Vec3::new(1.0, 9.0, 12.0));
        assert!(matches!(
            d.check_inside(3, Vec3::new(1.0, 1.0, 12.0)),
            Err(CoreError::OutsideBox { id: 3, axis: 'z', .. })
        ));
    }

    #[test]
    fn box_smaller_than_two_cutoffs_is_rejected() {
        let d = Domain::periodic(Vec3::new(10.0, 1.5, 10.0)).unwrap();
        assert!(matches!(d.check_range(1.0), Err(CoreError::BoxTooSmall { axis: 'y', .. })));
        assert!(d.check_range(0.75).is_ok());
    }

    #[test]
    fn degenerate_box_is_rejected() {
        assert!(Domain::periodic(Vec3::new(1.0, 0.0, 1.0)).is_err());
        assert!(Domain::periodic(Vec3::new(1.0, f64::NAN, 1.0)).is_err());
    }
}
