//! AVX2 kernel for [`super::nearest_neighbours`] (no vector popcount needed).
//!
//! Trains are transposed into blocks of 8 (block `b`, 32-bit word `k`, lane `l` = word `k` of
//! train `8b + l`), so one 256-bit register holds word `k` of 8 trains as 32-bit lanes. Per query
//! the XOR with the broadcast query word is popcounted per byte with the nibble lookup
//! (`vpshufb`), the byte counts of the 8 words are accumulated (≤ 64 per byte), and
//! `vpmaddubsw` + `vpmaddwd` sum the 4 bytes of each lane into the 8 distances. Per lane the
//! query keeps best / best block / second best (strict `<`, so ties keep the smaller block), and
//! per train the column minimum is updated with strict `<` in query order; the lanes are merged
//! at the end exactly like the AVX-512 kernel, which makes the result identical to the scalar one.

use super::{NearestNeighbours, TILE};
use crate::Descriptor;
use std::arch::x86_64::*;

/// Added to the distances of the padding lanes of the last block (real distances are ≤ 256).
const PAD: i32 = 1 << 20;
/// "No distance yet" (compares are signed 32-bit).
const NONE: i32 = i32::MAX;

/// # Safety
/// The CPU must support AVX2; `train` must be non-empty.
#[target_feature(enable = "avx2")]
pub(super) unsafe fn nn(query: &[Descriptor], train: &[Descriptor]) -> NearestNeighbours {
    let nb = train.len().div_ceil(8);
    // Block b: 16 vectors of 8 lanes; vector k < 8 holds the low nibbles of word k, vector 8 + k
    // the high nibbles (shifted down), so `q ^ t` needs no masking before the lookup.
    let mut tt = vec![0u32; nb * 128];
    for (j, t) in train.iter().enumerate() {
        let (b, l) = (j / 8, j % 8);
        for k in 0..8 {
            let (lo, hi) = nibbles((t[k / 2] >> (32 * (k % 2))) as u32);
            tt[b * 128 + k * 8 + l] = lo;
            tt[b * 128 + (8 + k) * 8 + l] = hi;
        }
    }
    let mut pad = vec![0i32; nb * 8];
    pad[train.len()..].fill(PAD);
    let mut col_d = vec![NONE; nb * 8];
    let mut col_i = vec![0i32; nb * 8];
    // Row state per query: best, best block, second best (8 lanes each).
    let mut rs = vec![NONE; query.len() * 24];
    for r in rs.chunks_exact_mut(24) {
        r[8..16].fill(0);
    }
    let lut = _mm256_setr_epi8(
        0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4, 0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3,
        3, 4,
    );
    let ones8 = _mm256_set1_epi8(1);
    let ones16 = _mm256_set1_epi16(1);
    let one = _mm256_set1_epi32(1);
    let tile_blocks = TILE / 8;
    for b0 in (0..nb).step_by(tile_blocks) {
        let b1e = (b0 + tile_blocks).min(nb);
        for (i, q) in query.iter().enumerate() {
            let st = rs.as_mut_ptr().add(i * 24) as *mut __m256i;
            let mut best = _mm256_loadu_si256(st);
            let mut bidx = _mm256_loadu_si256(st.add(1));
            let mut second = _mm256_loadu_si256(st.add(2));
            let qw: [__m256i; 16] = std::array::from_fn(|k| {
                let (lo, hi) = nibbles((q[k % 8 / 2] >> (32 * (k % 2))) as u32);
                _mm256_set1_epi32(if k < 8 { lo } else { hi } as i32)
            });
            let qi = _mm256_set1_epi32(i as i32);
            let mut bcur = _mm256_set1_epi32(b0 as i32);
            for b in b0..b1e {
                let t = tt.as_ptr().add(b * 128) as *const __m256i;
                let mut acc = _mm256_setzero_si256();
                for k in 0..8 {
                    let lo = _mm256_xor_si256(qw[k], _mm256_loadu_si256(t.add(k)));
                    let hi = _mm256_xor_si256(qw[8 + k], _mm256_loadu_si256(t.add(8 + k)));
                    acc = _mm256_add_epi8(
                        acc,
                        _mm256_add_epi8(_mm256_shuffle_epi8(lut, lo), _mm256_shuffle_epi8(lut, hi)),
                    );
                }
                let mut d = _mm256_madd_epi16(_mm256_maddubs_epi16(acc, ones8), ones16);
                d = _mm256_add_epi32(
                    d,
                    _mm256_loadu_si256(pad.as_ptr().add(b * 8) as *const __m256i),
                );
                let cdp = col_d.as_mut_ptr().add(b * 8) as *mut __m256i;
                let cip = col_i.as_mut_ptr().add(b * 8) as *mut __m256i;
                let cd = _mm256_loadu_si256(cdp);
                let mc = _mm256_cmpgt_epi32(cd, d);
                _mm256_storeu_si256(cdp, _mm256_min_epi32(cd, d));
                _mm256_storeu_si256(cip, _mm256_blendv_epi8(_mm256_loadu_si256(cip), qi, mc));
                let mr = _mm256_cmpgt_epi32(best, d);
                second = _mm256_min_epi32(second, _mm256_max_epi32(best, d));
                best = _mm256_min_epi32(best, d);
                bidx = _mm256_blendv_epi8(bidx, bcur, mr);
                bcur = _mm256_add_epi32(bcur, one);
            }
            _mm256_storeu_si256(st, best);
            _mm256_storeu_si256(st.add(1), bidx);
            _mm256_storeu_si256(st.add(2), second);
        }
    }
    let rows = rs
        .chunks_exact(24)
        .map(|r| {
            let j_of = |l: usize| r[8 + l] as usize * 8 + l;
            let mut bl = 0;
            for l in 1..8 {
                if r[l] < r[bl] || (r[l] == r[bl] && j_of(l) < j_of(bl)) {
                    bl = l;
                }
            }
            let mut d2 = r[16 + bl];
            for l in (0..8).filter(|&l| l != bl) {
                d2 = d2.min(r[l]);
            }
            let d2 = if d2 > 256 { u32::MAX } else { d2 as u32 };
            (r[bl] as u32, j_of(bl), d2)
        })
        .collect();
    let cols = (0..train.len())
        .map(|j| {
            let d = if col_d[j] > 256 {
                u32::MAX
            } else {
                col_d[j] as u32
            };
            (d, col_i[j] as usize)
        })
        .collect();
    NearestNeighbours { rows, cols }
}

/// (low nibbles, high nibbles shifted down) of every byte of `w`.
fn nibbles(w: u32) -> (u32, u32) {
    (w & 0x0f0f_0f0f, (w >> 4) & 0x0f0f_0f0f)
}
