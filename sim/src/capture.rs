//! Image formation over time: the exposure (motion blur) and the rolling shutter of a moving
//! camera, integrated along the true continuous motion ([`crate::history`]).
//!
//! Frame n is triggered at c_n. Row j (of H) starts exposing at t_j = c_n + j·readout/H and
//! integrates the scene radiance over [t_j, t_j + e] (e the exposure time). The integral is
//! evaluated with K sub-exposures at the midpoints t_j + (k + ½)·e/K, k = 0…K−1, each a sharp
//! render with every row from its own pose ([`Renderer::render_rows_into`]), averaged in
//! floating point:
//!
//!   L_j(i) = (1/K) Σ_k I(i, j; w_T_c(t_j + (k + ½)e/K))
//!
//! K adapts to the image motion over the exposure so that sub-exposures are at most
//! [`MAX_STEP_PX`] apart: the motion is bounded by fx·|Δangle| + fx·|Δposition| / [`Z_NEAR_M`],
//! measured between the camera poses at the start and end of the middle row's exposure. A still
//! camera (or e = 0) gives K = 1, and when every row also shares one pose the frame is a single
//! ordinary render, so a still frame costs what a global-shutter frame costs.
//!
//! Ground truth of a capture ([`CaptureTruth`]): the camera pose at the start of row 0's
//! exposure and at mid-exposure, t_mid = c_n + ½·readout·(H−1)/H + ½e (the middle of the
//! frame's capture window). The depth map returned is that of the middle sub-exposure (k = ⌊K/2⌋).

use nalgebra::Isometry3;

use crate::render::{RenderedFrame, Renderer};

/// Largest image motion between two sub-exposures, pixels.
pub const MAX_STEP_PX: f64 = 1.0;
/// Most sub-exposures per frame.
pub const MAX_SUB_EXPOSURES: usize = 64;
/// Depth used to bound the image motion caused by translation, metres: the nearest floor the
/// thesis camera (0.15 m high, level) sees at the bottom of its image is ~0.5 m away.
pub const Z_NEAR_M: f64 = 0.5;

/// When a frame's rows expose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Exposure {
    /// Start of row 0's exposure, seconds.
    pub start_s: f64,
    /// Rolling-shutter readout (row 0 start to row H start), seconds.
    pub readout_s: f64,
    /// Exposure time of each row, seconds.
    pub exposure_s: f64,
    /// Image rows.
    pub height: usize,
}

impl Exposure {
    /// Start of row `j`'s exposure, seconds.
    pub fn row_start_s(&self, j: usize) -> f64 {
        self.start_s + j as f64 * self.readout_s / self.height as f64
    }

    /// Mid-exposure of the frame, seconds.
    pub fn mid_s(&self) -> f64 {
        let h = self.height as f64;
        self.start_s + 0.5 * self.readout_s * (h - 1.0) / h + 0.5 * self.exposure_s
    }

    /// Instant of sub-exposure `k` of `n` for row `j`.
    pub fn sub_s(&self, j: usize, k: usize, n: usize) -> f64 {
        self.row_start_s(j) + (k as f64 + 0.5) / n as f64 * self.exposure_s
    }
}

/// Ground truth of one capture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CaptureTruth {
    /// Start of row 0's exposure, seconds.
    pub first_row_s: f64,
    /// Mid-exposure, seconds.
    pub mid_s: f64,
    /// Camera pose at `first_row_s`.
    pub w_t_c_first_row: Isometry3<f64>,
    /// Camera pose at `mid_s`.
    pub w_t_c_mid: Isometry3<f64>,
    /// Sub-exposures rendered.
    pub sub_exposures: usize,
}

/// A linear (un-quantised) image: the mean radiance of the sub-exposures, in the renderer's grey
/// levels, and the depth of the middle one.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RadianceFrame {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// Row-major mean grey level (0–255, not rounded).
    pub radiance: Vec<f32>,
    /// Row-major depth along the optical axis, metres (0 = nothing hit).
    pub depth_m: Vec<f32>,
}

/// Number of sub-exposures for an exposure from pose `a` to pose `b` (middle row), for a camera
/// of focal length `fx` pixels.
pub fn sub_exposures(a: &Isometry3<f64>, b: &Isometry3<f64>, fx: f64) -> usize {
    let rel = a.inverse() * b;
    let motion_px = fx * rel.rotation.angle() + fx * rel.translation.vector.norm() / Z_NEAR_M;
    ((motion_px / MAX_STEP_PX).ceil() as usize).clamp(1, MAX_SUB_EXPOSURES)
}

/// Renders one frame exposed as `exp` by a camera whose pose at time t is `pose_at(t)`, with a
/// sub-exposure count chosen by [`sub_exposures`] (or forced to `k_override`). The renderer
/// should have its own noise and vignetting off: the sensor applies them to the radiance.
pub fn integrate(
    renderer: &Renderer,
    pose_at: &(dyn Fn(f64) -> Isometry3<f64> + Sync),
    exp: &Exposure,
    frame_index: u64,
    k_override: Option<usize>,
) -> (RadianceFrame, CaptureTruth) {
    let h = exp.height.max(1);
    let fx = renderer.camera().fx;
    let mid_row = h / 2;
    let k = k_override.unwrap_or_else(|| {
        sub_exposures(
            &pose_at(exp.row_start_s(mid_row)),
            &pose_at(exp.row_start_s(mid_row) + exp.exposure_s),
            fx,
        )
    });
    let k = k.clamp(1, MAX_SUB_EXPOSURES);
    let first = pose_at(exp.start_s);
    let last = pose_at(exp.row_start_s(h - 1) + exp.exposure_s);
    let still = first == last;
    let mut acc: Vec<f32> = Vec::new();
    let mut depth = Vec::new();
    let mut sub = RenderedFrame::default();
    for kk in 0..k {
        if still || exp.readout_s == 0.0 {
            renderer.render_into(&pose_at(exp.sub_s(0, kk, k)), frame_index, &mut sub);
        } else {
            renderer.render_rows_into(&|j| pose_at(exp.sub_s(j, kk, k)), frame_index, &mut sub);
        }
        if acc.is_empty() {
            acc = sub.gray.iter().map(|&g| f32::from(g)).collect();
        } else {
            for (a, &g) in acc.iter_mut().zip(&sub.gray) {
                *a += f32::from(g);
            }
        }
        if kk == k / 2 {
            if kk + 1 == k {
                depth = std::mem::take(&mut sub.depth_m); // the last sub-exposure: no copy
            } else {
                depth.clone_from(&sub.depth_m);
            }
        }
    }
    // For K = 1 the factor is 1 and x · 1 = x exactly (whole gray levels), so skip the pass.
    if k > 1 {
        let inv = 1.0 / k as f32;
        for a in &mut acc {
            *a *= inv;
        }
    }
    let truth = CaptureTruth {
        first_row_s: exp.start_s,
        mid_s: exp.mid_s(),
        w_t_c_first_row: first,
        w_t_c_mid: pose_at(exp.mid_s()),
        sub_exposures: k,
    };
    (
        RadianceFrame {
            width: sub.width,
            height: sub.height,
            radiance: acc,
            depth_m: depth,
        },
        truth,
    )
}
