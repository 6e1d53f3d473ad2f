//! Disparity → depth and point cloud for a rectified pair (thesis §4.3.1, Eq 4.71 with a common
//! focal length f and principal point): `Z = f b / d`, `X = (u − cx) Z / f`, `Y = (v − cy) Z / fy`,
//! in the *left rectified* camera frame (x right, y down, z forward; use
//! [`RectifiedRig::rect_to_left`](super::RectifiedRig::rect_to_left) for the original camera-1 frame).

use nalgebra::{Matrix3, Vector3};

use super::disparity::Disparity;
use crate::error::SlamError;

/// A depth image (metres along the optical axis); invalid pixels flagged, value 0 there.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthImage {
    /// Width, pixels.
    pub width: usize,
    /// Height, pixels.
    pub height: usize,
    /// Depth Z per pixel, metres (0 where invalid).
    pub depth_m: Vec<f32>,
    /// Validity mask (invalid disparity or d ≤ 0).
    pub valid: Vec<bool>,
}

impl DepthImage {
    /// Depth at (x, y) when valid.
    pub fn get(&self, x: usize, y: usize) -> Option<f32> {
        let i = y * self.width + x;
        (x < self.width && y < self.height && self.valid[i]).then(|| self.depth_m[i])
    }
}

fn check(disp: &Disparity, f_px: f64, baseline_m: f64) -> Result<(), SlamError> {
    let n = disp.width * disp.height;
    if disp.values.len() != n || disp.valid.len() != n {
        return Err(SlamError::InvalidParameter {
            name: "disp",
            reason: "values/valid lengths do not match width x height".into(),
        });
    }
    if !(f_px.is_finite() && baseline_m.is_finite()) {
        return Err(SlamError::NonFinite("focal length / baseline"));
    }
    if f_px <= 0.0 || baseline_m <= 0.0 {
        return Err(SlamError::InvalidParameter {
            name: "f_px / baseline_m",
            reason: format!("must be positive, got {f_px} and {baseline_m}"),
        });
    }
    Ok(())
}

/// `Z = f b / d` for every valid pixel with d > 0.
pub fn disparity_to_depth(
    disp: &Disparity,
    f_px: f64,
    baseline_m: f64,
) -> Result<DepthImage, SlamError> {
    check(disp, f_px, baseline_m)?;
    let n = disp.width * disp.height;
    let mut depth_m = vec![0.0f32; n];
    let mut valid = vec![false; n];
    for i in 0..n {
        let d = disp.values[i] as f64;
        if disp.valid[i] && d > 0.0 {
            depth_m[i] = (f_px * baseline_m / d) as f32;
            valid[i] = true;
        }
    }
    Ok(DepthImage {
        width: disp.width,
        height: disp.height,
        depth_m,
        valid,
    })
}

/// 3D points (left rectified frame, metres) of every valid pixel with d > 0, row-major order,
/// from the rectified camera matrix `k_new` (its fx is the f of `Z = f b / d`).
pub fn point_cloud(
    disp: &Disparity,
    k_new: &Matrix3<f64>,
    baseline_m: f64,
) -> Result<Vec<Vector3<f64>>, SlamError> {
    let (fx, fy, cx, cy) = (k_new[(0, 0)], k_new[(1, 1)], k_new[(0, 2)], k_new[(1, 2)]);
    check(disp, fx, baseline_m)?;
    if !(fy.is_finite() && fy > 0.0 && cx.is_finite() && cy.is_finite()) {
        return Err(SlamError::InvalidParameter {
            name: "k_new",
            reason: "fy must be positive and the principal point finite".into(),
        });
    }
    let mut pts = Vec::new();
    for v in 0..disp.height {
        for u in 0..disp.width {
            let i = v * disp.width + u;
            let d = disp.values[i] as f64;
            if disp.valid[i] && d > 0.0 {
                let z = fx * baseline_m / d;
                pts.push(Vector3::new(
                    (u as f64 - cx) * z / fx,
                    (v as f64 - cy) * z / fy,
                    z,
                ));
            }
        }
    }
    Ok(pts)
}
