//! The reprojection of an output pixel's ray into the reference camera: the relative pose of a
//! row camera, the reference lens in f32, and per-row paths interpolated between exactly
//! reprojected nodes (see the parent module for the equations).

use nalgebra::Isometry3;

/// One pose of a row camera relative to the reference: X_ref = R·X + T (f32, row-major).
#[derive(Clone, Copy)]
pub(super) struct Relative {
    pub(super) r: [[f32; 3]; 3],
    pub(super) t: [f32; 3],
}

pub(super) fn relative(w_t_ref_inv: &Isometry3<f64>, w_t_c: &Isometry3<f64>) -> Relative {
    let a = w_t_ref_inv * w_t_c;
    let m = a.rotation.to_rotation_matrix();
    let m = m.matrix();
    let v = a.translation.vector;
    Relative {
        r: std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)] as f32)),
        t: [v.x as f32, v.y as f32, v.z as f32],
    }
}

/// The reference lens as f32 constants.
#[derive(Clone, Copy)]
pub(super) struct Lens {
    pub(super) fx: f32,
    pub(super) fy: f32,
    pub(super) cx: f32,
    pub(super) cy: f32,
    pub(super) d: [f32; 5],
    pub(super) width: usize,
    pub(super) height: usize,
}

impl Lens {
    #[inline(always)]
    pub(super) fn project(&self, p: [f32; 3]) -> Option<(f32, f32)> {
        if p[2] <= 1e-6 {
            return None;
        }
        let iz = 1.0 / p[2];
        let (x, y) = (p[0] * iz, p[1] * iz);
        let [k1, k2, p1, p2, k3] = self.d;
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
        let xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
        let yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
        Some((self.fx * xd + self.cx, self.fy * yd + self.cy))
    }

    #[inline(always)]
    pub(super) fn nearest(&self, u: f32, v: f32) -> Option<usize> {
        // Truncation is the floor for the non-negative values let through.
        if !(u >= -0.5 && v >= -0.5) {
            return None;
        }
        let (i, j) = ((u + 0.5) as usize, (v + 0.5) as usize);
        if i >= self.width || j >= self.height {
            return None;
        }
        Some(j * self.width + i)
    }
}

/// The reprojection of one ray: pixel position in the reference and depth along the row
/// camera's optical axis (0 = at infinity).
#[inline(always)]
pub(super) fn reproject(
    lens: &Lens,
    depth: &[f32],
    ray: [f32; 2],
    a: &Relative,
) -> Option<(f32, f32, f32)> {
    let r = &a.r;
    let q = [
        r[0][0] * ray[0] + r[0][1] * ray[1] + r[0][2],
        r[1][0] * ray[0] + r[1][1] * ray[1] + r[1][2],
        r[2][0] * ray[0] + r[2][1] * ray[1] + r[2][2],
    ];
    let (mut u, mut v) = lens.project(q)?;
    let mut s = 0.0f32;
    for _ in 0..2 {
        let d = depth[lens.nearest(u, v)?];
        if d <= 0.0 || q[2] <= 1e-6 {
            break;
        }
        s = (d - a.t[2]) / q[2];
        if s <= 0.0 {
            break;
        }
        let p = [s * q[0] + a.t[0], s * q[1] + a.t[1], s * q[2] + a.t[2]];
        (u, v) = lens.project(p)?;
    }
    Some((u, v, s))
}

/// Depth look-ups per interpolated reprojection: one, at the ray at infinity's position (a
/// second, where the parallax puts the point, changed the turn test's error by < 0.001 grey
/// levels). [`reproject`] (rows with undefined rays) looks twice.
pub(super) const DEPTH_LOOKUPS: usize = 1;

/// Spacing of the exactly reprojected nodes along a row, pixels.
pub(super) const NODE_STEP: usize = 8;

/// The reprojections of one row's rays at one instant, exact at every [`NODE_STEP`]-th pixel
/// (and the last) and linear in between: the ray at infinity's position (u∞, v∞) and depth
/// component q_z, and the parallax G = proj(q + T) − proj(q), so that a point at depth s lands
/// at (u∞, v∞) + G/s to first order in |T|/s (|T| is millimetres within an exposure).
pub(super) struct Paths {
    /// Per node: u∞, v∞, q_z, G_u, G_v.
    pub(super) nodes: Vec<[f32; 5]>,
    /// The nodes' pixel columns.
    pub(super) cols: Vec<usize>,
    pub(super) t_z: f32,
}

impl Paths {
    pub(super) fn new(lens: &Lens, rays: &[[f32; 2]], a: &Relative) -> Self {
        let w = rays.len();
        let node = |i: usize| {
            let ray = rays[i];
            let r = &a.r;
            let q = [0, 1, 2].map(|c| r[c][0] * ray[0] + r[c][1] * ray[1] + r[c][2]);
            let far = lens.project(q).unwrap_or((f32::NAN, f32::NAN));
            let near = lens
                .project([q[0] + a.t[0], q[1] + a.t[1], q[2] + a.t[2]])
                .unwrap_or(far);
            [far.0, far.1, q[2], near.0 - far.0, near.1 - far.1]
        };
        let mut cols: Vec<usize> = (0..w).step_by(NODE_STEP).collect();
        if cols.last() != Some(&(w - 1)) {
            // The last pixel closes the last span.
            cols.push(w - 1);
        }
        Paths {
            nodes: cols.iter().map(|&i| node(i)).collect(),
            cols,
            t_z: a.t[2],
        }
    }

    /// Position of pixel `n`'s point in the reference, and its depth along the row camera's
    /// optical axis (0 = at infinity): the node values interpolated, the depth read at the ray
    /// at infinity's position and once more where the parallax puts it.
    #[inline(always)]
    pub(super) fn at(&self, n: usize, lens: &Lens, depth: &[f32]) -> (f32, f32, f32) {
        let k = (n / NODE_STEP).min(self.nodes.len().saturating_sub(2));
        let k1 = (k + 1).min(self.nodes.len() - 1);
        let (a, b) = (self.nodes[k], self.nodes[k1]);
        let span = self.cols[k1].saturating_sub(self.cols[k]).max(1);
        let f = (n - self.cols[k]) as f32 / span as f32;
        let v: [f32; 5] = std::array::from_fn(|c| a[c] + f * (b[c] - a[c]));
        let (mut u, mut w, mut s) = (v[0], v[1], 0.0f32);
        for _ in 0..DEPTH_LOOKUPS {
            let Some(d) = lens.nearest(u, w).map(|i| depth[i]) else {
                break;
            };
            let z = d - self.t_z;
            if d <= 0.0 || v[2] <= 1e-6 || z <= 0.0 {
                break;
            }
            let inv_s = v[2] / z;
            s = z / v[2];
            (u, w) = (v[0] + v[3] * inv_s, v[1] + v[4] * inv_s);
        }
        (u, w, s)
    }

    /// [`Self::at`] of pixels `n0 … n0 + 7` by the same f32 operations in the same order (so the
    /// same values), or `None` unless they share one full span of [`NODE_STEP`] = 8 pixels.
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn at_x8(
        &self,
        n0: usize,
        lens: &Lens,
        depth: &[f32],
    ) -> Option<[[f32; 8]; 3]> {
        use std::arch::x86_64::*;
        let k = n0 / NODE_STEP;
        if !n0.is_multiple_of(NODE_STEP)
            || k + 1 >= self.nodes.len()
            || self.cols[k + 1] - self.cols[k] != 8
        {
            return None;
        }
        let (a, b) = (self.nodes[k], self.nodes[k + 1]);
        let lanes = _mm256_setr_ps(0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0);
        let f = _mm256_div_ps(lanes, _mm256_set1_ps(8.0));
        let v: [__m256; 5] = std::array::from_fn(|c| {
            let (ac, bc) = (_mm256_set1_ps(a[c]), _mm256_set1_ps(b[c]));
            _mm256_add_ps(ac, _mm256_mul_ps(f, _mm256_sub_ps(bc, ac)))
        });
        // nearest(): (u + ½, v + ½) truncated, inside the image; u, v ≥ −½ (false for NaN).
        let half = _mm256_set1_ps(0.5);
        let ge = |x: __m256| _mm256_cmp_ps::<_CMP_GE_OQ>(x, _mm256_set1_ps(-0.5));
        let i = _mm256_cvttps_epi32(_mm256_add_ps(v[0], half));
        let j = _mm256_cvttps_epi32(_mm256_add_ps(v[1], half));
        let in_range = |x: __m256i, n: usize| {
            _mm256_andnot_si256(
                _mm256_cmpgt_epi32(_mm256_setzero_si256(), x),
                _mm256_cmpgt_epi32(_mm256_set1_epi32(n as i32), x),
            )
        };
        let inside = _mm256_and_ps(
            _mm256_and_ps(ge(v[0]), ge(v[1])),
            _mm256_castsi256_ps(_mm256_and_si256(
                in_range(i, lens.width),
                in_range(j, lens.height),
            )),
        );
        let idx = _mm256_add_epi32(
            _mm256_mullo_epi32(j, _mm256_set1_epi32(lens.width as i32)),
            i,
        );
        let idx = _mm256_and_si256(idx, _mm256_castps_si256(inside));
        let d = _mm256_mask_i32gather_ps::<4>(_mm256_setzero_ps(), depth.as_ptr(), idx, inside);
        let z = _mm256_sub_ps(d, _mm256_set1_ps(self.t_z));
        let zero = _mm256_setzero_ps();
        let valid = _mm256_and_ps(
            inside,
            _mm256_and_ps(
                _mm256_and_ps(
                    _mm256_cmp_ps::<_CMP_GT_OQ>(d, zero),
                    _mm256_cmp_ps::<_CMP_GT_OQ>(v[2], _mm256_set1_ps(1e-6)),
                ),
                _mm256_cmp_ps::<_CMP_GT_OQ>(z, zero),
            ),
        );
        let inv_s = _mm256_div_ps(v[2], z);
        let s = _mm256_div_ps(z, v[2]);
        let u = _mm256_add_ps(v[0], _mm256_mul_ps(v[3], inv_s));
        let w = _mm256_add_ps(v[1], _mm256_mul_ps(v[4], inv_s));
        let mut out = [[0f32; 8]; 3];
        _mm256_storeu_ps(out[0].as_mut_ptr(), _mm256_blendv_ps(v[0], u, valid));
        _mm256_storeu_ps(out[1].as_mut_ptr(), _mm256_blendv_ps(v[1], w, valid));
        _mm256_storeu_ps(out[2].as_mut_ptr(), _mm256_blendv_ps(zero, s, valid));
        Some(out)
    }
}
