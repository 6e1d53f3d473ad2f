//! One output row of a reprojected frame: each pixel's path at the start, middle and end of its
//! row's exposure, and the mean of the reference along it, eight pixels at a time on AVX2.

use super::integrals::{Integrals, MAX_PIECES};
use super::lens::{reproject, Lens, Paths, Relative};

/// What a row needs of the reference frame.
pub(super) struct Reference<'a> {
    pub(super) lens: &'a Lens,
    pub(super) depth: &'a [f32],
    pub(super) sums: &'a Integrals,
    pub(super) background: f32,
    /// Use the AVX2 path where the CPU has it (false: the generic path, for the equality test).
    pub(super) simd: bool,
}

impl Reference<'_> {
    /// One output row: each pixel's mean along its reprojected path, start → middle → end of
    /// its exposure (`a`), and its depth at mid-exposure.
    pub(super) fn row(
        &self,
        a: &[Relative; 3],
        rays: &[[f32; 2]],
        out: &mut [f32],
        dep: &mut [f32],
    ) {
        if rays.iter().any(|r| r[0].is_nan()) {
            return self.row_exact(a, rays, out, dep);
        }
        let paths = a.map(|a| Paths::new(self.lens, rays, &a));
        #[cfg(target_arch = "x86_64")]
        if self.simd && std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            unsafe { self.row_avx2(&paths, out, dep) };
            return;
        }
        self.row_generic(&paths, 0, out, dep);
    }

    /// Pixels `from..` of the row, one at a time.
    #[inline(always)]
    fn row_generic(&self, paths: &[Paths; 3], from: usize, out: &mut [f32], dep: &mut [f32]) {
        for n in from..out.len() {
            let [p0, pm, p1] = [0, 1, 2].map(|e| paths[e].at(n, self.lens, self.depth));
            out[n] = self.sums.mean_along_path(p0, pm, p1);
            dep[n] = pm.2;
        }
    }

    /// [`Self::row`] compiled for AVX2 (no FMA: the same IEEE f32 operations, so the same
    /// values as the generic build), with the segments integrated along rows done eight
    /// pixels at a time ([`Self::mean_x8`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    pub(super) fn row_avx2(&self, paths: &[Paths; 3], out: &mut [f32], dep: &mut [f32]) {
        let w = out.len();
        let mut n = 0;
        while n + 8 <= w {
            let scalar = |e: usize| -> [[f32; 8]; 3] {
                let q: [(f32, f32, f32); 8] =
                    std::array::from_fn(|l| paths[e].at(n + l, self.lens, self.depth));
                [q.map(|q| q.0), q.map(|q| q.1), q.map(|q| q.2)]
            };
            // SAFETY: AVX2 is enabled for this function.
            let [p0, pm, p1] = [0, 1, 2].map(|e| {
                unsafe { paths[e].at_x8(n, self.lens, self.depth) }.unwrap_or_else(|| scalar(e))
            });
            let [[u0, v0, _], [um, vm, sm], [u1, v1, _]] = [p0, pm, p1];
            // SAFETY: AVX2 is enabled for this function.
            let (first, second) = unsafe {
                (
                    self.mean_x8(&u0, &v0, &um, &vm),
                    self.mean_x8(&um, &vm, &u1, &v1),
                )
            };
            for l in 0..8 {
                let (q0, qm, q1) = ((u0[l], v0[l]), (um[l], vm[l]), (u1[l], v1[l]));
                let a = if Integrals::is_row_segment(q0.0, q0.1, qm.0, qm.1) {
                    first[l]
                } else {
                    self.sums.mean_along(q0.0, q0.1, qm.0, qm.1)
                };
                let b = if Integrals::is_row_segment(qm.0, qm.1, q1.0, q1.1) {
                    second[l]
                } else {
                    self.sums.mean_along(qm.0, qm.1, q1.0, q1.1)
                };
                out[n + l] = 0.5 * (a + b);
                dep[n + l] = sm[l];
            }
            n += 8;
        }
        self.row_generic(paths, n, out, dep);
    }

    /// [`Integrals::mean_along`] of eight segments (u0, v0)–(u1, v1) that are integrated along
    /// rows in at most [`MAX_PIECES`] pieces, by the same f32 operations in the same order (so
    /// the same values); other lanes give garbage and are replaced by the caller.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn mean_x8(
        &self,
        u0: &[f32; 8],
        v0: &[f32; 8],
        u1: &[f32; 8],
        v1: &[f32; 8],
    ) -> [f32; 8] {
        use std::arch::x86_64::*;
        let s = self.sums;
        let (u0, v0) = (_mm256_loadu_ps(u0.as_ptr()), _mm256_loadu_ps(v0.as_ptr()));
        let (u1, v1) = (_mm256_loadu_ps(u1.as_ptr()), _mm256_loadu_ps(v1.as_ptr()));
        let du = _mm256_sub_ps(u1, u0);
        let dv = _mm256_sub_ps(v1, v0);
        let (zero, half, one) = (
            _mm256_setzero_ps(),
            _mm256_set1_ps(0.5),
            _mm256_set1_ps(1.0),
        );
        let abs = |x: __m256| _mm256_andnot_ps(_mm256_set1_ps(-0.0), x);
        // n = clamp(⌈minor / 0.5⌉, 1, 64) with minor = |dv| on row segments.
        let pieces = _mm256_max_ps(_mm256_ceil_ps(_mm256_div_ps(abs(dv), half)), one);
        let inv_n = _mm256_div_ps(one, pieces);
        let cell = |u: __m256, n: usize| {
            let c = _mm256_min_ps(_mm256_max_ps(u, zero), _mm256_set1_ps((n - 1) as f32));
            let i = _mm256_cvttps_epi32(c);
            let i = _mm256_max_epi32(
                _mm256_min_epi32(i, _mm256_set1_epi32(n as i32 - 2)),
                _mm256_setzero_si256(),
            );
            (i, _mm256_sub_ps(c, _mm256_cvtepi32_ps(i)))
        };
        let running = |row: __m256i, i: __m256i, a: __m256| {
            let k = _mm256_add_epi32(row, i);
            let c = _mm256_i32gather_ps::<4>(s.row_run.as_ptr(), k);
            let g0 = _mm256_i32gather_ps::<4>(s.val.as_ptr(), k);
            let g1 = _mm256_i32gather_ps::<4>(s.val.as_ptr().add(1), k);
            let t = _mm256_add_ps(c, _mm256_mul_ps(a, g0));
            let q = _mm256_mul_ps(
                _mm256_mul_ps(_mm256_mul_ps(half, a), a),
                _mm256_sub_ps(g1, g0),
            );
            _mm256_add_ps(t, q)
        };
        let mut sum = zero;
        for p in 0..MAX_PIECES {
            let pf = _mm256_set1_ps(p as f32);
            let f0 = _mm256_mul_ps(pf, inv_n);
            let f1 = _mm256_mul_ps(_mm256_set1_ps((p + 1) as f32), inv_n);
            let fm = _mm256_mul_ps(half, _mm256_add_ps(f0, f1));
            let ua = _mm256_add_ps(u0, _mm256_mul_ps(f0, du));
            let ub = _mm256_add_ps(u0, _mm256_mul_ps(f1, du));
            let v = _mm256_add_ps(v0, _mm256_mul_ps(fm, dv));
            let (j, b) = cell(v, s.h);
            let (i0, a0) = cell(ua, s.w);
            let (i1, a1) = cell(ub, s.w);
            let row0 = _mm256_mullo_epi32(j, _mm256_set1_epi32(s.w as i32));
            let row1 = _mm256_add_epi32(row0, _mm256_set1_epi32(s.w as i32));
            let top = _mm256_sub_ps(running(row0, i1, a1), running(row0, i0, a0));
            let bottom = _mm256_sub_ps(running(row1, i1, a1), running(row1, i0, a0));
            let piece = _mm256_add_ps(
                _mm256_mul_ps(_mm256_sub_ps(one, b), top),
                _mm256_mul_ps(b, bottom),
            );
            let live = _mm256_cmp_ps::<_CMP_LT_OQ>(pf, pieces);
            sum = _mm256_blendv_ps(sum, _mm256_add_ps(sum, piece), live);
            if _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LT_OQ>(
                _mm256_set1_ps((p + 1) as f32),
                pieces,
            )) == 0
            {
                break;
            }
        }
        let mut o = [0f32; 8];
        _mm256_storeu_ps(o.as_mut_ptr(), _mm256_div_ps(sum, du));
        o
    }

    /// [`Self::row`] with every ray reprojected on its own (rows with undefined rays).
    pub(super) fn row_exact(
        &self,
        a: &[Relative; 3],
        rays: &[[f32; 2]],
        out: &mut [f32],
        dep: &mut [f32],
    ) {
        let (lens, depth) = (self.lens, self.depth);
        for ((o, d), ray) in out.iter_mut().zip(dep.iter_mut()).zip(rays) {
            *o = self.background;
            if ray[0].is_nan() {
                continue;
            }
            let (Some(p0), Some(pm), Some(p1)) = (
                reproject(lens, depth, *ray, &a[0]),
                reproject(lens, depth, *ray, &a[1]),
                reproject(lens, depth, *ray, &a[2]),
            ) else {
                continue;
            };
            *o = 0.5
                * (self.sums.mean_along(p0.0, p0.1, pm.0, pm.1)
                    + self.sums.mean_along(pm.0, pm.1, p1.0, p1.1));
            *d = pm.2;
        }
    }
}
