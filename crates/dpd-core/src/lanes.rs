//! What the vector filters of the list build and of the contact scan share: whether the CPU
//! runs them, and the positions of the set bits of a 4-bit lane mask, packed to the front (what
//! they store to compact the lanes they keep).

/// Whether this CPU runs the AVX2 filters (x86-64 with AVX2 and POPCNT; checked once and cached
/// by the standard library).
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))] // the filters run on x86-64 only
pub(crate) fn avx2_available() -> bool {
    #[cfg(target_arch = "x86_64")]
    return std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("popcnt");
    #[cfg(not(target_arch = "x86_64"))]
    return false;
}

/// For each 4-bit mask, the lane numbers of its set bits in order, then zeros.
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
pub(crate) const PACKED: [[u32; 4]; 16] = {
    let mut table = [[0u32; 4]; 16];
    let mut mask = 0;
    while mask < 16 {
        let (mut k, mut bit) = (0, 0);
        while bit < 4 {
            if mask & (1 << bit) != 0 {
                table[mask][k] = bit as u32;
                k += 1;
            }
            bit += 1;
        }
        mask += 1;
    }
    table
};

#[cfg(test)]
mod tests {
    use super::PACKED;

    #[test]
    fn each_mask_lists_its_set_lanes_in_order() {
        assert_eq!(PACKED[0b0000], [0, 0, 0, 0]);
        assert_eq!(PACKED[0b1010], [1, 3, 0, 0]);
        assert_eq!(PACKED[0b1111], [0, 1, 2, 3]);
        for (mask, lanes) in PACKED.iter().enumerate() {
            let set: Vec<u32> = (0..4).filter(|b| mask >> b & 1 == 1).collect();
            assert_eq!(&lanes[..set.len()], &set[..]);
        }
    }
}
