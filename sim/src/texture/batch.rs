//! Batched raster sampling: [`MipTexture::sample_batch`] computes exactly the values of
//! [`MipTexture::sample`] for many samples, as passes whose lane-independent arithmetic compiles
//! to SIMD: the mip level of every footprint, then per run of samples on the same level the
//! fixed-point texel addresses and fractions, the four texel loads, and the bilinear blend.

use super::raster::{axis_clamp, axis_repeat, Level, MipTexture, Wrap};

/// Reusable buffers of [`MipTexture::sample_batch`].
#[derive(Debug, Clone, Default)]
pub struct SampleScratch {
    level: Vec<u32>,
    index: Vec<u32>,
    ax: Vec<u32>,
    ay: Vec<u32>,
    texels: Vec<[u32; 4]>,
}

/// End of the run of values equal to `xs[start]` beginning at `start` (`xs.len()` if it runs to
/// the end), comparing eight values at a time.
#[inline(always)]
pub(crate) fn run_end(xs: &[u32], start: usize) -> usize {
    let x = xs[start];
    let mut end = start + 1;
    while let Some(c) = xs.get(end..end + 8) {
        if c.iter().fold(true, |ok, &y| ok & (y == x)) {
            end += 8;
        } else {
            break;
        }
    }
    xs[end..]
        .iter()
        .position(|&y| y != x)
        .map_or(xs.len(), |len| end + len)
}

impl MipTexture {
    /// Samples `(u[k], v[k])` with footprint `values[k]` (metres) into `values[k]`, for all k:
    /// the same values as [`MipTexture::sample`].
    pub fn sample_batch(&self, u: &[f32], v: &[f32], values: &mut [f32], s: &mut SampleScratch) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            unsafe { self.sample_batch_avx2(u, v, values, s) };
            return;
        }
        self.sample_batch_generic(u, v, values, s);
    }

    /// [`Self::sample_batch`] with AVX2: the mip levels, then per run of samples on one level
    /// the kernel of `super::simd` (eight samples at a time, the same integer and IEEE f32
    /// operations per lane, so the same values) and `Level::sample` for the last few.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn sample_batch_avx2(&self, u: &[f32], v: &[f32], values: &mut [f32], s: &mut SampleScratch) {
        let n = values.len().min(u.len()).min(v.len());
        s.level.clear();
        s.level
            .extend(values[..n].iter().map(|&fp| self.level_of(fp) as u32));
        let mut k = 0;
        while k < n {
            let end = run_end(&s.level[..n], k);
            let lv = &self.levels[s.level[k] as usize];
            let done = super::simd::sample_level(lv, &u[k..end], &v[k..end], &mut values[k..end]);
            for i in k + done..end {
                values[i] = lv.sample(u[i], v[i]);
            }
            k = end;
        }
    }

    #[inline(always)]
    fn sample_batch_generic(
        &self,
        u: &[f32],
        v: &[f32],
        values: &mut [f32],
        s: &mut SampleScratch,
    ) {
        let n = values.len().min(u.len()).min(v.len());
        s.level.clear();
        s.level
            .extend(values[..n].iter().map(|&fp| self.level_of(fp) as u32));
        for b in [&mut s.index, &mut s.ax, &mut s.ay] {
            b.clear();
            b.resize(n, 0);
        }
        s.texels.clear();
        s.texels.resize(n, [0; 4]);
        let mut k = 0;
        while k < n {
            let l = s.level[k];
            let end = run_end(&s.level[..n], k);
            let lv = &self.levels[l as usize];
            let r = k..end;
            addresses(
                lv,
                &u[r.clone()],
                &v[r.clone()],
                &mut s.index[r.clone()],
                &mut s.ax[r.clone()],
                &mut s.ay[r.clone()],
            );
            let stride = lv.stride;
            for (t, &i) in s.texels[r.clone()].iter_mut().zip(&s.index[r.clone()]) {
                let d = &lv.padded[i as usize..i as usize + stride + 2];
                *t = [d[0], d[1], d[stride], d[stride + 1]].map(u32::from);
            }
            k = end;
        }
        for (((o, t), &ax), &ay) in values[..n].iter_mut().zip(&s.texels).zip(&s.ax).zip(&s.ay) {
            let top = t[0] * (256 - ax) + t[1] * ax;
            let bot = t[2] * (256 - ax) + t[3] * ax;
            *o = (top * (256 - ay) + bot * ay) as f32 * (1.0 / 65536.0);
        }
    }
}

/// Padded texel index (y0·stride + x0) and fractions of every sample on level `lv`.
#[inline(always)]
fn addresses(lv: &Level, u: &[f32], v: &[f32], index: &mut [u32], ax: &mut [u32], ay: &mut [u32]) {
    let it = u.iter().zip(v).zip(index).zip(ax).zip(ay);
    let stride = lv.stride;
    match lv.tex.wrap {
        Wrap::Repeat => {
            for ((((u, v), i), ax), ay) in it {
                let (x0, fx) = axis_repeat(u * lv.inv_tu, lv.w, lv.wf, lv.inv_wf);
                let (y0, fy) = axis_repeat(v * lv.inv_tv, lv.h, lv.hf, lv.inv_hf);
                (*i, *ax, *ay) = ((y0 * stride + x0) as u32, fx, fy);
            }
        }
        Wrap::Clamp => {
            for ((((u, v), i), ax), ay) in it {
                let (x0, fx) = axis_clamp(u * lv.inv_tu, lv.wf);
                let (y0, fy) = axis_clamp(v * lv.inv_tv, lv.hf);
                (*i, *ax, *ay) = ((y0 * stride + x0) as u32, fx, fy);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::texture::{Texture, Wrap};

    #[test]
    fn run_ends() {
        let xs = [
            3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 5, 5, 7, 7, 7, 7, 7, 7, 7, 7, 7, 7, 7,
        ];
        assert_eq!(run_end(&xs, 0), 11);
        assert_eq!(run_end(&xs, 4), 11);
        assert_eq!(run_end(&xs, 11), 13);
        assert_eq!(run_end(&xs, 13), xs.len());
        assert_eq!(run_end(&xs, xs.len() - 1), xs.len());
    }

    #[test]
    fn batch_equals_single_samples_bit_for_bit() {
        for wrap in [Wrap::Repeat, Wrap::Clamp] {
            let data = (0..37 * 23)
                .map(|k| ((k * 97 + k / 5) % 256) as u8)
                .collect();
            let t = MipTexture::new(Texture {
                width: 37,
                height: 23,
                data,
                texel_m: (0.01, 0.012),
                wrap,
            });
            let n = 3000;
            let mut u: Vec<f32> = (0..n).map(|k| -1.3 + 0.00137 * k as f32).collect();
            // Far coordinates and NaN (the saturating conversions of the kernels).
            for (k, x) in [
                (5, f32::NAN),
                (800, 31_000.0),
                (1201, -27_500.5),
                (2999, f32::NAN),
            ] {
                u[k] = x;
            }
            let v: Vec<f32> = (0..n).map(|k| 0.7 - 0.00091 * k as f32).collect();
            let fp: Vec<f32> = (0..n)
                .map(|k| [0.0, 0.004, 0.03, 0.2, 5.0, f32::INFINITY][(k / 7) % 6])
                .collect();
            let (mut out, mut generic) = (fp.clone(), fp.clone());
            t.sample_batch(&u, &v, &mut out, &mut SampleScratch::default());
            t.sample_batch_generic(&u, &v, &mut generic, &mut SampleScratch::default());
            for k in 0..n {
                let want = t.sample(u[k], v[k], fp[k]).to_bits();
                assert_eq!(out[k].to_bits(), want, "{wrap:?} sample {k}");
                assert_eq!(generic[k].to_bits(), want, "{wrap:?} sample {k}");
            }
        }
    }
}
