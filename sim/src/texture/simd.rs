//! AVX2 kernel of the batched raster sampler ([`super::MipTexture::sample_batch`]): eight
//! samples of one mip level at a time, texel addresses and 8-bit fractions, two 32-bit gathers
//! (the texel pairs of the two rows), and the fixed-point bilinear blend.
//!
//! Every lane computes exactly the value of the portable `Level::sample`: the same IEEE f32
//! operations in the same order, Rust's saturating `f32 as i32` reproduced (NaN → 0, ≥ 2³¹ →
//! `i32::MAX`, the hardware already gives `i32::MIN` below), `f32::clamp` as `max(lo, x)` then
//! `min(hi, x)` with the operand order that keeps NaN and signed zeros as Rust does, and the
//! integer blend in 32-bit lanes (sums < 2²⁴, so the conversion to f32 is exact).

use super::raster::{Level, Wrap};
use std::arch::x86_64::*;

/// `x as i32` with Rust's saturating semantics.
#[inline]
#[target_feature(enable = "avx2")]
fn to_i32_sat(x: __m256) -> __m256i {
    let r = _mm256_cvttps_epi32(x);
    let big = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_GE_OQ>(
        x,
        _mm256_set1_ps(2_147_483_648.0),
    ));
    let r = _mm256_blendv_epi8(r, _mm256_set1_epi32(i32::MAX), big);
    let num = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_ORD_Q>(x, x));
    _mm256_and_si256(r, num)
}

/// `floor_f32` of `raster` (the 1.5·2²³ rounding trick and its correction).
#[inline]
#[target_feature(enable = "avx2")]
fn floor8(q: __m256) -> __m256 {
    let magic = _mm256_set1_ps(12_582_912.0);
    let r = _mm256_sub_ps(_mm256_add_ps(q, magic), magic);
    let up = _mm256_cmp_ps::<_CMP_GT_OQ>(r, q);
    _mm256_sub_ps(r, _mm256_and_ps(up, _mm256_set1_ps(1.0)))
}

/// `axis_repeat`: (first texel of the pair, fraction) of texel coordinate `x`.
#[inline]
#[target_feature(enable = "avx2")]
fn axis_repeat8(x: __m256, n: i32, nf: f32, inv_nf: f32) -> (__m256i, __m256i) {
    let fl = floor8(_mm256_mul_ps(x, _mm256_set1_ps(inv_nf)));
    let xw = _mm256_sub_ps(x, _mm256_mul_ps(_mm256_set1_ps(nf), fl));
    let fixed = _mm256_add_epi32(
        to_i32_sat(_mm256_mul_ps(xw, _mm256_set1_ps(256.0))),
        _mm256_set1_epi32(128),
    );
    (
        _mm256_min_epu32(_mm256_srai_epi32::<8>(fixed), _mm256_set1_epi32(n)),
        _mm256_and_si256(fixed, _mm256_set1_epi32(255)),
    )
}

/// `axis_clamp`: (first texel of the pair, fraction) of texel coordinate `x`.
#[inline]
#[target_feature(enable = "avx2")]
fn axis_clamp8(x: __m256, nf: f32) -> (__m256i, __m256i) {
    let c = _mm256_sub_ps(x, _mm256_set1_ps(0.5));
    // `f32::clamp`: x < lo → lo, then x > hi → hi (NaN and signed zeros kept).
    let c = _mm256_max_ps(_mm256_set1_ps(0.0), c);
    let c = _mm256_min_ps(_mm256_set1_ps(nf - 1.0), c);
    let fixed = _mm256_add_epi32(
        to_i32_sat(_mm256_mul_ps(c, _mm256_set1_ps(256.0))),
        _mm256_set1_epi32(256),
    );
    (
        _mm256_srai_epi32::<8>(fixed),
        _mm256_and_si256(fixed, _mm256_set1_epi32(255)),
    )
}

/// Samples lanes `0..8·⌊n/8⌋` of `(u, v)` on level `lv` into `out`; returns that lane count.
#[target_feature(enable = "avx2")]
pub(super) fn sample_level(lv: &Level, u: &[f32], v: &[f32], out: &mut [f32]) -> usize {
    let n8 = out.len().min(u.len()).min(v.len()) / 8 * 8;
    let (inv_tu, inv_tv) = (_mm256_set1_ps(lv.inv_tu), _mm256_set1_ps(lv.inv_tv));
    let stride = _mm256_set1_epi32(lv.stride as i32);
    let (lo8, w256) = (_mm256_set1_epi32(255), _mm256_set1_epi32(256));
    let base = lv.padded.as_ptr().cast::<i32>();
    for k in (0..n8).step_by(8) {
        // SAFETY: k + 8 ≤ n8 ≤ the lengths of u and v.
        let (uu, vv) = unsafe {
            (
                _mm256_loadu_ps(u.as_ptr().add(k)),
                _mm256_loadu_ps(v.as_ptr().add(k)),
            )
        };
        let (x, y) = (_mm256_mul_ps(uu, inv_tu), _mm256_mul_ps(vv, inv_tv));
        let ((x0, ax), (y0, ay)) = match lv.tex.wrap {
            Wrap::Repeat => (
                axis_repeat8(x, lv.w, lv.wf, lv.inv_wf),
                axis_repeat8(y, lv.h, lv.hf, lv.inv_hf),
            ),
            Wrap::Clamp => (axis_clamp8(x, lv.wf), axis_clamp8(y, lv.hf)),
        };
        let i0 = _mm256_add_epi32(_mm256_mullo_epi32(y0, stride), x0);
        // SAFETY: x0 ≤ w and y0 ≤ h, so the four bytes read at i0 and at i0 + stride end at
        // most at (h + 2)·stride, inside the (h + 3)·stride padded texels.
        let (top, bot) = unsafe {
            (
                _mm256_i32gather_epi32::<1>(base, i0),
                _mm256_i32gather_epi32::<1>(base, _mm256_add_epi32(i0, stride)),
            )
        };
        let blend = |g: __m256i| {
            let (t0, t1) = (
                _mm256_and_si256(g, lo8),
                _mm256_and_si256(_mm256_srli_epi32::<8>(g), lo8),
            );
            _mm256_add_epi32(
                _mm256_mullo_epi32(t0, _mm256_sub_epi32(w256, ax)),
                _mm256_mullo_epi32(t1, ax),
            )
        };
        let (top, bot) = (blend(top), blend(bot));
        let sum = _mm256_add_epi32(
            _mm256_mullo_epi32(top, _mm256_sub_epi32(w256, ay)),
            _mm256_mullo_epi32(bot, ay),
        );
        let val = _mm256_mul_ps(_mm256_cvtepi32_ps(sum), _mm256_set1_ps(1.0 / 65536.0));
        // SAFETY: k + 8 ≤ n8 ≤ out.len().
        unsafe { _mm256_storeu_ps(out.as_mut_ptr().add(k), val) };
    }
    n8
}
