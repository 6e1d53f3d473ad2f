//! The walls and rectangles of a run of samples in one angular interval, as loops over the run
//! (the faces eight lanes at a time by the AVX2 kernel of `super::simd` where the CPU has it, the
//! remaining lanes by the portable lane code): exactly the values of
//! [`super::trace::trace_walls`] for every sample.
//!
//! Per face, front to back, each sample not yet settled evaluates t = k·(1/cross(d, e)) and its
//! height z = t·d_z; it takes the face when t ∈ (0, ∞), z ≥ −cz and not z > top, and is settled
//! by that or by passing below the floor with d_z < 0 (every farther face is lower still) — the
//! `continue`/`break` logic of the single-ray loop as lane masks. Rectangles follow, each taken
//! where nearer than the current hit and inside.

use crate::world::visibility::{FaceRel, RectRel};

/// The samples of one run: directions in, hits out (one array per field, same length).
pub(super) struct Run<'a> {
    /// World direction x of every sample.
    pub dx: &'a [f32],
    /// World direction y.
    pub dy: &'a [f32],
    /// World direction z.
    pub dz: &'a [f32],
    /// Hit distance (∞ = miss).
    pub t: &'a mut [f32],
    /// Hit material (`u32::MAX` = miss).
    pub material: &'a mut [u32],
    /// Texture u.
    pub u: &'a mut [f32],
    /// Texture v.
    pub v: &'a mut [f32],
    /// |cos| of the incidence angle.
    pub cos: &'a mut [f32],
    /// 1 where the face loop is over (a face taken, below the floor, or no horizontal
    /// component), 0 where it goes on.
    pub done: &'a mut [u32],
}

/// A run's fields re-sliced to one length, so that the loops compile without bounds checks:
/// directions (x, y, z), then hits (t, material, u, v, cos), then `done`.
pub(super) type Fields<'s> = (
    [&'s [f32]; 3],
    (
        &'s mut [f32],
        &'s mut [u32],
        &'s mut [f32],
        &'s mut [f32],
        &'s mut [f32],
    ),
    &'s mut [u32],
);

impl<'a> Run<'a> {
    /// The run's fields, all `self.t.len()` long.
    #[inline(always)]
    pub fn fields(&mut self) -> Fields<'_> {
        let n = self.t.len();
        (
            [&self.dx[..n], &self.dy[..n], &self.dz[..n]],
            (
                &mut self.t[..n],
                &mut self.material[..n],
                &mut self.u[..n],
                &mut self.v[..n],
                &mut self.cos[..n],
            ),
            &mut self.done[..n],
        )
    }

    /// Tests `faces` (front to back) on every sample of the run; `cz` is the camera height.
    #[inline(always)]
    pub fn faces(&mut self, faces: &[FaceRel], cz: f32) {
        for (fi, f) in faces.iter().enumerate() {
            let k0 = self.face_simd(f, cz);
            self.face_lanes(f, cz, k0);
            if fi + 1 < faces.len() && self.done.iter().all(|&d| d != 0) {
                break;
            }
        }
    }

    /// Face `f` on the first lanes with the AVX2 kernel where the CPU has it; returns how many
    /// lanes it did (0 without AVX2).
    #[inline(always)]
    fn face_simd(&mut self, f: &FaceRel, cz: f32) -> usize {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            return unsafe { super::simd::face(self, f, cz) };
        }
        let _ = (f, cz);
        0
    }

    /// Face `f` on lanes `k0..` (the portable lane code).
    #[inline(always)]
    pub fn face_lanes(&mut self, f: &FaceRel, cz: f32, k0: usize) {
        let n = self.t.len();
        let ([dx, dy, dz], (t, m, u, v, c), done) = self.fields();
        for k in k0..n {
            let (x, y, z) = (dx[k], dy[k], dz[k]);
            let den = x * f.e[1] - y * f.e[0];
            let inv = 1.0 / den;
            let tf = f.k * inv;
            let valid = tf > 0.0 && tf < f32::INFINITY;
            let zf = tf * z;
            let below = zf < -cz;
            let accept = valid && !below && !(zf > f.top);
            let settled = accept || (valid && below && z < 0.0);
            if done[k] == 0 && accept {
                let s = (f.a[0] * y - f.a[1] * x) * inv;
                t[k] = tf;
                m[k] = f.material;
                u[k] = f.u0 + s * f.len;
                v[k] = f.height - (cz + zf);
                c[k] = (f.n[0] * x + f.n[1] * y).abs();
            }
            done[k] |= u32::from(settled);
        }
    }

    /// Tests `rects` on every sample of the run (after [`Self::faces`]).
    #[inline(always)]
    pub fn rects(&mut self, rects: &[RectRel]) {
        let n = self.t.len();
        let ([dx, dy, dz], (t, m, u, v, c), _) = self.fields();
        for r in rects {
            for k in 0..n {
                let (x, y, z) = (dx[k], dy[k], dz[k]);
                let nd = r.n[0] * x + r.n[1] * y + r.n[2] * z;
                let tr = r.np / nd;
                let q = [tr * x - r.p[0], tr * y - r.p[1], tr * z - r.p[2]];
                let lx = q[0] * r.ex[0] + q[1] * r.ex[1] + q[2] * r.ex[2];
                let ly = q[0] * r.ey[0] + q[1] * r.ey[1] + q[2] * r.ey[2];
                if tr > 0.0 && tr < t[k] && lx.abs() <= r.half[0] && ly.abs() <= r.half[1] {
                    t[k] = tr;
                    m[k] = r.material;
                    u[k] = lx + r.half[0];
                    v[k] = r.half[1] - ly;
                    c[k] = nd.abs();
                }
            }
        }
    }
}
