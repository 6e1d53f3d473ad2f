//! Block-matching cost functions, thesis Eq 4.117–4.119, for S×S blocks (S odd, radius r = S/2):
//! - SAD = Σ |p_l − p_r|                      (Eq 4.117)
//! - MAD = (1/S²) Σ |p_l − p_r|               (Eq 4.118)
//! - MSE = (1/S²) Σ (p_l − p_r)²              (Eq 4.119)
//!
//! The matchers work on the *raw* integer sums (Σ|·| for SAD and MAD, Σ(·)² for MSE): dividing by
//! the constant S² changes neither the arg-min, nor the uniqueness ratio, nor the sub-pixel
//! parabola vertex, so MAD selects exactly the same disparities as SAD; the normalized value of
//! the chosen match is reported by [`Cost::normalize`]. Raw sums fit in u32 for S ≤ 255.

/// Which cost function to minimise.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cost {
    /// Sum of absolute differences (Eq 4.117).
    Sad,
    /// Mean absolute difference (Eq 4.118).
    Mad,
    /// Mean squared error (Eq 4.119).
    Mse,
}

impl Cost {
    /// True when the per-pixel term is squared (MSE).
    #[inline]
    pub fn squared(self) -> bool {
        matches!(self, Cost::Mse)
    }

    /// The cost as defined in the thesis from a raw integer sum over an S×S block.
    pub fn normalize(self, raw: u32, block: usize) -> f32 {
        match self {
            Cost::Sad => raw as f32,
            Cost::Mad | Cost::Mse => raw as f32 / (block * block) as f32,
        }
    }
}

/// Per-pixel term: |a − b| or (a − b)².
#[inline(always)]
pub(crate) fn pixel_cost<const SQ: bool>(a: u8, b: u8) -> u32 {
    let d = a.abs_diff(b) as u32;
    if SQ {
        d * d
    } else {
        d
    }
}

/// Raw cost between the left block centred at (xl, yl) and the right block centred at (xr, yr),
/// both images `width` wide, block radius `r`. Stops early ("partial distortion elimination")
/// once the partial sum reaches `limit`, returning that partial sum, a lower bound ≥ `limit`.
/// Callers guarantee both blocks lie inside the images.
#[allow(clippy::too_many_arguments)]
#[inline]
pub(crate) fn block_cost<const SQ: bool>(
    left: &[u8],
    right: &[u8],
    width: usize,
    (xl, yl): (usize, usize),
    (xr, yr): (usize, usize),
    r: usize,
    limit: u32,
) -> u32 {
    let s = 2 * r + 1;
    #[cfg(target_arch = "x86_64")]
    if !SQ && s <= 16 {
        return sad_sse2(left, right, width, (xl, yl), (xr, yr), r, limit);
    }
    let mut sum = 0u32;
    for i in 0..s {
        let lo = (yl + i - r) * width + xl - r;
        let ro = (yr + i - r) * width + xr - r;
        let (lrow, rrow) = (&left[lo..lo + s], &right[ro..ro + s]);
        sum += lrow
            .iter()
            .zip(rrow)
            .map(|(&a, &b)| pixel_cost::<SQ>(a, b))
            .sum::<u32>();
        if sum >= limit {
            return sum;
        }
    }
    sum
}

/// SAD of blocks up to 16 wide with SSE2 (baseline on x86-64): per row, one 16-byte load per
/// image masked to the block width and one `psadbw`. Same result and early-exit semantics as the
/// scalar loop; rows whose 16-byte load would leave a buffer fall back to the scalar sum.
#[cfg(target_arch = "x86_64")]
#[inline]
fn sad_sse2(
    left: &[u8],
    right: &[u8],
    width: usize,
    (xl, yl): (usize, usize),
    (xr, yr): (usize, usize),
    r: usize,
    limit: u32,
) -> u32 {
    use std::arch::x86_64::{
        __m128i, _mm_add_epi64, _mm_and_si128, _mm_cvtsi128_si32, _mm_loadu_si128, _mm_sad_epu8,
        _mm_setzero_si128, _mm_srli_si128,
    };
    static MASKS: [u8; 32] = {
        let mut m = [0u8; 32];
        let mut i = 0;
        while i < 16 {
            m[i] = 0xFF;
            i += 1;
        }
        m
    };
    let s = 2 * r + 1;
    debug_assert!(s <= 16);
    // SAFETY: SSE2 is part of the x86-64 baseline; every 16-byte load below is bounds-checked
    // against the slice it reads (`mask` reads MASKS[16 − s .. 32 − s] ⊂ MASKS).
    unsafe {
        let mask = _mm_loadu_si128(MASKS.as_ptr().add(16 - s) as *const __m128i);
        let mut sum = 0u32;
        let mut acc = _mm_setzero_si128();
        for i in 0..s {
            let lo = (yl + i - r) * width + xl - r;
            let ro = (yr + i - r) * width + xr - r;
            if lo + 16 <= left.len() && ro + 16 <= right.len() {
                let a = _mm_and_si128(
                    _mm_loadu_si128(left.as_ptr().add(lo) as *const __m128i),
                    mask,
                );
                let b = _mm_and_si128(
                    _mm_loadu_si128(right.as_ptr().add(ro) as *const __m128i),
                    mask,
                );
                acc = _mm_add_epi64(acc, _mm_sad_epu8(a, b));
                // Early-exit test every third row (and at the end): the horizontal reduction
                // costs about as much as a row.
                if i % 3 != 2 && i + 1 != s {
                    continue;
                }
                let hi = _mm_srli_si128(acc, 8);
                sum += (_mm_cvtsi128_si32(acc) + _mm_cvtsi128_si32(hi)) as u32;
                acc = _mm_setzero_si128();
            } else {
                let hi = _mm_srli_si128(acc, 8);
                sum += (_mm_cvtsi128_si32(acc) + _mm_cvtsi128_si32(hi)) as u32;
                acc = _mm_setzero_si128();
                sum += left[lo..lo + s]
                    .iter()
                    .zip(&right[ro..ro + s])
                    .map(|(&a, &b)| a.abs_diff(b) as u32)
                    .sum::<u32>();
            }
            if sum >= limit {
                return sum;
            }
        }
        sum
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The SIMD SAD equals the scalar definition for every block size it handles.
    #[test]
    fn block_cost_matches_the_definition() {
        let mut state = 7u32;
        let mut next = move || {
            state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (state >> 24) as u8
        };
        let (w, h) = (40, 40);
        let left: Vec<u8> = (0..w * h).map(|_| next()).collect();
        let right: Vec<u8> = (0..w * h).map(|_| next()).collect();
        for r in 1..=9 {
            // Includes blocks touching the last row and column (scalar fallback there).
            for (xl, yl, xr, yr) in [
                (20, 20, 17, 21),
                (w - 1 - r, h - 1 - r, w - 1 - r, h - 1 - r),
                (r, r, r, r),
            ] {
                let mut sad = 0u32;
                let mut ssd = 0u32;
                for i in 0..2 * r + 1 {
                    for j in 0..2 * r + 1 {
                        let a = left[(yl + i - r) * w + xl + j - r];
                        let b = right[(yr + i - r) * w + xr + j - r];
                        sad += a.abs_diff(b) as u32;
                        ssd += (a.abs_diff(b) as u32).pow(2);
                    }
                }
                let got = block_cost::<false>(&left, &right, w, (xl, yl), (xr, yr), r, u32::MAX);
                assert_eq!(got, sad, "SAD r={r}");
                let got = block_cost::<true>(&left, &right, w, (xl, yl), (xr, yr), r, u32::MAX);
                assert_eq!(got, ssd, "SSD r={r}");
                // Early exit returns a lower bound ≥ limit, never more than the full sum.
                let part = block_cost::<false>(&left, &right, w, (xl, yl), (xr, yr), r, sad / 2);
                assert!(part >= sad / 2 && part <= sad);
            }
        }
    }
}
