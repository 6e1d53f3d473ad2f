//! One image row of [`super::Renderer::render_into`], as passes over structure-of-arrays
//! buffers so that the lane-independent arithmetic compiles to SIMD:
//!
//! 1. world directions d = w_R_c · ray of every sample (vectorised);
//! 2. the walls and rectangles of every sample ([`trace_walls`]), sequentially, because the
//!    angular-interval hint is carried from sample to sample (and, for even S, through the
//!    pixel-centre depth ray) exactly as in the single-ray [`trace`];
//! 3. the floor and ceiling planes where nearer (vectorised), then the centre depth for odd S;
//! 4. the texture footprint t / (fx·S·max(|cos θ|, 0.01)) (vectorised) and the materials, one
//!    dispatch per run of samples with the same material;
//! 5. box filter, vignetting, noise and quantisation.
//!
//! Every value is computed by the same f32 expression, in the same order, as in a per-ray
//! loop; only the loop structure differs, so the image is bit-identical to it.

#[cfg(doc)]
use super::trace::floor_or_ceiling;
use super::trace::{trace, FramePlanes, Hit};
use super::walls::Run;
use super::{row_noise_seed, Renderer};
use crate::texture::{Material, SampleScratch};
use crate::world::visibility::FrameGeometry;

/// Per-worker buffers of one row: the world directions and the hits of every sample (one array
/// per field) and their shaded values.
#[derive(Default)]
pub(super) struct RowScratch {
    dx: Vec<f32>,
    dy: Vec<f32>,
    dz: Vec<f32>,
    t: Vec<f32>,
    material: Vec<u32>,
    u: Vec<f32>,
    v: Vec<f32>,
    cos: Vec<f32>,
    interval: Vec<u32>,
    done: Vec<u32>,
    values: Vec<f32>,
    acc: Vec<f32>,
    texture: SampleScratch,
    noise: Vec<f32>,
}

/// Everything a row needs from the frame.
pub(super) struct RowContext<'a> {
    pub(super) r: &'a Renderer,
    pub(super) geom: &'a FrameGeometry,
    pub(super) planes: FramePlanes,
    pub(super) rot: [[f32; 3]; 3],
    pub(super) frame_index: u64,
}

impl RowContext<'_> {
    #[inline(always)]
    fn world_dir(&self, c: [f32; 3]) -> [f32; 3] {
        let m = &self.rot;
        std::array::from_fn(|i| m[i][0] * c[0] + m[i][1] * c[1] + m[i][2] * c[2])
    }

    /// Pass 1: world directions of `rays` into the scratch arrays.
    #[inline(always)]
    fn directions(&self, rays: &[[f32; 3]], s: &mut RowScratch) {
        let n = rays.len();
        for a in [&mut s.dx, &mut s.dy, &mut s.dz] {
            a.clear();
            a.resize(n, 0.0);
        }
        for (((ray, x), y), z) in rays
            .iter()
            .zip(s.dx.iter_mut())
            .zip(s.dy.iter_mut())
            .zip(s.dz.iter_mut())
        {
            [*x, *y, *z] = self.world_dir(*ray);
        }
    }

    /// Pass 3: the floor or ceiling wherever it is nearer than the wall hit (the expressions of
    /// [`floor_or_ceiling`], with the branch on the ceiling hoisted out of the loop).
    #[inline(always)]
    fn planes_pass(&self, s: &mut RowScratch) {
        let p = &self.planes;
        let n = s.t.len();
        let (t, m, u, v, c) = (
            &mut s.t[..n],
            &mut s.material[..n],
            &mut s.u[..n],
            &mut s.v[..n],
            &mut s.cos[..n],
        );
        let (dx, dy, dz) = (&s.dx[..n], &s.dy[..n], &s.dz[..n]);
        for k in 0..n {
            let d2 = dz[k];
            let tf = -p.cz / d2;
            if d2 < 0.0 && tf < t[k] {
                t[k] = tf;
                m[k] = p.floor_material;
                u[k] = p.cxy[0] + tf * dx[k];
                v[k] = -(p.cxy[1] + tf * dy[k]);
                c[k] = -d2;
            }
        }
        if let Some((h, mat)) = p.ceiling {
            for k in 0..n {
                let d2 = dz[k];
                let tc = h / d2;
                if d2 > 0.0 && tc < t[k] {
                    t[k] = tc;
                    m[k] = mat;
                    u[k] = p.cxy[0] + tc * dx[k];
                    v[k] = p.cxy[1] + tc * dy[k];
                    c[k] = d2;
                }
            }
        }
    }

    /// Pass 4: shades the hits into `values` (background where nothing was hit), one material
    /// dispatch per run of samples with the same material.
    #[inline(always)]
    fn shade(&self, s: &mut RowScratch, footprint_per_m: f32) {
        let n = s.t.len();
        s.values.clear();
        s.values.resize(n, 0.0);
        // The footprint, into `values` first (overwritten by the shaded value below).
        for ((o, t), c) in s.values.iter_mut().zip(&s.t).zip(&s.cos) {
            *o = *t * footprint_per_m / c.max(0.01);
        }
        let background = f32::from(self.r.scene.background);
        let materials = &self.r.scene.materials;
        let mut k = 0;
        while k < n {
            let m = s.material[k];
            let end = s.material[k..]
                .iter()
                .position(|&x| x != m)
                .map_or(n, |len| k + len);
            let out = &mut s.values[k..end];
            let (us, vs) = (&s.u[k..end], &s.v[k..end]);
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

    /// Renders row `j` into `gray` and `depth`.
    pub(super) fn row(&self, j: usize, gray: &mut [u8], depth: &mut [f32], s: &mut RowScratch) {
        let r = self.r;
        let ss = (r.rays.supersample * r.rays.supersample) as usize;
        let sup = r.rays.supersample as usize;
        let w = gray.len();
        let n = w * ss;
        let mid = (sup % 2 == 1).then_some((sup / 2) * sup + sup / 2);
        let footprint_per_m = (1.0 / (r.camera.fx * sup as f64)) as f32;
        let samples = &r.rays.samples[j * n..(j + 1) * n];
        let centres = &r.rays.centres[j * w..(j + 1) * w];
        self.directions(samples, s);
        // Pass 2: the angular interval of every sample, in the order of the single-ray loop
        // (the hint is carried along, through the centre depth rays for even S too), then the
        // walls and rectangles per run of samples in the same interval.
        let miss = Hit::MISS;
        for (a, x) in [
            (&mut s.t, miss.t),
            (&mut s.u, miss.u),
            (&mut s.v, miss.v),
            (&mut s.cos, miss.cos_incidence),
        ] {
            a.clear();
            a.resize(n, x);
        }
        s.material.clear();
        s.material.resize(n, miss.material);
        s.interval.clear();
        s.interval.resize(n, u32::MAX);
        s.done.clear();
        s.done.resize(n, 0);
        let mut hint = 0usize;
        for (i, dep) in depth.iter_mut().enumerate() {
            for k in i * ss..(i + 1) * ss {
                if samples[k][2] != 0.0 {
                    let d = [s.dx[k], s.dy[k]];
                    if d[0] * d[0] + d[1] * d[1] > 1e-14 {
                        hint = self.geom.locate(d, hint);
                    } else {
                        s.done[k] = 1;
                    }
                    s.interval[k] = hint as u32;
                }
            }
            if mid.is_none() {
                let ray = centres[i];
                let mut centre_depth = 0.0f32;
                if ray[2] != 0.0 {
                    let hit = trace(self.geom, &self.planes, self.world_dir(ray), &mut hint);
                    if hit.is_hit() {
                        centre_depth = hit.t * ray[2];
                    }
                }
                *dep = centre_depth;
            }
        }
        let g = self.geom;
        let mut a = 0;
        while a < n {
            let iv = s.interval[a];
            let b = s.interval[a..]
                .iter()
                .position(|&x| x != iv)
                .map_or(n, |len| a + len);
            if iv != u32::MAX {
                let k = iv as usize;
                let mut run = Run {
                    dx: &s.dx[a..b],
                    dy: &s.dy[a..b],
                    dz: &s.dz[a..b],
                    t: &mut s.t[a..b],
                    material: &mut s.material[a..b],
                    u: &mut s.u[a..b],
                    v: &mut s.v[a..b],
                    cos: &mut s.cos[a..b],
                    done: &mut s.done[a..b],
                };
                let faces = &g.faces[g.face_start[k] as usize..g.face_start[k + 1] as usize];
                run.faces(faces, self.planes.cz);
                let rects = &g.rects[g.rect_start[k] as usize..g.rect_start[k + 1] as usize];
                run.rects(rects);
            }
            a = b;
        }
        self.planes_pass(s);
        if let Some(mid) = mid {
            for (i, dep) in depth.iter_mut().enumerate() {
                let k = i * ss + mid;
                *dep = if s.material[k] != u32::MAX {
                    s.t[k] * samples[k][2]
                } else {
                    0.0
                };
            }
        }
        self.shade(s, footprint_per_m);
        // Pass 5: box filter, vignetting, noise, quantisation.
        s.acc.clear();
        if ss == 1 {
            // The one-term sum is the value itself (up to the sign of a zero, which the
            // quantisation below maps to gray 0 either way).
            s.acc.extend_from_slice(&s.values);
        } else {
            s.acc.extend(
                s.values
                    .chunks_exact(ss)
                    .map(|vals| vals.iter().sum::<f32>()),
            );
        }
        let dy2 = (j as f32 - r.camera.cy as f32).powi(2);
        let vig = r.vig_per_px2;
        let inv_ss = 1.0 / ss as f32;
        let shade = |acc: f32, dx2: f32| acc * inv_ss * (1.0 - vig * (dx2 + dy2));
        let quantise = |v: f32| (v.clamp(0.0, 255.0) + 0.5) as u8;
        let (acc, dx2) = (&s.acc[..w], &r.col_dx2[..w]);
        if let Some(n) = r.noise.as_ref() {
            let row_seed = row_noise_seed(r.seed, self.frame_index, j as u32);
            s.noise.clear();
            s.noise.extend((0..w).map(|i| n.sample(row_seed, i)));
            let noise = &s.noise[..w];
            for i in 0..w {
                gray[i] = quantise(shade(acc[i], dx2[i]) + noise[i]);
            }
        } else {
            for i in 0..w {
                gray[i] = quantise(shade(acc[i], dx2[i]));
            }
        }
    }
}
