//! Depth by stereo triangulation for a parallel (or rectified) pair, thesis §4.3.1, Eq 4.64–4.71.
//!
//! Both cameras look along the same z axis; camera 2 is displaced by +b along camera-1 x, so the
//! x coordinates of a point in the two camera frames are related by `X2 = X1 - b` (Eq 4.70:
//! `b = X1 - X2 > 0`) and the depth `D = Z` is common. Each camera may have its own focal length
//! `f_i` and principal point `c_i` (pixels). From Eq 4.67–4.68,
//! `(u1 - c1)/f1 = X1/D` and `(u2 - c2)/f2 = X2/D`; subtracting (Eq 4.69) gives
//! `(f2 (u1 - c1) - f1 (u2 - c2)) / (f1 f2) = b / D`, hence
//!
//! `D = f1 f2 b / (f2 (u1 - c1) - f1 (u2 - c2))`.
//!
//! Eq 4.71 writes the same thing as `(N / (f1 f2 b))⁻¹`; with f1 = f2 = f and c1 = c2 it
//! reduces to the familiar `D = f b / d` with the disparity `d = u1 - u2 > 0`.

use nalgebra::{Vector2, Vector3};

use crate::camera::Calibration;
use crate::error::SlamError;

/// Pinhole intrinsics of one camera of a parallel pair (pixels). Distortion must already have
/// been removed from the pixel coordinates given to [`triangulate_point`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pinhole {
    /// Focal length along x, pixels.
    pub fx: f64,
    /// Focal length along y, pixels.
    pub fy: f64,
    /// Principal point x, pixels.
    pub cx: f64,
    /// Principal point y, pixels.
    pub cy: f64,
}

impl Pinhole {
    /// The K part of a calibration (its distortion is ignored).
    pub fn from_calibration(cal: &Calibration) -> Self {
        Pinhole {
            fx: cal.fx,
            fy: cal.fy,
            cx: cal.cx,
            cy: cal.cy,
        }
    }

    fn validate(&self) -> Result<(), SlamError> {
        if ![self.fx, self.fy, self.cx, self.cy]
            .iter()
            .all(|v| v.is_finite())
        {
            return Err(SlamError::NonFinite("pinhole intrinsics"));
        }
        if self.fx <= 0.0 || self.fy <= 0.0 {
            return Err(SlamError::InvalidParameter {
                name: "fx/fy",
                reason: format!(
                    "focal lengths must be positive, got {} {}",
                    self.fx, self.fy
                ),
            });
        }
        Ok(())
    }
}

/// Depth `D` (metres, along the common optical axis) of a point seen at column `u1` in camera 1
/// and `u2` in camera 2 (Eq 4.71, corrected form `D = f1 f2 b / (f2 (u1-c1) - f1 (u2-c2))`).
///
/// `(f_i, c_i)` are the horizontal focal length and principal point of camera i, `baseline_m`
/// the distance b > 0 by which camera 2 is displaced along +x of camera 1.
/// Errors: non-finite input, non-positive focal length or baseline, and a non-positive
/// denominator (the rays do not meet in front of the cameras: zero or negative disparity).
pub fn triangulate_depth(
    u1: f64,
    c1: f64,
    f1: f64,
    u2: f64,
    c2: f64,
    f2: f64,
    baseline_m: f64,
) -> Result<f64, SlamError> {
    if ![u1, c1, f1, u2, c2, f2, baseline_m]
        .iter()
        .all(|v| v.is_finite())
    {
        return Err(SlamError::NonFinite("triangulation input"));
    }
    if f1 <= 0.0 || f2 <= 0.0 {
        return Err(SlamError::InvalidParameter {
            name: "focal length",
            reason: format!("must be positive, got {f1} and {f2}"),
        });
    }
    if baseline_m <= 0.0 {
        return Err(SlamError::InvalidParameter {
            name: "baseline_m",
            reason: format!("must be positive, got {baseline_m}"),
        });
    }
    let denom = f2 * (u1 - c1) - f1 * (u2 - c2);
    // Relative threshold: the disparity in camera-1 pixels is denom / f2.
    if denom / f2 <= 1e-12 {
        return Err(SlamError::Degenerate(
            "non-positive disparity: point at or beyond infinity",
        ));
    }
    Ok(f1 * f2 * baseline_m / denom)
}

/// Full 3D point in the camera-1 frame from a correspondence `uv1 ↔ uv2` of a parallel pair
/// (undistorted pixels). Z from [`triangulate_depth`], then `X = (u1 - cx1) Z / fx1` and
/// `Y = (v1 - cy1) Z / fy1` (Eq 4.66 inverted). The row `v2` is not used (it equals the camera-1
/// row up to the focal-length ratio in an ideal pair).
pub fn triangulate_point(
    cam1: &Pinhole,
    cam2: &Pinhole,
    uv1: Vector2<f64>,
    uv2: Vector2<f64>,
    baseline_m: f64,
) -> Result<Vector3<f64>, SlamError> {
    cam1.validate()?;
    cam2.validate()?;
    if !uv1.iter().chain(uv2.iter()).all(|v| v.is_finite()) {
        return Err(SlamError::NonFinite("pixel coordinates"));
    }
    let z = triangulate_depth(uv1.x, cam1.cx, cam1.fx, uv2.x, cam2.cx, cam2.fx, baseline_m)?;
    Ok(Vector3::new(
        (uv1.x - cam1.cx) * z / cam1.fx,
        (uv1.y - cam1.cy) * z / cam1.fy,
        z,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn textbook_case_f_b_over_d() {
        let z = triangulate_depth(340.0, 320.0, 500.0, 315.0, 320.0, 500.0, 0.1).unwrap();
        assert!((z - 500.0 * 0.1 / 25.0).abs() < 1e-12);
    }

    #[test]
    fn zero_disparity_is_an_error() {
        let r = triangulate_depth(320.0, 320.0, 500.0, 320.0, 320.0, 500.0, 0.1);
        assert!(matches!(r, Err(SlamError::Degenerate(_))));
        let r = triangulate_depth(f64::NAN, 320.0, 500.0, 320.0, 320.0, 500.0, 0.1);
        assert!(matches!(r, Err(SlamError::NonFinite(_))));
    }
}
