//! Helpers shared by the integration tests: synthetic binary (ORB-like, 256-bit) descriptors.
#![allow(dead_code)]

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use slam::Descriptor;

/// A uniformly random 256-bit descriptor.
pub fn random_desc(rng: &mut ChaCha8Rng) -> Descriptor {
    [rng.random(), rng.random(), rng.random(), rng.random()]
}

/// `d` with `n` distinct random bits flipped (Hamming distance exactly `n`, `n ≤ 256`).
pub fn flip(d: &Descriptor, n: usize, rng: &mut ChaCha8Rng) -> Descriptor {
    let mut out = *d;
    let mut flipped = Vec::new();
    while flipped.len() < n {
        let b: usize = rng.random_range(0..256);
        if !flipped.contains(&b) {
            flipped.push(b);
            out[b / 64] ^= 1 << (b % 64);
        }
    }
    out
}
