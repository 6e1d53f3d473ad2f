//! Defocus of a fixed-focus lens: thin-lens circle of confusion per pixel from the depth map.
//!
//! Thin lens of focal length f and f-number N (aperture diameter A = f / N), focused at the
//! distance s: the sensor sits at the image distance v_s = f·s / (s − f). A point at depth z
//! (along the optical axis, as the depth map holds it) images at v_z = f·z / (z − f), so its
//! light crosses the sensor in a disc of diameter
//!
//! c = A·|v_z − v_s| / v_z = f²·|z − s| / (N·z·(s − f)),
//!
//! zero at z = s and c∞ = f² / (N·(s − f)) for z → ∞ (depth 0, nothing hit). The focal length
//! comes from the calibration: f = fx·p with p the pitch of one output pixel, and c / p is the
//! diameter in pixels. The blur kernel is a Gaussian of the disc's second moment: a uniform disc
//! of radius R has per-axis variance R²/4, so σ = c / (4·p) pixels (diffraction and lens
//! aberrations round the disc's edge off; the Airy disc of f/2 at 550 nm, 2.44·λ·N = 2.7 µm, is
//! smaller than a pixel). σ is quantised to 1/32 pixel and capped at 16 pixels; the kernel is cut
//! at ±⌈4σ⌉ (its variance 0.1 % short of σ²).
//!
//! The blur gathers: each output pixel is the Gaussian average of its neighbourhood with its own
//! σ, as two 1-D passes (rows, then columns), the weights renormalised at the image border.
//! Where the depth is uniform this is the exact separable Gaussian; at depth edges a true blur
//! would scatter (a blurred foreground spreads over a sharp background), which gathering does not.
//!
//! Values for the C270: no published optics data. Community figures (see [`super::photon`]):
//! pixel pitch 2.8 µm and focal length 4 mm. With the thesis calibration at 640×480 read as a
//! 2×2-scaled 1280×960 array, p = 5.6 µm and f = 816.25 × 5.6 µm = 4.57 mm, consistent with the
//! quoted 4 mm. The f-number and the focus distance are not published (a fixed-focus webcam is
//! typically focused between about 1 m and its hyperfocal distance): choose them per study.

use rayon::prelude::*;

use super::{check, SensorError};
use crate::spec::sensor::DefocusSpec;

/// Quantisation steps of σ per pixel.
const STEPS_PER_PX: f64 = 32.0;
/// Largest σ, pixels.
pub const MAX_SIGMA_PX: f64 = 16.0;

impl DefocusSpec {
    /// Checks the values (the focus-beyond-focal-length bound needs fx, checked by `Sensor::new`).
    pub fn validate(&self) -> Result<(), SensorError> {
        check(
            "defocus.focus_distance_m",
            self.focus_distance_m,
            |v| v > 0.0,
            "must be > 0 m",
        )?;
        check(
            "defocus.f_number",
            self.f_number,
            |v| v > 0.0,
            "must be > 0",
        )?;
        check(
            "defocus.pixel_pitch_um",
            self.pixel_pitch_um,
            |v| v > 0.0,
            "must be > 0 µm",
        )
    }
}

/// Thin-lens blur of one camera.
#[derive(Debug, Clone)]
pub(crate) struct Defocus {
    /// Focus distance, m.
    s: f64,
    /// Circle of confusion at infinity, m: f² / (N·(s − f)).
    c_inf: f64,
    /// Pixel pitch, m.
    p: f64,
    /// Half-kernels (index 0 = centre) and their full sums for σ = q / 32, q = 0 … 512.
    kernels: Vec<(Vec<f32>, f32)>,
}

impl Defocus {
    /// The blur of a camera with focal length `fx` pixels.
    pub(crate) fn new(spec: &DefocusSpec, fx: f64) -> Result<Defocus, SensorError> {
        spec.validate()?;
        let p = spec.pixel_pitch_um * 1e-6;
        let f = fx * p;
        check(
            "defocus.focus_distance_m",
            spec.focus_distance_m,
            |s| s > f,
            format!("must be > the focal length fx·pixel_pitch = {f} m"),
        )?;
        let kernels = (0..=(MAX_SIGMA_PX * STEPS_PER_PX) as usize)
            .map(|q| {
                let sigma = q as f64 / STEPS_PER_PX;
                if q == 0 {
                    return (vec![1.0], 1.0);
                }
                let r = (4.0 * sigma).ceil() as usize;
                let k: Vec<f32> = (0..=r)
                    .map(|k| (-((k * k) as f64) / (2.0 * sigma * sigma)).exp() as f32)
                    .collect();
                let total = k[0] + 2.0 * k[1..].iter().sum::<f32>();
                (k, total)
            })
            .collect();
        Ok(Defocus {
            s: spec.focus_distance_m,
            c_inf: f * f / (spec.f_number * (spec.focus_distance_m - f)),
            p,
            kernels,
        })
    }

    /// Circle-of-confusion diameter on the sensor, metres, at depth `z` (≤ 0 or not finite =
    /// infinity).
    pub(crate) fn coc_m(&self, z: f64) -> f64 {
        // c = c∞·|z − s| / z with c∞ = f² / (N·(s − f)).
        if z.is_finite() && z > 0.0 {
            self.c_inf * (1.0 - self.s / z).abs()
        } else {
            self.c_inf
        }
    }

    /// σ of the Gaussian, pixels (before quantisation), capped at [`MAX_SIGMA_PX`].
    pub(crate) fn sigma_px(&self, z: f64) -> f64 {
        (self.coc_m(z) / (4.0 * self.p)).min(MAX_SIGMA_PX)
    }

    /// Kernel index of depth `z`.
    fn q(&self, z: f32) -> usize {
        (self.sigma_px(f64::from(z)) * STEPS_PER_PX).round() as usize
    }

    /// The blurred `w`×`h` radiance.
    pub(crate) fn blur(&self, radiance: &[f32], depth: &[f32], w: usize, h: usize) -> Vec<f32> {
        let qmap: Vec<u16> = depth.iter().map(|&z| self.q(z) as u16).collect();
        if qmap.iter().all(|&q| q == 0) {
            return radiance.to_vec();
        }
        let kernel = |q: u16| &self.kernels[usize::from(q)];
        let mut tmp = vec![0.0f32; w * h];
        tmp.par_chunks_mut(w).enumerate().for_each(|(j, out)| {
            let (src, qs) = (&radiance[j * w..(j + 1) * w], &qmap[j * w..(j + 1) * w]);
            for (i, o) in out.iter_mut().enumerate() {
                *o = gather(kernel(qs[i]), i, w, |p| src[p]);
            }
        });
        let mut out = vec![0.0f32; w * h];
        out.par_chunks_mut(w).enumerate().for_each(|(j, out)| {
            for (i, o) in out.iter_mut().enumerate() {
                *o = gather(kernel(qmap[j * w + i]), j, h, |p| tmp[p * w + i]);
            }
        });
        out
    }
}

/// Σ_t k_|t|·x(c + t) / Σ_t k_|t| over the taps t with 0 ≤ c + t < len: one output sample of a
/// 1-D pass, `k` a half-kernel (`k[0]` the centre), x(p) = `get(p)`.
#[inline(always)]
fn gather(k: &(Vec<f32>, f32), c: usize, len: usize, get: impl Fn(usize) -> f32) -> f32 {
    let (k, total) = (&k.0, k.1);
    let r = k.len() - 1;
    if r == 0 {
        return get(c);
    }
    let mut sum = k[0] * get(c);
    if c >= r && c + r < len {
        for (t, &wt) in k.iter().enumerate().skip(1) {
            sum += wt * (get(c - t) + get(c + t));
        }
        return sum / total;
    }
    let mut wsum = k[0];
    for (t, &wt) in k.iter().enumerate().skip(1) {
        if t <= c {
            sum += wt * get(c - t);
            wsum += wt;
        }
        if c + t < len {
            sum += wt * get(c + t);
            wsum += wt;
        }
    }
    sum / wsum
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sensor_thin_lens_coc_matches_image_distances() {
        let d = Defocus::new(
            &DefocusSpec {
                focus_distance_m: 1.0,
                f_number: 2.0,
                pixel_pitch_um: 5.6,
            },
            816.2478,
        )
        .unwrap();
        let f = 816.2478 * 5.6e-6;
        let v = |z: f64| f * z / (z - f);
        for z in [0.1, 0.5, 0.99, 1.0, 2.0, 10.0] {
            let c = (f / 2.0) * (v(z) - v(1.0)).abs() / v(z);
            assert!((d.coc_m(z) - c).abs() < 1e-12, "z {z}");
        }
        assert_eq!(d.coc_m(1.0), 0.0);
        // Infinity (no hit) is the z → ∞ limit.
        assert!((d.coc_m(0.0) - d.coc_m(1e12)).abs() < 1e-15);
        // The kernels are Gaussians with the quantised σ: unit-normalised variance ≈ σ².
        for q in [32usize, 64, 200, 512] {
            let k = &d.kernels[q].0;
            let s0: f64 = f64::from(k[0]) + 2.0 * k[1..].iter().map(|&x| f64::from(x)).sum::<f64>();
            let s2: f64 = 2.0
                * k.iter()
                    .enumerate()
                    .map(|(t, &x)| (t * t) as f64 * f64::from(x))
                    .sum::<f64>();
            let sigma = q as f64 / STEPS_PER_PX;
            assert!((s2 / s0 / (sigma * sigma) - 1.0).abs() < 0.01, "q {q}");
        }
    }
}
