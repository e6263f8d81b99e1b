//! The contact scan's filter (kernels with history, [`crate::sweep`]), four listed pairs at a
//! time: which slots of a window of a pair list hold a pair within reach.
//!
//! On x86-64 CPUs with AVX2 the window is filtered in groups of four with vector instructions
//! (the positions gathered by index); elsewhere nothing is done here and the sweep's scalar loop
//! takes the whole window. Both image each separation (unless the window's rows are direct,
//! [`crate::neighbor::PairList::is_direct`]) and square it with the same operations in the same
//! order as [`crate::Domain::minimum_image`] and `length_squared`, without fused multiply-adds,
//! and shrink the reach by a [`crate::RadiusCutoff`] as `cap_squared` does, so the kept slots
//! are bitwise the scalar loop's (a test compares them).

/// Whether this CPU runs [`within_reach_in_fours`].
#[cfg_attr(not(target_arch = "x86_64"), allow(unused_imports))]
pub(crate) use crate::lanes::avx2_available as available;

#[cfg(target_arch = "x86_64")]
pub(crate) use avx2::within_reach_in_fours;

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use crate::domain::IMAGE_ROUNDING;
    use crate::lanes::PACKED;
    use crate::{Domain, RadiusCutoff, Vec3};
    use std::arch::x86_64::*;

    /// Filters the whole groups of four of a window of listed pairs: slot k of the window pairs
    /// particle `rows[k]` with particle `partners[k]`. Writes the offsets k (in order) of the
    /// slots whose separation r = x_i − x_j (its minimum image with `IMAGE`; without, the
    /// caller knows x_i − x_j is its own image) has |r|² below `reach_squared`, or
    /// below (slope (R_i + R_j) + offset)² of `rule` where that is smaller (with `RADIUS_RULE`),
    /// to the front of `out`, and returns (slots consumed, offsets kept). The last `len % 4`
    /// slots are left to the caller's scalar loop; so is the whole window when the positions
    /// XX of `out` past the kept ones may be overwritten.
    ///
    /// # Safety
    /// The CPU supports AVX2 ([`super::available`]), and every index in `rows` and `partners`
    /// is below `positions.len()` (and `radii.len()` with `RADIUS_RULE`): they are read without
    /// a bound check (checked only in debug builds).
    ///
    /// # Panics
    /// If `out` is shorter than the window.
    #[inline]
    #[target_feature(enable = "avx2,popcnt")]
    #[allow(clippy::too_many_arguments)] // one filter, its inputs spelled out
    pub(crate) unsafe fn within_reach_in_fours<const RADIUS_RULE: bool, const IMAGE: bool>(
        positions: &[Vec3],
        radii: &[f64],
        rows: &[u32],
        partners: &[u32],
        domain: &Domain,
        reach_squared: f64,
        rule: RadiusCutoff,
        out: &mut [u32],
    ) -> (usize, usize) {
        let count = rows.len().min(partners.len());
        assert!(out.len() >= count);
        debug_assert!(rows[..count].iter().chain(&partners[..count]).all(|&k| (k as usize) < positions.len()));
        debug_assert!(
            !RADIUS_RULE || rows[..count].iter().chain(&partners[..count]).all(|&k| (k as usize) < radii.len())
        );
        let groups = count / 4;
        // glam's DVec3 is #[repr(C)] { x, y, z }: coordinate c of particle k is f64 number 3k + c.
        let coordinates = positions.as_ptr().cast::<f64>();
        let (period, inverse) = domain.image_periods();
        let round = _mm256_set1_pd(IMAGE_ROUNDING);
        let reach = _mm256_set1_pd(reach_squared);
        let (slope, offset) = (_mm256_set1_pd(rule.slope), _mm256_set1_pd(rule.offset));
        let first_three = _mm256_setr_epi64x(-1, -1, -1, 0);
        let mut kept = 0;
        // Group g's separations d = x_i − x_j as (dx, dy, dz, 0), each from two masked loads (the
        // fourth lane is never read).
        // SAFETY (of each call): g < groups, so slots 4g..4g + 4 lie in the window; the gathered
        // indices lie in `positions` (the caller's contract), and a masked load reads only its
        // first three lanes, one particle's coordinates.
        let separations = |g: usize| unsafe {
            let separation = |k: usize| {
                let (i, j) = (*rows.get_unchecked(4 * g + k) as usize, *partners.get_unchecked(4 * g + k) as usize);
                let xi = _mm256_maskload_epi64(coordinates.add(3 * i).cast(), first_three);
                let xj = _mm256_maskload_epi64(coordinates.add(3 * j).cast(), first_three);
                _mm256_sub_pd(_mm256_castsi256_pd(xi), _mm256_castsi256_pd(xj))
            };
            (separation(0), separation(1), separation(2), separation(3))
        };
        // The loads run two groups ahead of the arithmetic, so their latency overlaps the
        // groups' before (the last groups load the last one again).
        if groups == 0 {
            return (0, 0);
        }
        let (mut next, mut after) = (separations(0), separations(1.min(groups - 1)));
        for g in 0..groups {
            let (d0, d1, d2, d3) = next;
            (next, after) = (after, separations((g + 2).min(groups - 1)));
            // SAFETY: `kept` is at most 4 g, so the four offsets written from it lie below
            // 4 (g + 1) <= count <= out.len().
            unsafe {
                // The four separations transposed to dx, dy and dz.
                let (xz01, yw01) = (_mm256_unpacklo_pd(d0, d1), _mm256_unpackhi_pd(d0, d1));
                let (xz23, yw23) = (_mm256_unpacklo_pd(d2, d3), _mm256_unpackhi_pd(d2, d3));
                let image = |d: __m256d, p: f64, q: f64| {
                    if !IMAGE {
                        return d;
                    }
                    let scaled = _mm256_add_pd(_mm256_mul_pd(d, _mm256_set1_pd(q)), round);
                    _mm256_sub_pd(d, _mm256_mul_pd(_mm256_sub_pd(scaled, round), _mm256_set1_pd(p)))
                };
                let rx = image(_mm256_permute2f128_pd::<0x20>(xz01, xz23), period.x, inverse.x);
                let ry = image(_mm256_permute2f128_pd::<0x20>(yw01, yw23), period.y, inverse.y);
                let rz = image(_mm256_permute2f128_pd::<0x31>(xz01, xz23), period.z, inverse.z);
                let xy = _mm256_add_pd(_mm256_mul_pd(rx, rx), _mm256_mul_pd(ry, ry));
                let squared = _mm256_add_pd(xy, _mm256_mul_pd(rz, rz));
                let limit = if RADIUS_RULE {
                    let radius = |k: &[u32]| {
                        let at = |l: usize| *radii.get_unchecked(*k.get_unchecked(4 * g + l) as usize);
                        _mm256_setr_pd(at(0), at(1), at(2), at(3))
                    };
                    let (a, b) = (radius(rows), radius(partners));
                    let distance = _mm256_add_pd(_mm256_mul_pd(slope, _mm256_add_pd(a, b)), offset);
                    let capped = _mm256_mul_pd(distance, distance);
                    _mm256_blendv_pd(reach, capped, _mm256_cmp_pd::<_CMP_LT_OQ>(capped, reach))
                } else {
                    reach
                };
                let mask = _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(squared, limit)) as usize;
                let offsets = _mm_loadu_si128(PACKED[mask].as_ptr().cast());
                let slots = _mm_add_epi32(offsets, _mm_set1_epi32((4 * g) as i32));
                _mm_storeu_si128(out.as_mut_ptr().add(kept).cast(), slots);
                kept += mask.count_ones() as usize;
            }
        }
        (4 * groups, kept)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Boundary, Domain, RadiusCutoff, Vec3};
    use proptest::prelude::*;

    /// The particles and the reach the slots are filtered against.
    struct Setup<'a> {
        positions: &'a [Vec3],
        radii: &'a [f64],
        domain: &'a Domain,
        reach_squared: f64,
        rule: Option<RadiusCutoff>,
    }

    /// The sweep's scalar loop: the offsets of the slots within reach, their separations
    /// imaged with `image` (else taken as they are, as for direct rows).
    fn scalar(setup: &Setup<'_>, slots: &[(u32, u32)], image: bool) -> Vec<u32> {
        let Setup { positions, radii, domain, reach_squared, rule } = *setup;
        (0..)
            .zip(slots)
            .filter(|&(_, &(i, j))| {
                let (i, j) = (i as usize, j as usize);
                let d = positions[i] - positions[j];
                let r2 = if image { domain.minimum_image(d) } else { d }.length_squared();
                let c2 = rule.map_or(reach_squared, |rule| rule.cap_squared(reach_squared, radii[i], radii[j]));
                r2 < c2
            })
            .map(|(k, _)| k)
            .collect()
    }

    /// The vector filter followed by the scalar loop on the slots it left, as the sweep runs
    /// them (the scalar loop alone without AVX2), imaging with `image`.
    fn filtered(setup: &Setup<'_>, slots: &[(u32, u32)], image: bool) -> Vec<u32> {
        let Setup { positions, radii, domain, reach_squared, rule } = *setup;
        let (rows, partners): (Vec<u32>, Vec<u32>) = slots.iter().copied().unzip();
        let mut out = vec![u32::MAX; slots.len()];
        let (mut consumed, mut kept) = (0, 0);
        #[cfg(target_arch = "x86_64")]
        if available() {
            let filter = match (rule, image) {
                (Some(_), true) => within_reach_in_fours::<true, true>,
                (None, true) => within_reach_in_fours::<false, true>,
                (Some(_), false) => within_reach_in_fours::<true, false>,
                (None, false) => within_reach_in_fours::<false, false>,
            };
            let rule = rule.unwrap_or(RadiusCutoff { slope: 0.0, offset: 0.0 });
            // SAFETY: the CPU has AVX2 (checked just above); every index is below the particle
            // count (the strategy draws them so).
            (consumed, kept) =
                unsafe { filter(positions, radii, &rows, &partners, domain, reach_squared, rule, &mut out) };
        }
        assert_eq!(consumed, slots.len() / 4 * 4 * usize::from(available()));
        out.truncate(kept);
        let rest = scalar(setup, &slots[consumed..], image);
        out.extend(rest.iter().map(|&k| k + consumed as u32));
        out
    }

    proptest! {
        /// The same slots as the scalar loop, in the same order, in a box periodic on x and y
        /// and closed on z, with separations spread across the box (so across the periodic
        /// faces), with and without a radius rule, imaged or taken as they are (direct rows),
        /// and with one pair exactly at the reach, which neither keeps.
        #[test]
        fn keeps_what_the_scalar_loop_keeps(
            coords in proptest::collection::vec((0.0f64..6.0, 0.0f64..5.0, 0.0f64..7.0, 0.2f64..0.8), 2..40),
            picks in proptest::collection::vec((0usize..1000, 0usize..1000), 0..60),
            reach in 0.5f64..3.0,
            rule in proptest::option::of((0.5f64..1.5, 0.0f64..0.5)),
        ) {
            let domain = Domain::new(
                Vec3::ZERO,
                Vec3::new(6.0, 5.0, 7.0),
                [Boundary::Periodic, Boundary::Periodic, Boundary::Closed],
            )
            .unwrap();
            let mut positions: Vec<Vec3> = coords.iter().map(|&(x, y, z, _)| Vec3::new(x, y, z)).collect();
            let radii: Vec<f64> = coords.iter().map(|c| c.3).collect();
            let n = positions.len();
            positions[1] = positions[0] + Vec3::new(0.0, 0.0, reach);
            let reach_squared = (positions[0] - positions[1]).length_squared();
            let mut slots: Vec<(u32, u32)> = picks.iter().map(|&(i, j)| ((i % n) as u32, (j % n) as u32)).collect();
            slots.insert(slots.len() / 2, (0, 1));
            let rule = rule.map(|(slope, offset)| RadiusCutoff { slope, offset });
            let setup = Setup { positions: &positions, radii: &radii, domain: &domain, reach_squared, rule };
            for image in [true, false] {
                prop_assert_eq!(filtered(&setup, &slots, image), scalar(&setup, &slots, image), "image {}", image);
            }
        }
    }

    #[test]
    fn a_nan_position_is_never_within_reach_and_pairs_image_across_the_faces() {
        let domain = Domain::periodic(Vec3::splat(10.0)).unwrap();
        let mut positions = vec![Vec3::splat(1.0), Vec3::splat(1.1), Vec3::splat(9.9), Vec3::splat(f64::NAN)];
        let radii = [0.5; 4];
        // Within 2 of each other: (0, 1), and (0, 2) across the periodic faces (1.1 apart on
        // each axis); not (1, 2) (1.2 apart on each axis); never a pair with the NaN particle 3.
        let slots = [(0, 1), (0, 3), (3, 0), (2, 0), (1, 2), (0, 1), (3, 3), (2, 1)];
        let with_nan = positions.clone();
        positions[3] = Vec3::splat(1.2);
        let setup = |positions, rule| Setup { positions, radii: &radii, domain: &domain, reach_squared: 4.0, rule };
        assert_eq!(filtered(&setup(&with_nan, None), &slots, true), vec![0, 3, 5]);
        assert_eq!(filtered(&setup(&positions, None), &slots, true), vec![0, 1, 2, 3, 5, 6]);
        // Taken as they are (as for direct rows), (2, 0) lies 8.9 apart on each axis.
        assert_eq!(filtered(&setup(&positions, None), &slots, false), vec![0, 1, 2, 5, 6]);
        // A rule of 0.1 (R_i + R_j) = 0.1 keeps only particle 3 with itself.
        let tight = Some(RadiusCutoff { slope: 0.1, offset: 0.0 });
        assert_eq!(filtered(&setup(&positions, tight), &slots, true), vec![6]);
    }
}
