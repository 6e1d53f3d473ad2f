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

/// Raw cost of one block row: `s` pixels of `left` from offset `lo` against `s` pixels of
/// `right` from offset `ro`. SSE2 (x86-64 baseline) for rows up to 16 wide whose 16-byte loads
/// stay inside the buffers, scalar otherwise; both give the exact integer sum.
#[inline(always)]
pub(crate) fn row_cost<const SQ: bool>(
    left: &[u8],
    right: &[u8],
    lo: usize,
    ro: usize,
    s: usize,
) -> u32 {
    #[cfg(target_arch = "x86_64")]
    if s <= 16 && lo + 16 <= left.len() && ro + 16 <= right.len() {
        // SAFETY: both 16-byte loads were bounds-checked just above.
        return unsafe { row_sse2::<SQ>(left.as_ptr().add(lo), right.as_ptr().add(ro), s) };
    }
    left[lo..lo + s]
        .iter()
        .zip(&right[ro..ro + s])
        .map(|(&a, &b)| pixel_cost::<SQ>(a, b))
        .sum()
}

/// Mask keeping the first `s` of 16 bytes: `MASKS[16 − s .. 32 − s]`.
#[cfg(target_arch = "x86_64")]
static MASKS: [u8; 32] = {
    let mut m = [0u8; 32];
    let mut i = 0;
    while i < 16 {
        m[i] = 0xFF;
        i += 1;
    }
    m
};

/// One row of up to 16 pixels with SSE2: SAD by `psadbw`, SSD by 16-bit differences squared and
/// pair-summed by `pmaddwd`.
///
/// # Safety
/// `a` and `b` must each be valid for a 16-byte read; `s ≤ 16`.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn row_sse2<const SQ: bool>(a: *const u8, b: *const u8, s: usize) -> u32 {
    use std::arch::x86_64::{
        __m128i, _mm_add_epi32, _mm_and_si128, _mm_cvtsi128_si32, _mm_loadu_si128, _mm_madd_epi16,
        _mm_sad_epu8, _mm_setzero_si128, _mm_shuffle_epi32, _mm_sub_epi16, _mm_unpackhi_epi8,
        _mm_unpacklo_epi8,
    };
    debug_assert!(s <= 16);
    // SAFETY: the caller guarantees the 16-byte reads; MASKS[16 − s .. 32 − s] ⊂ MASKS.
    unsafe {
        let mask = _mm_loadu_si128(MASKS.as_ptr().add(16 - s) as *const __m128i);
        let x = _mm_and_si128(_mm_loadu_si128(a as *const __m128i), mask);
        let y = _mm_and_si128(_mm_loadu_si128(b as *const __m128i), mask);
        if SQ {
            // Four i32 lanes of pair sums; fold 2 + 2, then add lanes 0 and 1.
            let z = _mm_setzero_si128();
            let dl = _mm_sub_epi16(_mm_unpacklo_epi8(x, z), _mm_unpacklo_epi8(y, z));
            let dh = _mm_sub_epi16(_mm_unpackhi_epi8(x, z), _mm_unpackhi_epi8(y, z));
            let q = _mm_add_epi32(_mm_madd_epi16(dl, dl), _mm_madd_epi16(dh, dh));
            let q = _mm_add_epi32(q, _mm_shuffle_epi32(q, 0b01_00_11_10));
            (_mm_cvtsi128_si32(q) as u32)
                .wrapping_add(_mm_cvtsi128_si32(_mm_shuffle_epi32(q, 0b01_01_01_01)) as u32)
        } else {
            // The two 64-bit halves hold the sums of bytes 0–7 and 8–15 (each < 2^12): lanes 0, 2.
            let acc = _mm_sad_epu8(x, y);
            (_mm_cvtsi128_si32(acc) as u32)
                .wrapping_add(_mm_cvtsi128_si32(_mm_shuffle_epi32(acc, 0b10_10_10_10)) as u32)
        }
    }
}

/// Two rows of at most 16 pixels of one image, loaded once (masked to the block width) to be
/// compared with many rows of the other image: the one-row-down update of a block cost, row
/// `add` entering and row `sub` leaving, as one SSE2 difference (x86-64); `None` elsewhere.
#[derive(Clone, Copy)]
pub(crate) struct FixedRows {
    #[cfg(target_arch = "x86_64")]
    rows: [std::arch::x86_64::__m128i; 3],
}

impl FixedRows {
    /// The rows of `s` pixels at offsets `add` and `sub` of `img`; `None` when `s > 16`, when a
    /// 16-byte load would leave `img`, or off x86-64.
    #[inline]
    pub fn new(img: &[u8], add: usize, sub: usize, s: usize) -> Option<Self> {
        #[cfg(target_arch = "x86_64")]
        if s <= 16
            && add.checked_add(16).is_some_and(|e| e <= img.len())
            && sub.checked_add(16).is_some_and(|e| e <= img.len())
        {
            use std::arch::x86_64::{__m128i, _mm_and_si128, _mm_loadu_si128};
            // SAFETY: the three 16-byte loads are in bounds (checked above; MASKS[16 − s ..
            // 32 − s] ⊂ MASKS for s ≤ 16).
            return unsafe {
                let mask = _mm_loadu_si128(MASKS.as_ptr().add(16 - s) as *const __m128i);
                let a = _mm_loadu_si128(img.as_ptr().add(add) as *const __m128i);
                let b = _mm_loadu_si128(img.as_ptr().add(sub) as *const __m128i);
                Some(FixedRows {
                    rows: [_mm_and_si128(a, mask), _mm_and_si128(b, mask), mask],
                })
            };
        }
        let _ = (img, add, sub, s);
        None
    }

    /// `row_cost(add row, other[m_add..]) − row_cost(sub row, other[m_sub..])` (wrapping u32,
    /// exact), or `None` when a 16-byte load would leave `other`.
    #[inline(always)]
    pub fn delta<const SQ: bool>(&self, other: &[u8], m_add: usize, m_sub: usize) -> Option<u32> {
        #[cfg(target_arch = "x86_64")]
        if m_add.max(m_sub) + 16 <= other.len() {
            use std::arch::x86_64::{
                __m128i, _mm_add_epi32, _mm_and_si128, _mm_cvtsi128_si32, _mm_loadu_si128,
                _mm_madd_epi16, _mm_sad_epu8, _mm_setzero_si128, _mm_shuffle_epi32, _mm_sub_epi16,
                _mm_sub_epi32, _mm_sub_epi64, _mm_unpackhi_epi8, _mm_unpacklo_epi8,
            };
            let [fa, fs, mask] = self.rows;
            // SAFETY: both 16-byte loads were bounds-checked just above.
            return Some(unsafe {
                let ma = _mm_and_si128(
                    _mm_loadu_si128(other.as_ptr().add(m_add) as *const __m128i),
                    mask,
                );
                let ms = _mm_and_si128(
                    _mm_loadu_si128(other.as_ptr().add(m_sub) as *const __m128i),
                    mask,
                );
                if SQ {
                    let z = _mm_setzero_si128();
                    let ssd = |x: __m128i, y: __m128i| {
                        let dl = _mm_sub_epi16(_mm_unpacklo_epi8(x, z), _mm_unpacklo_epi8(y, z));
                        let dh = _mm_sub_epi16(_mm_unpackhi_epi8(x, z), _mm_unpackhi_epi8(y, z));
                        _mm_add_epi32(_mm_madd_epi16(dl, dl), _mm_madd_epi16(dh, dh))
                    };
                    // Four i32 lanes of differences (wrapping); fold 2 + 2, then 1 + 1.
                    let q = _mm_sub_epi32(ssd(fa, ma), ssd(fs, ms));
                    let q = _mm_add_epi32(q, _mm_shuffle_epi32(q, 0b01_00_11_10));
                    let q = _mm_add_epi32(q, _mm_shuffle_epi32(q, 0b00_00_00_01));
                    _mm_cvtsi128_si32(q) as u32
                } else {
                    // Two 64-bit lanes of differences; add lane 1 to lane 0 (low 32 bits).
                    let t = _mm_sub_epi64(_mm_sad_epu8(fa, ma), _mm_sad_epu8(fs, ms));
                    let t = _mm_add_epi32(t, _mm_shuffle_epi32(t, 0b10_10_10_10));
                    _mm_cvtsi128_si32(t) as u32
                }
            });
        }
        let _ = (other, m_add, m_sub);
        None
    }
}

/// A left block centred at `l` and a right block centred at `r` (column, row), both of radius
/// `radius`, in two images `width` wide, row-major. Callers guarantee both blocks lie inside the
/// images (and, for [`Blocks::cost_down`], the row above them too).
#[derive(Clone, Copy)]
pub(crate) struct Blocks<'a> {
    pub left: &'a [u8],
    pub right: &'a [u8],
    pub width: usize,
    pub l: (usize, usize),
    pub r: (usize, usize),
    pub radius: usize,
}

impl Blocks<'_> {
    /// Offsets of the blocks' first column on image row `row_l` of the left image and `row_r` of
    /// the right one.
    #[inline(always)]
    fn row_start(&self, row_l: usize, row_r: usize) -> (usize, usize) {
        let rad = self.radius;
        (
            row_l * self.width + (self.l.0 - rad),
            row_r * self.width + (self.r.0 - rad),
        )
    }

    /// Raw cost of the two blocks.
    #[inline]
    pub fn cost<const SQ: bool>(&self) -> u32 {
        let (r, s) = (self.radius, 2 * self.radius + 1);
        let (mut lo, mut ro) = self.row_start(self.l.1 - r, self.r.1 - r);
        let mut sum = 0u32;
        for _ in 0..s {
            sum += row_cost::<SQ>(self.left, self.right, lo, ro, s);
            lo += self.width;
            ro += self.width;
        }
        sum
    }

    /// Exact cost of the blocks from the exact cost `prev` of the blocks one row higher (centres
    /// one row up): the bottom row enters, the row above the block leaves. Integer arithmetic,
    /// so the result equals [`Blocks::cost`].
    #[inline(always)]
    pub fn cost_down<const SQ: bool>(&self, prev: u32) -> u32 {
        let (r, s) = (self.radius, 2 * self.radius + 1);
        let (al, ar) = self.row_start(self.l.1 + r, self.r.1 + r);
        let (sl, sr) = self.row_start(self.l.1 - r - 1, self.r.1 - r - 1);
        let add = row_cost::<SQ>(self.left, self.right, al, ar, s);
        let sub = row_cost::<SQ>(self.left, self.right, sl, sr, s);
        prev + add - sub
    }
}

/// Two `n`-pixel test images of uniform random bytes (one linear congruential stream from
/// `seed`, left image first).
#[cfg(test)]
pub(crate) fn random_pair(seed: u32, n: usize) -> (Vec<u8>, Vec<u8>) {
    let mut state = seed;
    let mut next = move || {
        state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        (state >> 24) as u8
    };
    let left: Vec<u8> = (0..n).map(|_| next()).collect();
    let right: Vec<u8> = (0..n).map(|_| next()).collect();
    (left, right)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The SIMD SAD / SSD rows equal the scalar definition for every block size (3 to 19, SIMD
    /// up to 16 wide), also at the last row and column (scalar fallback there), and the
    /// one-row-down update equals the direct cost.
    #[test]
    fn block_cost_matches_the_definition() {
        let (w, h) = (40, 40);
        let (left, right) = random_pair(7, w * h);
        for r in 1..=9 {
            for (xl, yl, xr, yr) in [
                (20, 20, 17, 21),
                (w - 1 - r, h - 1 - r, w - 1 - r, h - 1 - r),
                (r + 1, r + 1, r, r + 1),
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
                let blocks = |l: (usize, usize), r_c: (usize, usize)| Blocks {
                    left: &left,
                    right: &right,
                    width: w,
                    l,
                    r: r_c,
                    radius: r,
                };
                let here = blocks((xl, yl), (xr, yr));
                let above = blocks((xl, yl - 1), (xr, yr - 1));
                assert_eq!(here.cost::<false>(), sad, "SAD r={r}");
                assert_eq!(here.cost::<true>(), ssd, "SSD r={r}");
                let down = here.cost_down::<false>(above.cost::<false>());
                assert_eq!(down, sad, "SAD down r={r}");
                let down = here.cost_down::<true>(above.cost::<true>());
                assert_eq!(down, ssd, "SSD down r={r}");
            }
        }
    }
}
