//! Portable, seeded random-number streams: one independent ChaCha8 stream per noise source.
//!
//! A stream is identified by the scenario `seed`, a source `name` (e.g. `"encoder.left"`,
//! `"pixel"`) and an optional `index` (e.g. the frame number). The 256-bit ChaCha key is
//! `seed ‖ index ‖ FNV-1a(name) ‖ 0` (little-endian u64 words) and the ChaCha stream id is
//! FNV-1a(name) as well, so streams of different names never overlap and adding or changing one
//! noise source (say pixel noise) never changes the draws of another (say the encoders).
//! FNV-1a 64 is used instead of `std`'s hasher because its value is fixed across Rust releases
//! and platforms.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;

/// 64-bit FNV-1a hash of `bytes` (portable and stable, unlike `std::hash`).
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(FNV_OFFSET, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(FNV_PRIME)
    })
}

/// The random stream of noise source `name` for scenario seed `seed`.
pub fn stream(seed: u64, name: &str) -> ChaCha8Rng {
    build(seed, name, 0, 0)
}

/// The `index`-th random stream of noise source `name` (e.g. one stream per camera frame, so a
/// frame's noise does not depend on how many draws earlier frames made).
pub fn indexed_stream(seed: u64, name: &str, index: u64) -> ChaCha8Rng {
    build(seed, name, index, 1)
}

/// Per-frame stream of noise source `name`: the same as [`indexed_stream`] with `index` = frame.
pub fn frame_stream(seed: u64, name: &str, index: u64) -> ChaCha8Rng {
    indexed_stream(seed, name, index)
}

fn build(seed: u64, name: &str, index: u64, indexed: u64) -> ChaCha8Rng {
    let h = fnv1a64(name.as_bytes());
    let mut key = [0u8; 32];
    key[0..8].copy_from_slice(&seed.to_le_bytes());
    key[8..16].copy_from_slice(&index.to_le_bytes());
    key[16..24].copy_from_slice(&h.to_le_bytes());
    key[24..32].copy_from_slice(&indexed.to_le_bytes());
    let mut rng = ChaCha8Rng::from_seed(key);
    rng.set_stream(h);
    rng
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    #[test]
    fn fnv_reference_values() {
        // Published FNV-1a 64 test vectors.
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn streams_are_reproducible_and_independent() {
        let a: Vec<u64> = (0..4)
            .map(|_| 0)
            .scan(stream(7, "enc"), |r, _: u64| Some(r.next_u64()))
            .collect();
        let b: Vec<u64> = (0..4)
            .map(|_| 0)
            .scan(stream(7, "enc"), |r, _: u64| Some(r.next_u64()))
            .collect();
        assert_eq!(a, b);
        let c = stream(7, "pixel").next_u64();
        let d = stream(8, "enc").next_u64();
        let e = indexed_stream(7, "enc", 0).next_u64();
        let f = indexed_stream(7, "enc", 1).next_u64();
        assert!(c != a[0] && d != a[0] && e != a[0] && e != f);
        assert_eq!(
            frame_stream(7, "enc", 3).next_u64(),
            indexed_stream(7, "enc", 3).next_u64()
        );
    }
}
