//! One image row of [`super::Renderer::render_into`], as passes over structure-of-arrays
//! buffers so that the lane-independent arithmetic compiles to SIMD:
//!
//! 1. world directions of the supersamples (and, for even S, of the pixel-centre depth rays);
//! 2. their angular intervals, sequentially, because the hint is carried from ray to ray (through
//!    the pixel-centre ray after the samples of each pixel for even S) exactly as in the
//!    single-ray loop;
//! 3. walls and rectangles per run of rays in one interval, 4. floor and ceiling
//!    ([`RayBatch`]), then the depth of the pixel centres;
//! 5. the texture footprint t / (fx·S·max(|cos θ|, 0.01)) and the materials, one dispatch per
//!    run of samples with the same material;
//! 6. box filter, vignetting, noise and quantisation.
//!
//! Every value is computed by the same f32 expression, in the same order, as in a per-ray
//! loop; only the loop structure differs, so the image is bit-identical to it.

use super::batch::RayBatch;
use super::trace::FramePlanes;
use super::{row_noise_seed, Renderer};
use crate::texture::{run_end, Material, SampleScratch};
use crate::world::visibility::FrameGeometry;

/// Per-worker buffers of one row: the supersample and pixel-centre ray batches and the shaded
/// values.
#[derive(Default)]
pub(super) struct RowScratch {
    samples: RayBatch,
    centres: RayBatch,
    values: Vec<f32>,
    acc: Vec<f32>,
    texture: SampleScratch,
    noise: Vec<f32>,
}

impl RowScratch {
    /// Calls `f` for every angular interval that rays of the row located by
    /// [`RowContext::locate`] fell in (once per run of rays in one interval).
    pub(super) fn intervals(&self, mut f: impl FnMut(usize)) {
        for iv in [self.samples.intervals(), self.centres.intervals()] {
            let mut a = 0;
            while a < iv.len() {
                if iv[a] != u32::MAX {
                    f(iv[a] as usize);
                }
                a = run_end(iv, a);
            }
        }
    }
}

/// Whether the CPU has AVX2 (the kernels of `super::simd` and `super::pixels`).
#[inline(always)]
fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    return std::arch::is_x86_feature_detected!("avx2");
    #[allow(unreachable_code)]
    false
}

/// Pixels per chunk of the interval search.
const LOCATE_CHUNK: usize = 16;

/// Everything a row needs from the frame.
pub(super) struct RowContext<'a> {
    pub(super) r: &'a Renderer,
    pub(super) geom: &'a FrameGeometry,
    pub(super) planes: FramePlanes,
    pub(super) rot: [[f32; 3]; 3],
    pub(super) frame_index: u64,
}

impl RowContext<'_> {
    /// Pass 5: shades the hits into `values` (background where nothing was hit), one material
    /// dispatch per run of samples with the same material.
    #[inline(always)]
    fn shade(&self, s: &mut RowScratch, footprint_per_m: f32) {
        let h = &s.samples;
        let n = h.t.len();
        s.values.clear();
        s.values.resize(n, 0.0);
        // The footprint, into `values` first (overwritten by the shaded value below).
        for ((o, t), c) in s.values.iter_mut().zip(&h.t).zip(&h.cos) {
            *o = *t * footprint_per_m / c.max(0.01);
        }
        let background = f32::from(self.r.scene.background);
        let materials = &self.r.scene.materials;
        let mut k = 0;
        while k < n {
            let m = h.material[k];
            let end = run_end(&h.material[..n], k);
            let out = &mut s.values[k..end];
            let (us, vs) = (&h.u[k..end], &h.v[k..end]);
            match materials.get(m as usize) {
                None => out.fill(background),
                Some(Material::Uniform(g)) => out.fill(*g),
                Some(Material::Checker(c)) => {
                    for ((o, u), v) in out.iter_mut().zip(us).zip(vs) {
                        *o = c.sample(*u, *v, *o);
                    }
                }
                Some(Material::Raster(t)) => t.sample_batch(us, vs, out, &mut s.texture),
            }
            k = end;
        }
    }

    /// Renders row `j` into `gray` and `depth`: [`Self::locate`] then [`Self::finish`].
    pub(super) fn row(&self, j: usize, gray: &mut [u8], depth: &mut [f32], s: &mut RowScratch) {
        self.locate(j, gray.len(), s);
        self.finish(j, gray, depth, s);
    }

    /// Passes 1 and 2 of row `j` (`w` pixels) into `s`: world directions and angular
    /// intervals. Reads only the breakpoints of the geometry, so a lazily prepared one
    /// ([`FrameGeometry::prepare_breaks`]) serves; [`RowScratch::intervals`] then lists the
    /// intervals whose candidates [`Self::finish`] reads. Compiled for AVX2 where the CPU has it
    /// (the same IEEE f32 operations per lane).
    pub(super) fn locate(&self, j: usize, w: usize, s: &mut RowScratch) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            unsafe { self.locate_avx2(j, w, s) };
            return;
        }
        self.locate_generic(j, w, s);
    }

    /// Passes 3–6 of row `j` after [`Self::locate`], into `gray` and `depth` (AVX2 as there).
    pub(super) fn finish(&self, j: usize, gray: &mut [u8], depth: &mut [f32], s: &mut RowScratch) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            unsafe { self.finish_avx2(j, gray, depth, s) };
            return;
        }
        self.finish_generic(j, gray, depth, s);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn locate_avx2(&self, j: usize, w: usize, s: &mut RowScratch) {
        self.locate_generic(j, w, s);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn finish_avx2(&self, j: usize, gray: &mut [u8], depth: &mut [f32], s: &mut RowScratch) {
        self.finish_generic(j, gray, depth, s);
    }

    #[inline(always)]
    fn locate_generic(&self, j: usize, w: usize, s: &mut RowScratch) {
        let r = self.r;
        let ss = (r.supersample * r.supersample) as usize;
        let sup = r.supersample as usize;
        let n = w * ss;
        let mid = (sup % 2 == 1).then_some((sup / 2) * sup + sup / 2);
        let samples = r.samples.range(j * n..(j + 1) * n);
        let centres = r.centres.range(j * w..(j + 1) * w);
        let g = self.geom;
        s.samples.reset(samples, &self.rot);
        if mid.is_none() {
            s.centres.reset(centres, &self.rot);
        }
        // In chunks of pixels: when every ray of the chunk keeps the hint (the usual case,
        // intervals span many pixels) they all get its interval at once; otherwise the chunk
        // walks ray by ray.
        let mut hint = 0usize;
        for i0 in (0..w).step_by(LOCATE_CHUNK) {
            let i1 = (i0 + LOCATE_CHUNK).min(w);
            let (px, cr) = (i0 * ss..i1 * ss, i0..i1);
            let k = hint.min(g.breaks.len() - 1);
            if s.samples
                .all_stay(px.clone(), samples.range(px.clone()), g, k)
                && (mid.is_some()
                    || s.centres
                        .all_stay(cr.clone(), centres.range(cr.clone()), g, k))
            {
                s.samples.stay(px.clone(), samples.range(px), k);
                if mid.is_none() {
                    s.centres.stay(cr.clone(), centres.range(cr), k);
                }
                continue;
            }
            for i in i0..i1 {
                for q in i * ss..(i + 1) * ss {
                    s.samples.locate(q, samples.z[q], g, &mut hint);
                }
                if mid.is_none() {
                    s.centres.locate(i, centres.z[i], g, &mut hint);
                }
            }
        }
    }

    #[inline(always)]
    fn finish_generic(&self, j: usize, gray: &mut [u8], depth: &mut [f32], s: &mut RowScratch) {
        let r = self.r;
        let ss = (r.supersample * r.supersample) as usize;
        let sup = r.supersample as usize;
        let w = gray.len();
        let n = w * ss;
        let mid = (sup % 2 == 1).then_some((sup / 2) * sup + sup / 2);
        let footprint_per_m = (1.0 / (r.camera.fx * sup as f64)) as f32;
        let samples = r.samples.range(j * n..(j + 1) * n);
        let centres = r.centres.range(j * w..(j + 1) * w);
        let g = self.geom;
        s.samples.walls(g, self.planes.cz);
        s.samples.planes(&self.planes);
        match mid {
            Some(_) if ss == 1 => s.samples.depths(samples.z, depth),
            Some(mid) => {
                for (i, d) in depth.iter_mut().enumerate() {
                    let k = i * ss + mid;
                    *d = s.samples.depth(k, samples.z[k]);
                }
            }
            None => {
                s.centres.walls(g, self.planes.cz);
                s.centres.planes(&self.planes);
                s.centres.depths(centres.z, depth);
            }
        }
        self.shade(s, footprint_per_m);
        // Pass 6: box filter, vignetting, noise, quantisation (AVX2 kernels of `pixels` for
        // the leading lanes where the CPU has it, this code for the rest).
        let avx2 = has_avx2();
        s.acc.clear();
        if ss == 1 {
            // The one-term sum is the value itself (up to the sign of a zero, which the
            // quantisation below maps to gray 0 either way).
            s.acc.extend_from_slice(&s.values);
        } else {
            s.acc.resize(w, 0.0);
            #[allow(unused_mut)]
            let mut p0 = 0;
            #[cfg(target_arch = "x86_64")]
            if avx2 && ss == 4 {
                // SAFETY: the CPU supports AVX2 (`has_avx2`).
                p0 = unsafe { super::pixels::sum4(&s.values, &mut s.acc) };
            }
            for (a, vals) in s.acc[p0..]
                .iter_mut()
                .zip(s.values[p0 * ss..].chunks_exact(ss))
            {
                *a = vals.iter().sum::<f32>();
            }
        }
        let dy2 = (j as f32 - r.camera.cy as f32).powi(2);
        let vig = r.vig_per_px2;
        let inv_ss = 1.0 / ss as f32;
        let shade = |acc: f32, dx2: f32| acc * inv_ss * (1.0 - vig * (dx2 + dy2));
        let quantise = |v: f32| (v.clamp(0.0, 255.0) + 0.5) as u8;
        let (acc, dx2) = (&s.acc[..w], &r.col_dx2[..w]);
        let noise = r.noise.as_ref().map(|n| {
            let row_seed = row_noise_seed(r.seed, self.frame_index, j as u32);
            s.noise.clear();
            s.noise.resize(w, 0.0);
            #[allow(unused_mut)]
            let mut i0 = 0;
            #[cfg(target_arch = "x86_64")]
            if avx2 {
                // SAFETY: the CPU supports AVX2 (`has_avx2`).
                i0 = unsafe { super::pixels::noise_row(n.quantiles(), row_seed, &mut s.noise) };
            }
            for (i, z) in s.noise.iter_mut().enumerate().skip(i0) {
                *z = n.sample(row_seed, i);
            }
            &s.noise[..w]
        });
        #[allow(unused_mut)]
        let mut i0 = 0;
        #[cfg(target_arch = "x86_64")]
        if avx2 {
            let c = super::pixels::Shade { inv_ss, vig, dy2 };
            // SAFETY: the CPU supports AVX2 (`has_avx2`).
            i0 = unsafe { super::pixels::quantise(acc, dx2, noise, c, gray) };
        }
        match noise {
            Some(noise) => {
                for i in i0..w {
                    gray[i] = quantise(shade(acc[i], dx2[i]) + noise[i]);
                }
            }
            None => {
                for i in i0..w {
                    gray[i] = quantise(shade(acc[i], dx2[i]));
                }
            }
        }
    }
}
