//! Numbers the contact law is written over: one `f64` (one pair) or, on x86-64, `F64x4` (four
//! pairs, one per lane of an AVX register) and `F64x8` (eight, in an AVX-512 register), so the
//! one law of [`crate::contact`] serves single pairs and batches.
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
    /// Whether any lane of `mask` is true.
    fn any(mask: Self::Mask) -> bool;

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

    #[inline(always)]
    fn any(mask: bool) -> bool {
        mask
    }
}

/// A [`Real`] of several lanes, one pair each, loaded from and stored to the batch's arrays.
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))] // implemented by the x86-64 lane types
pub(crate) trait Lanes: Real {
    /// Lanes in one value (at most [`MAX_LANES`]).
    const LANES: usize;
    /// The values of `values[start..start + LANES]`.
    ///
    /// # Panics
    /// If `values` is shorter than `start + LANES`.
    fn load(values: &[f64], start: usize) -> Self;
    /// Stores the lanes in `values[start..start + LANES]`.
    ///
    /// # Panics
    /// If `values` is shorter than `start + LANES`.
    fn store(self, values: &mut [f64], start: usize);
    /// Lane l holds `value(l)`, put together in registers (a value stored lane by lane and then
    /// loaded whole would wait for the stores: they cannot be forwarded to a wider load).
    fn from_fn(value: impl Fn(usize) -> f64) -> Self;
    /// Whether each lane of `mask` is true, as bits 0 to LANES − 1.
    fn bits(mask: Self::Mask) -> u32;
    /// Truth values from bits 0 to LANES − 1 of `bits`.
    fn from_bits(bits: u32) -> Self::Mask;
}

/// The most lanes of any [`Lanes`] type (scratch arrays are this long).
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
pub(crate) const MAX_LANES: usize = 8;

/// `impl $trait for $lanes` by the lane-wise `$intrinsic` of two values: used inside the lane
/// types' modules, whose values exist only where the CPU runs their instructions.
#[cfg(target_arch = "x86_64")]
macro_rules! lane_wise {
    ($lanes:ident, $trait:ident, $method:ident, $intrinsic:ident) => {
        impl $trait for $lanes {
            type Output = Self;
            #[inline(always)]
            fn $method(self, other: Self) -> Self {
                // SAFETY: the CPU has the type's instructions (see the type).
                Self(unsafe { $intrinsic(self.0, other.0) })
            }
        }
    };
}

#[cfg(target_arch = "x86_64")]
pub(crate) use avx::F64x4;
#[cfg(target_arch = "x86_64")]
pub(crate) use avx512::F64x8;

/// Four lanes in one AVX register.
#[cfg(target_arch = "x86_64")]
mod avx {
    use super::{Lanes, Real};
    use std::arch::x86_64::*;
    use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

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

    impl Lanes for F64x4 {
        const LANES: usize = 4;

        #[inline(always)]
        fn load(values: &[f64], start: usize) -> Self {
            let lanes = &values[start..start + 4];
            // SAFETY: AVX is there (see the type); the four values exist (checked above).
            Self(unsafe { _mm256_loadu_pd(lanes.as_ptr()) })
        }

        #[inline(always)]
        fn store(self, values: &mut [f64], start: usize) {
            let lanes = &mut values[start..start + 4];
            // SAFETY: AVX is there (see the type); the four places exist (checked above).
            unsafe { _mm256_storeu_pd(lanes.as_mut_ptr(), self.0) };
        }

        #[inline(always)]
        fn from_fn(value: impl Fn(usize) -> f64) -> Self {
            // SAFETY: AVX is there (see the type).
            Self(unsafe { _mm256_setr_pd(value(0), value(1), value(2), value(3)) })
        }

        #[inline(always)]
        fn bits(mask: Self) -> u32 {
            // SAFETY: AVX is there (see the type).
            unsafe { _mm256_movemask_pd(mask.0) as u32 }
        }

        #[inline(always)]
        fn from_bits(bits: u32) -> Self {
            let lane = |k: u32| if bits >> k & 1 == 1 { -1i64 } else { 0 };
            // SAFETY: AVX is there (see the type).
            Self(unsafe { _mm256_castsi256_pd(_mm256_setr_epi64x(lane(0), lane(1), lane(2), lane(3))) })
        }
    }

    lane_wise!(F64x4, Add, add, _mm256_add_pd);
    lane_wise!(F64x4, Sub, sub, _mm256_sub_pd);
    lane_wise!(F64x4, Mul, mul, _mm256_mul_pd);
    lane_wise!(F64x4, Div, div, _mm256_div_pd);
    lane_wise!(F64x4, BitAnd, bitand, _mm256_and_pd);
    lane_wise!(F64x4, BitOr, bitor, _mm256_or_pd);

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
            <Self as Lanes>::from_bits(if b { 0b1111 } else { 0 })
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

        #[inline(always)]
        fn any(mask: Self) -> bool {
            <Self as Lanes>::bits(mask) != 0
        }
    }
}

/// Eight lanes in one AVX-512 register.
#[cfg(target_arch = "x86_64")]
mod avx512 {
    use super::{Lanes, Real};
    use std::arch::x86_64::*;
    use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

    /// Eight `f64`, one pair each.
    ///
    /// Every operation is an AVX-512F instruction: values of this type may only be made and used
    /// in code that runs after checking that the CPU has AVX-512F (the batch's entry,
    /// `crate::batch::evaluate`, does).
    #[derive(Clone, Copy, Debug)]
    pub(crate) struct F64x8(__m512d);

    /// Eight truth values, one bit each (an AVX-512 mask).
    #[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
    pub(crate) struct Mask8(u8);

    impl BitAnd for Mask8 {
        type Output = Self;
        #[inline(always)]
        fn bitand(self, other: Self) -> Self {
            Self(self.0 & other.0)
        }
    }

    impl BitOr for Mask8 {
        type Output = Self;
        #[inline(always)]
        fn bitor(self, other: Self) -> Self {
            Self(self.0 | other.0)
        }
    }

    impl Not for Mask8 {
        type Output = Self;
        #[inline(always)]
        fn not(self) -> Self {
            Self(!self.0)
        }
    }

    impl Default for F64x8 {
        #[inline(always)]
        fn default() -> Self {
            Self::splat(0.0)
        }
    }

    lane_wise!(F64x8, Add, add, _mm512_add_pd);
    lane_wise!(F64x8, Sub, sub, _mm512_sub_pd);
    lane_wise!(F64x8, Mul, mul, _mm512_mul_pd);
    lane_wise!(F64x8, Div, div, _mm512_div_pd);

    impl Neg for F64x8 {
        type Output = Self;
        #[inline(always)]
        fn neg(self) -> Self {
            // SAFETY: AVX-512F is there (see the type). The sign bit flipped, as `-x` does.
            Self(unsafe {
                _mm512_castsi512_pd(_mm512_xor_si512(_mm512_castpd_si512(self.0), _mm512_set1_epi64(i64::MIN)))
            })
        }
    }

    impl Real for F64x8 {
        type Mask = Mask8;

        #[inline(always)]
        fn splat(x: f64) -> Self {
            // SAFETY: AVX-512F is there (see the type).
            Self(unsafe { _mm512_set1_pd(x) })
        }

        #[inline(always)]
        fn mask(b: bool) -> Mask8 {
            Mask8(if b { 0xff } else { 0 })
        }

        #[inline(always)]
        fn sqrt(self) -> Self {
            // SAFETY: AVX-512F is there (see the type).
            Self(unsafe { _mm512_sqrt_pd(self.0) })
        }

        #[inline(always)]
        fn abs(self) -> Self {
            // SAFETY: AVX-512F is there (see the type).
            Self(unsafe { _mm512_abs_pd(self.0) })
        }

        #[inline(always)]
        fn lt(self, other: Self) -> Mask8 {
            // SAFETY: AVX-512F is there (see the type).
            Mask8(unsafe { _mm512_cmp_pd_mask::<_CMP_LT_OQ>(self.0, other.0) })
        }

        #[inline(always)]
        fn le(self, other: Self) -> Mask8 {
            // SAFETY: AVX-512F is there (see the type).
            Mask8(unsafe { _mm512_cmp_pd_mask::<_CMP_LE_OQ>(self.0, other.0) })
        }

        #[inline(always)]
        fn eq(self, other: Self) -> Mask8 {
            // SAFETY: AVX-512F is there (see the type).
            Mask8(unsafe { _mm512_cmp_pd_mask::<_CMP_EQ_OQ>(self.0, other.0) })
        }

        #[inline(always)]
        fn select(mask: Mask8, yes: Self, no: Self) -> Self {
            // SAFETY: AVX-512F is there (see the type).
            Self(unsafe { _mm512_mask_blend_pd(mask.0, no.0, yes.0) })
        }

        #[inline(always)]
        fn any(mask: Mask8) -> bool {
            mask.0 != 0
        }
    }

    impl Lanes for F64x8 {
        const LANES: usize = 8;

        #[inline(always)]
        fn load(values: &[f64], start: usize) -> Self {
            let lanes = &values[start..start + 8];
            // SAFETY: AVX-512F is there (see the type); the eight values exist (checked above).
            Self(unsafe { _mm512_loadu_pd(lanes.as_ptr()) })
        }

        #[inline(always)]
        fn store(self, values: &mut [f64], start: usize) {
            let lanes = &mut values[start..start + 8];
            // SAFETY: AVX-512F is there (see the type); the eight places exist (checked above).
            unsafe { _mm512_storeu_pd(lanes.as_mut_ptr(), self.0) };
        }

        #[inline(always)]
        fn from_fn(value: impl Fn(usize) -> f64) -> Self {
            // SAFETY: AVX-512F is there (see the type).
            Self(unsafe {
                _mm512_setr_pd(value(0), value(1), value(2), value(3), value(4), value(5), value(6), value(7))
            })
        }

        #[inline(always)]
        fn bits(mask: Mask8) -> u32 {
            mask.0 as u32
        }

        #[inline(always)]
        fn from_bits(bits: u32) -> Mask8 {
            Mask8(bits as u8)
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

    /// Every operation of `L`, lane by lane, against the scalar one, on values with zeros of
    /// both signs, NaNs, infinities and a subnormal.
    fn every_lane_of<L: Lanes>() {
        let xs = [
            1.5,
            -0.0,
            f64::NAN,
            3.0e-310,
            -2.25,
            f64::INFINITY,
            7.0,
            0.1,
            0.0,
            -1.0,
            2.0,
            f64::NAN,
            5.0,
            -3.0,
            1e300,
            0.5,
        ];
        let ys = [
            0.3,
            0.0,
            1.0,
            f64::NAN,
            -2.25,
            2.0,
            -7.0,
            0.2,
            -0.0,
            f64::NEG_INFINITY,
            2.0,
            f64::NAN,
            5.0,
            0.0,
            1e300,
            -0.5,
        ];
        for start in (0..xs.len()).step_by(L::LANES) {
            let (a, b) = (L::load(&xs, start), L::load(&ys, start));
            for l in 0..L::LANES {
                let (x, y) = (xs[start + l], ys[start + l]);
                let lane = |v: L| {
                    let mut out = [0.0; MAX_LANES];
                    v.store(&mut out, 0);
                    out[l]
                };
                let truth = |m: L::Mask| L::bits(m) >> l & 1 == 1;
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
                assert_eq!(truth(!a.lt(b) & a.le(b) | L::mask(false)), x == y);
                assert!(truth(L::mask(true)) && !truth(L::mask(false)));
                same(lane(L::select(a.lt(b), a, b)), if x < y { x } else { y });
            }
        }
        assert_eq!(L::bits(L::from_bits(0b1010)), 0b1010);
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn every_lane_is_the_scalar_operation_bit_for_bit() {
        if std::arch::is_x86_feature_detected!("avx2") {
            every_lane_of::<F64x4>();
        }
        if std::arch::is_x86_feature_detected!("avx512f") {
            every_lane_of::<F64x8>();
        }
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
