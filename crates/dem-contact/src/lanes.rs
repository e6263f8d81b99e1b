//! Numbers the contact law is written over: one `f64` (one pair) or, on x86-64, `F64x4` (four
//! pairs, one per lane of an AVX register), so the one law of [`crate::contact`] serves single
//! pairs and batches.
//!
//! Every lane operation is the scalar IEEE operation (no fused multiply-adds, no reassociation)
//! and a branch becomes a select of both outcomes, so a lane's result is bitwise the scalar
//! one.

use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

/// The arithmetic the contact law needs.
pub(crate) trait Real:
    Copy + Default + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self>
{
    /// A per-lane truth value.
    type Mask: Copy + Default + BitAnd<Output = Self::Mask> + BitOr<Output = Self::Mask> + Not<Output = Self::Mask>;
    /// `x` in every lane.
    fn splat(x: f64) -> Self;
    /// `b` in every lane.
    fn mask(b: bool) -> Self::Mask;
    /// √x ([`f64::sqrt`]).
    fn sqrt(self) -> Self;
    /// |x|.
    fn abs(self) -> Self;
    /// self < other.
    fn lt(self, other: Self) -> Self::Mask;
    /// self ≤ other.
    fn le(self, other: Self) -> Self::Mask;
    /// self == other.
    fn eq(self, other: Self) -> Self::Mask;
    /// `yes` where `mask`, else `no`.
    fn select(mask: Self::Mask, yes: Self, no: Self) -> Self;

    /// self > other.
    #[inline(always)]
    fn gt(self, other: Self) -> Self::Mask {
        other.lt(self)
    }

    /// self ≥ other.
    #[inline(always)]
    fn ge(self, other: Self) -> Self::Mask {
        other.le(self)
    }

    /// The larger of the two: `other` where self < other or self is NaN, else self (so a
    /// NaN `other` gives self, and of two zeros self).
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        Self::select(self.lt(other) | self.ne(self), other, self)
    }

    /// self ≠ other (true where either is NaN).
    #[inline(always)]
    fn ne(self, other: Self) -> Self::Mask {
        !self.eq(other)
    }
}

impl Real for f64 {
    type Mask = bool;

    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }

    #[inline(always)]
    fn mask(b: bool) -> bool {
        b
    }

    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }

    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }

    #[inline(always)]
    fn lt(self, other: Self) -> bool {
        self < other
    }

    #[inline(always)]
    fn le(self, other: Self) -> bool {
        self <= other
    }

    #[inline(always)]
    fn eq(self, other: Self) -> bool {
        self == other
    }

    #[inline(always)]
    fn select(mask: bool, yes: Self, no: Self) -> Self {
        if mask {
            yes
        } else {
            no
        }
    }
}

#[cfg(target_arch = "x86_64")]
pub(crate) use avx::{F64x4, LANES};

/// Four lanes in one AVX register.
#[cfg(target_arch = "x86_64")]
mod avx {
    use super::Real;
    use std::arch::x86_64::*;
    use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

    /// Lanes of [`F64x4`].
    pub(crate) const LANES: usize = 4;

    /// Four `f64`, one pair each, or four truth values (all bits set for true).
    ///
    /// Every operation is an AVX instruction: values of this type may only be made and used in
    /// code that runs after checking that the CPU has AVX2 (the batch's entry,
    /// `crate::batch::evaluate`, does).
    #[derive(Clone, Copy, Debug)]
    pub(crate) struct F64x4(pub(crate) __m256d);

    impl Default for F64x4 {
        #[inline(always)]
        fn default() -> Self {
            Self::splat(0.0)
        }
    }

    impl F64x4 {
        /// The four values from `values[start..start + 4]`.
        ///
        /// # Panics
        /// If `values` is shorter than `start + 4`.
        #[inline(always)]
        pub(crate) fn load(values: &[f64], start: usize) -> Self {
            let lanes = &values[start..start + LANES];
            // SAFETY: AVX is there (see the type); the four values exist (checked above).
            Self(unsafe { _mm256_loadu_pd(lanes.as_ptr()) })
        }

        /// The four lanes.
        #[inline(always)]
        pub(crate) fn to_array(self) -> [f64; LANES] {
            let mut out = [0.0; LANES];
            // SAFETY: AVX is there (see the type); `out` holds four values.
            unsafe { _mm256_storeu_pd(out.as_mut_ptr(), self.0) };
            out
        }

        /// Stores the four lanes in `values[start..start + 4]`.
        ///
        /// # Panics
        /// If `values` is shorter than `start + 4`.
        #[inline(always)]
        pub(crate) fn store(self, values: &mut [f64], start: usize) {
            let lanes = &mut values[start..start + LANES];
            // SAFETY: AVX is there (see the type); the four places exist (checked above).
            unsafe { _mm256_storeu_pd(lanes.as_mut_ptr(), self.0) };
        }

        /// Whether each lane is true, as bits 0-3.
        #[inline(always)]
        pub(crate) fn bits(self) -> u32 {
            // SAFETY: AVX is there (see the type).
            unsafe { _mm256_movemask_pd(self.0) as u32 }
        }

        /// Truth values from bits 0-3 of `bits`.
        #[inline(always)]
        pub(crate) fn from_bits(bits: u32) -> Self {
            let lane = |k: u32| if bits >> k & 1 == 1 { -1i64 } else { 0 };
            // SAFETY: AVX is there (see the type).
            Self(unsafe { _mm256_castsi256_pd(_mm256_setr_epi64x(lane(0), lane(1), lane(2), lane(3))) })
        }
    }

    macro_rules! lane_wise {
        ($trait:ident, $method:ident, $intrinsic:ident) => {
            impl $trait for F64x4 {
                type Output = Self;
                #[inline(always)]
                fn $method(self, other: Self) -> Self {
                    // SAFETY: AVX is there (see the type).
                    Self(unsafe { $intrinsic(self.0, other.0) })
                }
            }
        };
    }

    lane_wise!(Add, add, _mm256_add_pd);
    lane_wise!(Sub, sub, _mm256_sub_pd);
    lane_wise!(Mul, mul, _mm256_mul_pd);
    lane_wise!(Div, div, _mm256_div_pd);
    lane_wise!(BitAnd, bitand, _mm256_and_pd);
    lane_wise!(BitOr, bitor, _mm256_or_pd);

    impl Neg for F64x4 {
        type Output = Self;
        #[inline(always)]
        fn neg(self) -> Self {
            // SAFETY: AVX is there (see the type).
            Self(unsafe { _mm256_xor_pd(self.0, _mm256_set1_pd(-0.0)) })
        }
    }

    impl Not for F64x4 {
        type Output = Self;
        #[inline(always)]
        fn not(self) -> Self {
            // SAFETY: AVX is there (see the type).
            Self(unsafe { _mm256_xor_pd(self.0, _mm256_castsi256_pd(_mm256_set1_epi64x(-1))) })
        }
    }

    impl Real for F64x4 {
        type Mask = F64x4;

        #[inline(always)]
        fn splat(x: f64) -> Self {
            // SAFETY: AVX is there (see the type).
            Self(unsafe { _mm256_set1_pd(x) })
        }

        #[inline(always)]
        fn mask(b: bool) -> Self {
            Self::from_bits(if b { 0b1111 } else { 0 })
        }

        #[inline(always)]
        fn sqrt(self) -> Self {
            // SAFETY: AVX is there (see the type).
            Self(unsafe { _mm256_sqrt_pd(self.0) })
        }

        #[inline(always)]
        fn abs(self) -> Self {
            // SAFETY: AVX is there (see the type).
            Self(unsafe { _mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0) })
        }

        #[inline(always)]
        fn lt(self, other: Self) -> Self {
            // SAFETY: AVX is there (see the type).
            Self(unsafe { _mm256_cmp_pd::<_CMP_LT_OQ>(self.0, other.0) })
        }

        #[inline(always)]
        fn le(self, other: Self) -> Self {
            // SAFETY: AVX is there (see the type).
            Self(unsafe { _mm256_cmp_pd::<_CMP_LE_OQ>(self.0, other.0) })
        }

        #[inline(always)]
        fn eq(self, other: Self) -> Self {
            // SAFETY: AVX is there (see the type).
            Self(unsafe { _mm256_cmp_pd::<_CMP_EQ_OQ>(self.0, other.0) })
        }

        #[inline(always)]
        fn select(mask: Self, yes: Self, no: Self) -> Self {
            // SAFETY: AVX is there (see the type).
            Self(unsafe { _mm256_blendv_pd(no.0, yes.0, mask.0) })
        }
    }
}

/// A vector of three [`Real`]s, with glam's `DVec3` operations in glam's order of operations
/// (so `V3<f64>` gives bitwise `DVec3`'s results).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct V3<R> {
    pub(crate) x: R,
    pub(crate) y: R,
    pub(crate) z: R,
}

impl<R: Real> V3<R> {
    /// (x, y, z).
    #[inline(always)]
    pub(crate) fn new(x: R, y: R, z: R) -> Self {
        Self { x, y, z }
    }

    /// The zero vector.
    #[inline(always)]
    pub(crate) fn zero() -> Self {
        Self::splat(R::splat(0.0))
    }

    #[inline(always)]
    fn splat(a: R) -> Self {
        Self::new(a, a, a)
    }

    /// (x·x') + (y·y') + (z·z').
    #[inline(always)]
    pub(crate) fn dot(self, o: Self) -> R {
        (self.x * o.x) + (self.y * o.y) + (self.z * o.z)
    }

    /// The cross product, as glam computes it.
    #[inline(always)]
    pub(crate) fn cross(self, o: Self) -> Self {
        Self::new(self.y * o.z - o.y * self.z, self.z * o.x - o.z * self.x, self.x * o.y - o.x * self.y)
    }

    /// |v|².
    #[inline(always)]
    pub(crate) fn length_squared(self) -> R {
        self.dot(self)
    }

    /// |v|.
    #[inline(always)]
    pub(crate) fn length(self) -> R {
        self.dot(self).sqrt()
    }

    /// Each component times `s`.
    #[inline(always)]
    pub(crate) fn scale(self, s: R) -> Self {
        Self::new(self.x * s, self.y * s, self.z * s)
    }

    /// Each component over `s`.
    #[inline(always)]
    pub(crate) fn over(self, s: R) -> Self {
        Self::new(self.x / s, self.y / s, self.z / s)
    }

    /// `yes` where `mask`, else `no`, per lane.
    #[inline(always)]
    pub(crate) fn select(mask: R::Mask, yes: Self, no: Self) -> Self {
        Self::new(R::select(mask, yes.x, no.x), R::select(mask, yes.y, no.y), R::select(mask, yes.z, no.z))
    }
}

impl<R: Real> Add for V3<R> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
}

impl<R: Real> Sub for V3<R> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Self::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
}

impl<R: Real> Neg for V3<R> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Self::new(-self.x, -self.y, -self.z)
    }
}

impl From<dpd_core::Vec3> for V3<f64> {
    #[inline(always)]
    fn from(v: dpd_core::Vec3) -> Self {
        Self::new(v.x, v.y, v.z)
    }
}

impl From<V3<f64>> for dpd_core::Vec3 {
    #[inline(always)]
    fn from(v: V3<f64>) -> Self {
        Self::new(v.x, v.y, v.z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn every_lane_is_the_scalar_operation_bit_for_bit() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            return;
        }
        let xs = [1.5, -0.0, f64::NAN, 3.0e-310, -2.25, f64::INFINITY, 7.0, 0.1, 0.0, -1.0, 2.0, f64::NAN];
        let ys = [0.3, 0.0, 1.0, f64::NAN, -2.25, 2.0, -7.0, 0.2, -0.0, f64::NEG_INFINITY, 2.0, f64::NAN];
        for start in (0..xs.len()).step_by(LANES) {
            let (a, b) = (F64x4::load(&xs, start), F64x4::load(&ys, start));
            for l in 0..LANES {
                let (x, y) = (xs[start + l], ys[start + l]);
                let lane = |v: F64x4| v.to_array()[l];
                let truth = |m: F64x4| m.bits() >> l & 1 == 1;
                let same = |got: f64, want: f64| assert_eq!(got.to_bits(), want.to_bits(), "lane {l}: {x} {y}");
                same(lane(a + b), x + y);
                same(lane(a - b), x - y);
                same(lane(a * b), x * y);
                same(lane(a / b), x / y);
                same(lane(-a), -x);
                same(lane(a.sqrt()), x.sqrt());
                same(lane(a.abs()), x.abs());
                same(lane(a.max(b)), Real::max(x, y));
                assert_eq!(truth(a.lt(b)), x < y);
                assert_eq!(truth(a.le(b)), x <= y);
                assert_eq!(truth(a.eq(b)), x == y);
                assert_eq!(truth(a.ne(b)), x != y);
                assert_eq!(truth(a.gt(b)), x > y);
                assert_eq!(truth(a.ge(b)), x >= y);
                assert_eq!(truth(!a.lt(b) & a.le(b) | F64x4::mask(false)), x == y);
                same(lane(F64x4::select(a.lt(b), a, b)), if x < y { x } else { y });
            }
        }
        assert_eq!(F64x4::from_bits(0b1010).bits(), 0b1010);
    }

    #[test]
    fn max_takes_the_other_where_self_is_nan_and_self_of_two_zeros() {
        assert_eq!(Real::max(f64::NAN, 1.0), 1.0);
        assert_eq!(Real::max(1.0, f64::NAN), 1.0);
        assert_eq!(Real::max(-0.0, 0.0).to_bits(), (-0.0f64).to_bits());
        assert_eq!(Real::max(-2.0, 3.0), 3.0);
    }

    #[test]
    fn the_vector_operations_are_glams() {
        use dpd_core::Vec3;
        let (a, b) = (Vec3::new(0.3, -1.7, 2.9), Vec3::new(-0.11, 0.5, 1.3e-3));
        let (va, vb) = (V3::from(a), V3::from(b));
        let same = |x: Vec3, y: Vec3| assert_eq!(x.to_array().map(f64::to_bits), y.to_array().map(f64::to_bits));
        assert_eq!(va.dot(vb).to_bits(), a.dot(b).to_bits());
        same(va.cross(vb).into(), a.cross(b));
        assert_eq!(va.length().to_bits(), a.length().to_bits());
        same(va.scale(0.7).into(), a * 0.7);
        same(va.over(0.7).into(), a / 0.7);
    }
}
