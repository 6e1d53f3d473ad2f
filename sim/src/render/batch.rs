//! A batch of rays of one image row (the supersamples, or the pixel-centre depth rays) traced as
//! passes over structure-of-arrays buffers, so that the lane-independent arithmetic compiles to
//! SIMD — exactly the values of the single-ray [`super::trace::trace`]:
//!
//! 1. [`RayBatch::reset`]: world directions d = w_R_c · ray (and "no hit" everywhere);
//! 2. [`RayBatch::locate`], called by the row in the order of the single-ray loop: the angular
//!    interval of each ray, walking from the hint carried from ray to ray;
//! 3. [`RayBatch::walls`]: the faces and rectangles per run of rays in one interval
//!    ([`super::walls::Run`]);
//! 4. [`RayBatch::planes`]: the floor or ceiling wherever nearer (the expressions of
//!    [`super::trace::floor_or_ceiling`], with the branch on the ceiling hoisted).

use super::rays::Rays;
use super::trace::{FramePlanes, Hit};
use super::walls::Run;
use crate::texture::run_end;
use crate::world::visibility::FrameGeometry;

/// The rays of one batch and their hits, one array per field.
#[derive(Debug, Default)]
pub(super) struct RayBatch {
    dx: Vec<f32>,
    dy: Vec<f32>,
    dz: Vec<f32>,
    /// Hit distances (∞ = miss).
    pub t: Vec<f32>,
    /// Hit materials (`u32::MAX` = miss).
    pub material: Vec<u32>,
    /// Texture u.
    pub u: Vec<f32>,
    /// Texture v.
    pub v: Vec<f32>,
    /// |cos| of the incidence angle.
    pub cos: Vec<f32>,
    /// Angular interval of every ray (`u32::MAX`: not traced).
    interval: Vec<u32>,
    done: Vec<u32>,
}

impl RayBatch {
    /// Pass 1: world directions `rot · ray` of `rays`, no hits, no intervals yet.
    #[inline(always)]
    pub fn reset(&mut self, rays: Rays<'_>, rot: &[[f32; 3]; 3]) {
        let n = rays.len();
        let miss = Hit::MISS;
        for (a, x) in [
            (&mut self.t, miss.t),
            (&mut self.u, miss.u),
            (&mut self.v, miss.v),
            (&mut self.cos, miss.cos_incidence),
        ] {
            a.clear();
            a.resize(n, x);
        }
        for (a, x) in [
            (&mut self.material, miss.material),
            (&mut self.interval, u32::MAX),
            (&mut self.done, 0),
        ] {
            a.clear();
            a.resize(n, x);
        }
        let (x, y, z) = (&rays.x[..n], &rays.y[..n], &rays.z[..n]);
        for (d, m) in [&mut self.dx, &mut self.dy, &mut self.dz]
            .into_iter()
            .zip(rot)
        {
            d.clear();
            d.extend((0..n).map(|k| m[0] * x[k] + m[1] * y[k] + m[2] * z[k]));
        }
    }

    /// Pass 2 for ray `k` (optical-frame z `ray_z`; 0 = invalid ray, not traced): its angular
    /// interval, walking from `hint`, which it updates as the single-ray trace does.
    #[inline(always)]
    pub fn locate(&mut self, k: usize, ray_z: f32, g: &FrameGeometry, hint: &mut usize) {
        if ray_z != 0.0 {
            let d = [self.dx[k], self.dy[k]];
            if d[0] * d[0] + d[1] * d[1] > 1e-14 {
                *hint = g.locate(d, *hint);
            } else {
                self.done[k] = 1; // no horizontal component: no face test
            }
            self.interval[k] = *hint as u32;
        }
    }

    /// Whether every ray of `range` (optical-frame rays `rays`, same range) keeps the hint
    /// `k` in [`Self::locate`]: not traced, no horizontal component, or inside interval k by
    /// the first test of [`FrameGeometry::locate`] (the same two cross products).
    #[inline(always)]
    pub fn all_stay(
        &self,
        range: std::ops::Range<usize>,
        rays: Rays<'_>,
        g: &FrameGeometry,
        k: usize,
    ) -> bool {
        let nb = g.breaks.len();
        let (b0, b1) = (g.breaks[k], g.breaks[if k + 1 == nb { 0 } else { k + 1 }]);
        let mut ok = true;
        for ((&x, &y), &rz) in self.dx[range.clone()]
            .iter()
            .zip(&self.dy[range])
            .zip(rays.z)
        {
            let c0 = b0[0] * y - b0[1] * x;
            let c1 = x * b1[1] - y * b1[0];
            let horizontal = x * x + y * y > 1e-14;
            ok &= rz == 0.0 || !horizontal || (!(c0 < 0.0) && !(c1 <= 0.0));
        }
        ok
    }

    /// [`Self::locate`] for every ray of `range` when [`Self::all_stay`] holds for hint `k`.
    /// Each ray is located once, after [`Self::reset`], so its interval was `u32::MAX` and its
    /// `done` 0: the stores need not read them.
    #[inline(always)]
    pub fn stay(&mut self, range: std::ops::Range<usize>, rays: Rays<'_>, k: usize) {
        let it = self.dx[range.clone()]
            .iter()
            .zip(&self.dy[range.clone()])
            .zip(&mut self.interval[range.clone()])
            .zip(&mut self.done[range])
            .zip(rays.z);
        for ((((&x, &y), iv), done), &rz) in it {
            let traced = rz != 0.0;
            *iv = if traced { k as u32 } else { u32::MAX };
            *done = u32::from(traced && !(x * x + y * y > 1e-14));
        }
    }

    /// The angular interval of every ray (`u32::MAX`: not traced), after pass 2.
    #[inline(always)]
    pub fn intervals(&self) -> &[u32] {
        &self.interval
    }

    /// Pass 3: faces and rectangles, per run of rays in the same interval.
    #[inline(always)]
    pub fn walls(&mut self, g: &FrameGeometry, cz: f32) {
        let n = self.t.len();
        let mut a = 0;
        while a < n {
            let iv = self.interval[a];
            let b = run_end(&self.interval[..n], a);
            if iv != u32::MAX {
                let k = iv as usize;
                let mut run = self.run(a, b);
                run.faces(g.faces_of(k), cz);
                run.rects(g.rects_of(k));
            }
            a = b;
        }
    }

    /// Rays `a..b` as a [`Run`].
    #[inline(always)]
    fn run(&mut self, a: usize, b: usize) -> Run<'_> {
        Run {
            dx: &self.dx[a..b],
            dy: &self.dy[a..b],
            dz: &self.dz[a..b],
            t: &mut self.t[a..b],
            material: &mut self.material[a..b],
            u: &mut self.u[a..b],
            v: &mut self.v[a..b],
            cos: &mut self.cos[a..b],
            done: &mut self.done[a..b],
        }
    }

    /// Pass 4: the floor or ceiling wherever it is nearer than the wall hit.
    #[inline(always)]
    pub fn planes(&mut self, p: &FramePlanes) {
        let n = self.t.len();
        let mut run = self.run(0, n);
        #[allow(unused_mut)]
        let mut k0 = 0;
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            k0 = unsafe { super::simd::planes(&mut run, p) };
        }
        plane_lanes(&mut run, p, k0);
    }

    /// [`Self::depth`] of rays `0..out.len()` (optical-frame z `ray_z`) into `out`, as one
    /// contiguous loop that compiles to SIMD.
    #[inline(always)]
    pub fn depths(&self, ray_z: &[f32], out: &mut [f32]) {
        let n = out.len();
        let (t, m, z) = (&self.t[..n], &self.material[..n], &ray_z[..n]);
        for (((d, &t), &m), &z) in out.iter_mut().zip(t).zip(m).zip(z) {
            *d = if m != u32::MAX { t * z } else { 0.0 };
        }
    }

    /// Depth (z along the optical axis) of ray `k` with optical-frame z `ray_z`; 0 on a miss.
    #[inline(always)]
    pub fn depth(&self, k: usize, ray_z: f32) -> f32 {
        if self.material[k] != u32::MAX {
            self.t[k] * ray_z
        } else {
            0.0
        }
    }
}

/// Pass 4 on lanes `k0..` of `run` (the portable lane code).
#[inline(always)]
pub(super) fn plane_lanes(run: &mut Run<'_>, p: &FramePlanes, k0: usize) {
    let n = run.t.len();
    let ([dx, dy, dz], (t, m, u, v, c), _) = run.fields();
    for k in k0..n {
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
        for k in k0..n {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::trace::trace;
    use crate::spec::world::WorldSpec;
    use crate::world::scene::Scene;
    use nalgebra::Vector3;
    use std::path::Path;

    #[test]
    fn batch_passes_equal_the_single_ray_trace_bit_for_bit() {
        let spec: WorldSpec = ron::from_str(
            "(walls: [(points: [(-2, -2), (3, -2), (3, 2.5), (-2, 2.5)], closed: true,
                       height_m: 1.0, texture: Uniform(gray: 90)),
                      (points: [(0.5, -1), (0.5, 1)], height_m: 0.3, texture: Uniform(gray: 9))],
              boxes: [(center: (1.2, 0.3), size: (0.3, 0.4), yaw_deg: 25, height_m: 0.5,
                       texture: Uniform(gray: 50))],
              quads: [(center: (0.8, -0.9, 0.6), rpy_deg: (10, -20, 30), size: (0.5, 0.4),
                       texture: Uniform(gray: 70))],
              ceiling: Some((height_m: 1.4, texture: Uniform(gray: 200))))",
        )
        .expect("world");
        let scene = Scene::build(&spec, Path::new(".")).expect("scene");
        let mut g = FrameGeometry::default();
        g.prepare(&scene, Vector3::new(-0.3, 0.1, 0.25));
        let planes = FramePlanes {
            cz: 0.25,
            cxy: [-0.3, 0.1],
            floor_material: scene.floor_material as u32,
            ceiling: scene.ceiling.map(|(h, m)| ((h - 0.25) as f32, m as u32)),
        };
        // Rays sweeping the full turn at several elevations, with invalid (zero) and
        // vertical rays mixed in; the identity rotation keeps them in the world frame.
        let mut rays = Vec::new();
        for e in [-0.9f32, -0.2, 0.0, 0.15, 0.7] {
            for k in 0..700 {
                let a = k as f32 * 0.009 - 3.1;
                let d = [a.cos() * e.cos(), a.sin() * e.cos(), e.sin()];
                rays.push(match k % 97 {
                    0 => [0.0; 3],
                    1 => [0.0, 0.0, -1.0],
                    2 => [0.0, 0.0, 1.0],
                    _ => d,
                });
            }
        }
        let id = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let mut b = RayBatch::default();
        let soa = crate::render::rays::SoaRays::new(&rays);
        b.reset(soa.range(0..rays.len()), &id);
        let mut hint = 0;
        for (k, r) in rays.iter().enumerate() {
            b.locate(k, r[2], &g, &mut hint);
        }
        b.walls(&g, planes.cz);
        b.planes(&planes);
        let mut hint = 0;
        let mut kinds = std::collections::BTreeSet::new();
        for (k, r) in rays.iter().enumerate() {
            let want = if r[2] != 0.0 {
                trace(&g, &planes, *r, &mut hint)
            } else {
                Hit::MISS
            };
            kinds.insert(want.material);
            let got = [b.t[k], b.u[k], b.v[k], b.cos[k]].map(f32::to_bits);
            let exp = [want.t, want.u, want.v, want.cos_incidence].map(f32::to_bits);
            assert_eq!((got, b.material[k]), (exp, want.material), "ray {k}");
        }
        // Walls, box, quad, floor, ceiling and misses all occur.
        assert!(kinds.len() >= 6, "{kinds:?}");
    }
}
