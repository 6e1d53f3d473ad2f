//! AVX2 kernels of the pixel pass (pass 6 of [`super::row`]), eight pixels at a time: the
//! counter-based Gaussian noise of a row ([`super::noise`]), the 2×2 box filter, and vignetting
//! plus quantisation to u8.
//!
//! Bit-identical to the portable code: SplitMix64 with the 64-bit products built from three
//! 32×32 → 64 products (exact modulo 2⁶⁴) and the same table entry; the 2×2 sums in the order
//! ((−0 + v₀) + v₁) + v₂) + v₃ of `Iterator::sum` after a transpose; `f32::clamp` as
//! `max(lo, x)` then `min(hi, x)` (NaN kept), `+ ½`, and Rust's saturating `as u8` (NaN → 0,
//! the clamped value is otherwise in [½, 255.5)). Each kernel returns how many leading lanes it
//! did; callers finish the rest with the portable code.

use super::noise::{GAMMA, N};
use std::arch::x86_64::*;

/// a·b modulo 2⁶⁴ per 64-bit lane, `b` = (lo, hi) 32-bit halves broadcast.
#[inline]
#[target_feature(enable = "avx2")]
fn mul64(a: __m256i, b_lo: __m256i, b_hi: __m256i) -> __m256i {
    let a_hi = _mm256_srli_epi64::<32>(a);
    let cross = _mm256_add_epi64(_mm256_mul_epu32(a_hi, b_lo), _mm256_mul_epu32(a, b_hi));
    _mm256_add_epi64(_mm256_mul_epu32(a, b_lo), _mm256_slli_epi64::<32>(cross))
}

/// Broadcast (lo, hi) halves of `c`.
#[inline]
#[target_feature(enable = "avx2")]
fn halves(c: u64) -> (__m256i, __m256i) {
    (
        _mm256_set1_epi64x((c & 0xffff_ffff) as i64),
        _mm256_set1_epi64x((c >> 32) as i64),
    )
}

/// The noise of pixels `0..8·⌊n/8⌋` of the row stream `row_seed` (as `GaussTable::sample`),
/// `table` the 2¹³ quantiles; returns that pixel count.
#[target_feature(enable = "avx2")]
pub(super) fn noise_row(table: &[f32; N], row_seed: u64, out: &mut [f32]) -> usize {
    let n8 = out.len() / 8 * 8;
    let (c1l, c1h) = halves(0xBF58_476D_1CE4_E5B9);
    let (c2l, c2h) = halves(0x94D0_49BB_1331_11EB);
    let mix_index = |z: __m256i| {
        let z = _mm256_xor_si256(z, _mm256_srli_epi64::<30>(z));
        let z = mul64(z, c1l, c1h);
        let z = _mm256_xor_si256(z, _mm256_srli_epi64::<27>(z));
        let z = mul64(z, c2l, c2h);
        let z = _mm256_xor_si256(z, _mm256_srli_epi64::<31>(z));
        _mm256_srli_epi64::<51>(z)
    };
    let lane = |i: u64| row_seed.wrapping_add(i.wrapping_mul(GAMMA)) as i64;
    let mut z_lo = _mm256_set_epi64x(lane(4), lane(3), lane(2), lane(1));
    let mut z_hi = _mm256_set_epi64x(lane(8), lane(7), lane(6), lane(5));
    let step = _mm256_set1_epi64x(8u64.wrapping_mul(GAMMA) as i64);
    for k in (0..n8).step_by(8) {
        let (ia, ib) = (mix_index(z_lo), mix_index(z_hi));
        // SAFETY: the indices are < 2¹³ (the top 13 bits), inside the table.
        let (a, b) = unsafe {
            (
                _mm256_i64gather_ps::<4>(table.as_ptr(), ia),
                _mm256_i64gather_ps::<4>(table.as_ptr(), ib),
            )
        };
        // SAFETY: k + 8 ≤ n8 ≤ out.len().
        unsafe { _mm256_storeu_ps(out.as_mut_ptr().add(k), _mm256_set_m128(b, a)) };
        z_lo = _mm256_add_epi64(z_lo, step);
        z_hi = _mm256_add_epi64(z_hi, step);
    }
    n8
}

/// The 2×2 box-filter sums (four samples per pixel) of pixels `0..8·⌊n/8⌋`, n = `acc.len()`,
/// into `acc`; returns that pixel count.
#[target_feature(enable = "avx2")]
pub(super) fn sum4(values: &[f32], acc: &mut [f32]) -> usize {
    let n8 = acc.len().min(values.len() / 4) / 8 * 8;
    let back = _mm256_setr_epi32(0, 4, 1, 5, 2, 6, 3, 7);
    for p in (0..n8).step_by(8) {
        // SAFETY: 4·(p + 8) ≤ 4·n8 ≤ values.len().
        let [r0, r1, r2, r3] =
            [0, 8, 16, 24].map(|o| unsafe { _mm256_loadu_ps(values.as_ptr().add(4 * p + o)) });
        // Sample q of pixels (0, 2, 4, 6 | 1, 3, 5, 7) in s[q].
        let (l01, h01) = (_mm256_unpacklo_ps(r0, r1), _mm256_unpackhi_ps(r0, r1));
        let (l23, h23) = (_mm256_unpacklo_ps(r2, r3), _mm256_unpackhi_ps(r2, r3));
        let s = [
            _mm256_shuffle_ps::<0x44>(l01, l23),
            _mm256_shuffle_ps::<0xEE>(l01, l23),
            _mm256_shuffle_ps::<0x44>(h01, h23),
            _mm256_shuffle_ps::<0xEE>(h01, h23),
        ];
        let sum = s
            .iter()
            .fold(_mm256_set1_ps(-0.0), |a, &x| _mm256_add_ps(a, x));
        let sum = _mm256_permutevar8x32_ps(sum, back);
        // SAFETY: p + 8 ≤ n8 ≤ acc.len().
        unsafe { _mm256_storeu_ps(acc.as_mut_ptr().add(p), sum) };
    }
    n8
}

/// Vignetting and quantisation constants of one row.
#[derive(Debug, Clone, Copy)]
pub(super) struct Shade {
    /// 1 / samples per pixel.
    pub inv_ss: f32,
    /// Vignetting strength / r_corner².
    pub vig: f32,
    /// (j − cy)² of the row.
    pub dy2: f32,
}

/// gray = quantise(acc·inv_ss·(1 − vig·(dx2 + dy2)) [+ noise]) for pixels `0..8·⌊n/8⌋`,
/// n = `gray.len()`; returns that pixel count.
#[target_feature(enable = "avx2")]
pub(super) fn quantise(
    acc: &[f32],
    dx2: &[f32],
    noise: Option<&[f32]>,
    c: Shade,
    gray: &mut [u8],
) -> usize {
    let mut n = gray.len().min(acc.len()).min(dx2.len());
    if let Some(z) = noise {
        n = n.min(z.len());
    }
    let n8 = n / 8 * 8;
    let (inv_ss, vig, dy2) = (
        _mm256_set1_ps(c.inv_ss),
        _mm256_set1_ps(c.vig),
        _mm256_set1_ps(c.dy2),
    );
    let (one, lo, hi, half) = (
        _mm256_set1_ps(1.0),
        _mm256_set1_ps(0.0),
        _mm256_set1_ps(255.0),
        _mm256_set1_ps(0.5),
    );
    let order = _mm256_setr_epi32(0, 4, 0, 0, 0, 0, 0, 0);
    for k in (0..n8).step_by(8) {
        // SAFETY: k + 8 ≤ n8 ≤ the lengths of acc, dx2 and noise.
        let (a, d) = unsafe {
            (
                _mm256_loadu_ps(acc.as_ptr().add(k)),
                _mm256_loadu_ps(dx2.as_ptr().add(k)),
            )
        };
        let gain = _mm256_sub_ps(one, _mm256_mul_ps(vig, _mm256_add_ps(d, dy2)));
        let mut x = _mm256_mul_ps(_mm256_mul_ps(a, inv_ss), gain);
        if let Some(z) = noise {
            // SAFETY: as above.
            x = _mm256_add_ps(x, unsafe { _mm256_loadu_ps(z.as_ptr().add(k)) });
        }
        let x = _mm256_add_ps(_mm256_min_ps(hi, _mm256_max_ps(lo, x)), half);
        let num = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_ORD_Q>(x, x));
        let i = _mm256_and_si256(_mm256_cvttps_epi32(x), num);
        let w = _mm256_packus_epi32(i, i);
        let b = _mm256_packus_epi16(w, w);
        let b = _mm256_permutevar8x32_epi32(b, order);
        let bytes = _mm_cvtsi128_si64(_mm256_castsi256_si128(b)) as u64;
        gray[k..k + 8].copy_from_slice(&bytes.to_le_bytes());
    }
    n8
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::noise::GaussTable;

    /// Pseudo-random values in [lo, hi) with zeros of both signs and NaN mixed in.
    fn values(n: usize, seed: u64, lo: f32, hi: f32) -> Vec<f32> {
        let mut s = seed;
        (0..n)
            .map(|k| {
                s = s
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1_442_695_040_888_963_407);
                match k % 17 {
                    3 => -0.0,
                    5 => 0.0,
                    11 => f32::NAN,
                    _ => lo + (hi - lo) * ((s >> 40) as f32 / (1u64 << 24) as f32),
                }
            })
            .collect()
    }

    #[test]
    fn kernels_equal_the_portable_pixel_pass_bit_for_bit() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            return;
        }
        let g = GaussTable::new(2.0);
        for (n, seed) in [(7, 1u64), (64, 0xDEAD_BEEF), (643, u64::MAX - 3)] {
            let mut z = vec![0.0; n];
            // SAFETY: the CPU supports AVX2 (checked above).
            let k0 = unsafe { noise_row(g.quantiles(), seed, &mut z) };
            assert_eq!(k0, n / 8 * 8);
            for (i, v) in z[..k0].iter().enumerate() {
                assert_eq!(v.to_bits(), g.sample(seed, i).to_bits(), "noise {n} {i}");
            }
            let vals = values(4 * n, seed, -40.0, 300.0);
            let mut acc = vec![0.0; n];
            // SAFETY: as above.
            let p0 = unsafe { sum4(&vals, &mut acc) };
            for (p, a) in acc[..p0].iter().enumerate() {
                let want: f32 = vals[4 * p..4 * p + 4].iter().sum();
                assert_eq!(a.to_bits(), want.to_bits(), "sum4 {n} {p}");
            }
            let acc = values(n, seed ^ 1, -300.0, 1200.0);
            let dx2 = values(n, seed ^ 2, 0.0, 1e5);
            let noise = values(n, seed ^ 3, -8.0, 8.0);
            let c = Shade {
                inv_ss: 0.25,
                vig: 2e-6,
                dy2: 4e4,
            };
            for noise in [None, Some(&noise[..])] {
                let mut gray = vec![0u8; n];
                // SAFETY: as above.
                let i0 = unsafe { quantise(&acc, &dx2, noise, c, &mut gray) };
                for i in 0..i0 {
                    let x = acc[i] * c.inv_ss * (1.0 - c.vig * (dx2[i] + c.dy2))
                        + noise.map_or(0.0, |z| z[i]);
                    let want = (x.clamp(0.0, 255.0) + 0.5) as u8;
                    assert_eq!(gray[i], want, "quantise {n} {i} {x}");
                }
            }
        }
    }
}
