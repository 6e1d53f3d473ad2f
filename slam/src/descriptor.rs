//! Binary descriptors (256-bit BRIEF, thesis §4.1.3) and their Hamming distance.

/// A 256-bit binary descriptor: bit i of the test sequence is bit (i % 64) of word i / 64.
pub type Descriptor = [u64; 4];

/// Hamming distance between two descriptors (number of differing bits, 0–256).
#[inline]
pub fn hamming(a: &Descriptor, b: &Descriptor) -> u32 {
    (a[0] ^ b[0]).count_ones()
        + (a[1] ^ b[1]).count_ones()
        + (a[2] ^ b[2]).count_ones()
        + (a[3] ^ b[3]).count_ones()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hamming_counts_differing_bits() {
        let a = [0u64, u64::MAX, 0b1011, 1 << 63];
        let b = [0u64, 0, 0b0001, 0];
        assert_eq!(hamming(&a, &b), 64 + 2 + 1);
        assert_eq!(hamming(&a, &a), 0);
    }
}
