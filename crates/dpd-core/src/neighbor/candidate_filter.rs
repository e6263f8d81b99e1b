//! The list build's inner loop, four candidates at a time: which of a run of consecutive
//! positions lie closer than a radius to an origin, written as their storage indices.
//!
//! On x86-64 CPUs with AVX2 the run is filtered in groups of four with vector instructions;
//! elsewhere nothing is done here and the caller's scalar loop takes the whole run. Both compute
//! each squared distance with the same operations in the same order, (dx² + dy²) + dz² without
//! fused multiply-adds, so the kept set is bitwise the scalar one (a test compares them).

/// Whether this CPU runs [`within_radius_in_fours`].
#[cfg_attr(not(target_arch = "x86_64"), allow(unused_imports))]
pub(super) use crate::lanes::avx2_available as available;

#[cfg(target_arch = "x86_64")]
pub(super) use avx2::within_radius_in_fours;

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use crate::lanes::PACKED;
    use crate::Vec3;
    use std::arch::x86_64::*;

    /// Filters the first `count` of `positions` (storage indices `first`, `first` + 1, …) in
    /// groups of four against `origin`: writes the indices of those with |x − origin|² <
    /// `radius_squared` to the front of `out` in order, and returns (candidates consumed,
    /// indices kept). A last group of fewer than four is filtered too (its lanes past `count`
    /// masked off) where `positions` and `out` reach that group's end; otherwise it is left to the
    /// caller's scalar loop. Slots of `out` past the kept ones may be overwritten. Inlined only
    /// into callers compiled for AVX2 too.
    ///
    /// # Safety
    /// The CPU supports AVX2 ([`super::available`]).
    ///
    /// # Panics
    /// If `positions` or `out` is shorter than `count` (the caller sizes them so).
    #[inline]
    #[target_feature(enable = "avx2,popcnt")]
    pub(in crate::neighbor) unsafe fn within_radius_in_fours(
        positions: &[Vec3],
        count: usize,
        origin: Vec3,
        radius_squared: f64,
        first: u32,
        out: &mut [u32],
    ) -> (usize, usize) {
        assert!(positions.len() >= count && out.len() >= count);
        let padded = count.div_ceil(4) * 4;
        let groups = if positions.len() >= padded && out.len() >= padded { padded / 4 } else { count / 4 };
        // glam's DVec3 is #[repr(C)] { x, y, z }: a group of four is 12 consecutive f64.
        let coordinates = positions.as_ptr().cast::<f64>();
        let (ox, oy, oz) = (_mm256_set1_pd(origin.x), _mm256_set1_pd(origin.y), _mm256_set1_pd(origin.z));
        let limit = _mm256_set1_pd(radius_squared);
        let mut kept = 0;
        for g in 0..groups {
            // SAFETY: group g's 12 coordinates lie inside `positions` (4 groups <= its length);
            // `kept` is at most 4 g, so the four slots written from it lie below 4 (g + 1) <=
            // out.len().
            unsafe {
                let p = coordinates.add(12 * g);
                // [x0 y0 z0 x1], [y1 z1 x2 y2], [z2 x3 y3 z3] to x, y and z of the four.
                let (a, b, c) = (_mm256_loadu_pd(p), _mm256_loadu_pd(p.add(4)), _mm256_loadu_pd(p.add(8)));
                let ab = _mm256_blend_pd::<0b1100>(a, b); // x0 y0 x2 y2
                let ac = _mm256_permute2f128_pd::<0x21>(a, c); // z0 x1 z2 x3
                let bc = _mm256_blend_pd::<0b1100>(b, c); // y1 z1 y3 z3
                let dx = _mm256_sub_pd(_mm256_shuffle_pd::<0b1010>(ab, ac), ox);
                let dy = _mm256_sub_pd(_mm256_shuffle_pd::<0b0101>(ab, bc), oy);
                let dz = _mm256_sub_pd(_mm256_shuffle_pd::<0b1010>(ac, bc), oz);
                let xy = _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy));
                let squared = _mm256_add_pd(xy, _mm256_mul_pd(dz, dz));
                let within = _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(squared, limit)) as usize;
                // Lanes past `count` (a last, partial group) are not candidates.
                let mask = within & (0b1111 >> (4 * (g + 1)).saturating_sub(count));
                let offsets = _mm_loadu_si128(PACKED[mask].as_ptr().cast());
                let indices = _mm_add_epi32(offsets, _mm_set1_epi32((first as usize + 4 * g) as i32));
                _mm_storeu_si128(out.as_mut_ptr().add(kept).cast(), indices);
                kept += mask.count_ones() as usize;
            }
        }
        ((4 * groups).min(count), kept)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Vec3;
    use proptest::prelude::*;

    /// The scalar filter the list build runs where the vector one does not.
    fn scalar(positions: &[Vec3], origin: Vec3, radius_squared: f64, first: u32) -> Vec<u32> {
        (first..)
            .zip(positions)
            .filter(|(_, &x)| (x - origin).length_squared() < radius_squared)
            .map(|(j, _)| j)
            .collect()
    }

    /// The vector filter on the first `count` of `positions` (the rest readable, as the list
    /// build's later strips are) with `slack` spare slots of output, followed by the scalar loop
    /// on what it left, as the list build runs them (the scalar loop alone without AVX2).
    fn filtered(
        positions: &[Vec3],
        count: usize,
        slack: usize,
        origin: Vec3,
        radius_squared: f64,
        first: u32,
    ) -> Vec<u32> {
        let mut out = vec![u32::MAX; count + slack];
        let (mut consumed, mut kept) = (0, 0);
        #[cfg(target_arch = "x86_64")]
        if available() {
            // SAFETY: the CPU has AVX2 (checked just above).
            (consumed, kept) =
                unsafe { within_radius_in_fours(positions, count, origin, radius_squared, first, &mut out) };
        }
        let room = positions.len().min(count + slack) >= count.div_ceil(4) * 4;
        let expected = if room { count } else { count / 4 * 4 };
        assert_eq!(consumed, expected * usize::from(available()));
        out.truncate(kept);
        out.extend(scalar(&positions[consumed..count], origin, radius_squared, first + consumed as u32));
        out
    }

    proptest! {
        /// The same indices as the scalar loop, in the same order, for runs of any length, with
        /// distances spread around the radius and one exactly at it, and with 0-4 positions
        /// readable and 0-4 output slots spare beyond the run (a partial last group is masked
        /// where both reach its end, left to the scalar loop where not).
        #[test]
        fn keeps_what_the_scalar_loop_keeps(
            coords in proptest::collection::vec((-2.0f64..2.0, -2.0f64..2.0, -2.0f64..2.0), 0..40),
            origin in (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0),
            radius in 0.1f64..2.5,
            first in 0u32..1_000_000,
            extra in 0usize..5,
            slack in 0usize..5,
        ) {
            let origin = Vec3::new(origin.0, origin.1, origin.2);
            let mut positions: Vec<Vec3> = coords.iter().map(|&(x, y, z)| Vec3::new(x, y, z)).collect();
            // Candidate 2 lies exactly at the radius, which neither keeps.
            let radius_squared = match positions.get_mut(2) {
                Some(p) => {
                    *p = origin + Vec3::new(radius, 0.0, 0.0);
                    (*p - origin).length_squared()
                }
                None => radius * radius,
            };
            let count = positions.len() - extra.min(positions.len());
            prop_assert_eq!(
                filtered(&positions, count, slack, origin, radius_squared, first),
                scalar(&positions[..count], origin, radius_squared, first)
            );
        }
    }

    #[test]
    fn a_run_far_inside_is_kept_whole_and_far_outside_not_at_all() {
        let near: Vec<Vec3> = (0..11).map(|k| Vec3::new(0.01 * k as f64, 0.0, 0.0)).collect();
        assert_eq!(filtered(&near, 11, 1, Vec3::ZERO, 1.0, 7), (7..18).collect::<Vec<u32>>());
        assert_eq!(filtered(&near, 9, 3, Vec3::ZERO, 1.0, 7), (7..16).collect::<Vec<u32>>(), "two masked lanes");
        let far: Vec<Vec3> = near.iter().map(|p| *p + Vec3::splat(5.0)).collect();
        assert!(filtered(&far, 11, 1, Vec3::ZERO, 1.0, 7).is_empty());
        let nan = vec![Vec3::splat(f64::NAN); 8];
        assert!(filtered(&nan, 8, 0, Vec3::ZERO, 1.0, 0).is_empty(), "a NaN position is never within the radius");
    }
}
