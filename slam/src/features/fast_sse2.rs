//! FAST-9 kernels in SSE2 (x86_64 baseline, no runtime detection needed), 16 pixels at a time
//! like OpenCV's SIMD path: saturated `I ± t`, signed compares after
//! flipping the sign bit, pre-test "two adjacent compass pixels (0, 4, 8, 12) of one class"
//! (every 9-arc contains two adjacent compass pixels), then run-length counters over the 25
//! wrapped circle pixels. Exact: identical results to the scalar scan.

use super::FAST_BORDER;
use std::arch::x86_64::*;

/// SIMD `cornerScore<16>`: 8 arc starts per vector; lane j of `load(d + k + i)` is
/// `d[k + j + i]`, so two passes (k = 0, 8) cover all 16 nine-pixel arcs.
///
/// # Safety
/// `p + off[k]` must be a valid index of `data` for all `k`.
#[inline]
pub(super) unsafe fn corner_score(data: &[u8], p: usize, off: &[isize; 25], threshold: i32) -> i32 {
    let base = data.as_ptr().add(p);
    let v = *base as i16;
    let mut d = [0i16; 32];
    for k in 0..25 {
        d[k] = v - *base.offset(off[k]) as i16;
    }
    let dp = d.as_ptr();
    let ld = |i: usize| _mm_loadu_si128(dp.add(i) as *const __m128i);
    let mut q0 = _mm_set1_epi16(threshold as i16);
    let mut q1 = _mm_set1_epi16(-(threshold as i16));
    for k in [0usize, 8] {
        let mut a = _mm_min_epi16(ld(k + 1), ld(k + 2));
        let mut b = _mm_max_epi16(ld(k + 1), ld(k + 2));
        for i in 3..=8 {
            a = _mm_min_epi16(a, ld(k + i));
            b = _mm_max_epi16(b, ld(k + i));
        }
        for i in [0usize, 9] {
            q0 = _mm_max_epi16(q0, _mm_min_epi16(a, ld(k + i)));
            q1 = _mm_min_epi16(q1, _mm_max_epi16(b, ld(k + i)));
        }
    }
    // max over darker arcs of min d, and over brighter arcs of min(−d) = −max d.
    let mut q = _mm_max_epi16(q0, _mm_sub_epi16(_mm_setzero_si128(), q1));
    q = _mm_max_epi16(q, _mm_srli_si128(q, 8));
    q = _mm_max_epi16(q, _mm_srli_si128(q, 4));
    q = _mm_max_epi16(q, _mm_srli_si128(q, 2));
    (_mm_cvtsi128_si32(q) as i16) as i32 - 1
}

/// Returns the first column left for the scalar scan.
///
/// # Safety
/// Same as `detect_row`; 16-byte loads stay inside rows y − 3 … y + 3 because
/// `x + 16 + 3 <= w`.
#[allow(clippy::too_many_arguments)]
pub(super) unsafe fn detect_row(
    data: &[u8],
    w: usize,
    y: usize,
    off: &[isize; 25],
    threshold: u8,
    nms: bool,
    row_scores: &mut [u8],
    cur: &mut Vec<usize>,
) -> usize {
    let t = threshold as i32;
    let delta = _mm_set1_epi8(-128);
    let tv = _mm_set1_epi8(threshold as i8);
    let k8 = _mm_set1_epi8(8);
    let mut x = FAST_BORDER;
    while x + 16 + FAST_BORDER <= w {
        let p = data.as_ptr().add(y * w + x);
        let ld = |o: isize| _mm_xor_si128(_mm_loadu_si128(p.offset(o) as *const __m128i), delta);
        let v = _mm_loadu_si128(p as *const __m128i);
        let v0 = _mm_xor_si128(_mm_adds_epu8(v, tv), delta); // bright bound
        let v1 = _mm_xor_si128(_mm_subs_epu8(v, tv), delta); // dark bound
        let (x0, x1, x2, x3) = (ld(off[0]), ld(off[4]), ld(off[8]), ld(off[12]));
        let b = |a: __m128i| _mm_cmpgt_epi8(a, v0);
        let d = |a: __m128i| _mm_cmplt_epi8(a, v1);
        let m0 = _mm_or_si128(
            _mm_or_si128(_mm_and_si128(b(x0), b(x1)), _mm_and_si128(b(x1), b(x2))),
            _mm_or_si128(_mm_and_si128(b(x2), b(x3)), _mm_and_si128(b(x3), b(x0))),
        );
        let m1 = _mm_or_si128(
            _mm_or_si128(_mm_and_si128(d(x0), d(x1)), _mm_and_si128(d(x1), d(x2))),
            _mm_or_si128(_mm_and_si128(d(x2), d(x3)), _mm_and_si128(d(x3), d(x0))),
        );
        if _mm_movemask_epi8(_mm_or_si128(m0, m1)) == 0 {
            x += 16;
            continue;
        }
        let zero = _mm_setzero_si128();
        let (mut c0, mut c1, mut max0, mut max1) = (zero, zero, zero, zero);
        for &o in off.iter() {
            let xv = ld(o);
            let mb = _mm_cmpgt_epi8(xv, v0);
            let md = _mm_cmplt_epi8(xv, v1);
            c0 = _mm_and_si128(_mm_sub_epi8(c0, mb), mb);
            c1 = _mm_and_si128(_mm_sub_epi8(c1, md), md);
            max0 = _mm_max_epu8(max0, c0);
            max1 = _mm_max_epu8(max1, c1);
        }
        let mut m = _mm_movemask_epi8(_mm_cmpgt_epi8(_mm_max_epu8(max0, max1), k8));
        while m != 0 {
            let k = m.trailing_zeros() as usize;
            m &= m - 1;
            cur.push(x + k);
            if nms {
                *row_scores.get_unchecked_mut(x + k) =
                    corner_score(data, y * w + x + k, off, t) as u8;
            }
        }
        x += 16;
    }
    x
}
