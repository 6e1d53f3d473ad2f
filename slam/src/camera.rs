//! The camera model the SLAM believes in: pinhole intrinsics K and Brown–Conrady distortion
//! (k1, k2, p1, p2, k3) in OpenCV's convention (thesis §4.2, Eq 4.25–4.26 and 4.58–4.60).
//!
//! Optical frame: x right, y down, z forward. Normalized coordinates (x, y) = (X/Z, Y/Z);
//! r² = x² + y²; radial = 1 + k1 r² + k2 r⁴ + k3 r⁶;
//! x_d = x·radial + 2 p1 x y + p2 (r² + 2x²), y_d = y·radial + p1 (r² + 2y²) + 2 p2 x y;
//! pixel u = fx x_d + cx, v = fy y_d + cy.
//!
//! This is the estimator's own implementation, deliberately independent of the simulator's: the
//! harness checks that the two agree, which is how a wrong camera model in either is caught.

use nalgebra::{Matrix3, Vector2, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::SlamError;

/// Pinhole intrinsics plus distortion and image size.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Calibration {
    /// Image width, pixels.
    pub width: usize,
    /// Image height, pixels.
    pub height: usize,
    /// Focal length x, pixels.
    pub fx: f64,
    /// Focal length y, pixels.
    pub fy: f64,
    /// Principal point x, pixels.
    pub cx: f64,
    /// Principal point y, pixels.
    pub cy: f64,
    /// Distortion (k1, k2, p1, p2, k3), OpenCV order.
    pub dist: [f64; 5],
}

impl Calibration {
    /// The thesis webcam: 640×480, fx 816.2478, fy 809.7487, cx 301.3167, cy 242.6526, k1 0.016, k2 0.4792.
    pub fn thesis() -> Self {
        Calibration {
            width: 640,
            height: 480,
            fx: 816.2478,
            fy: 809.7487,
            cx: 301.3167,
            cy: 242.6526,
            dist: [0.016, 0.4792, 0.0, 0.0, 0.0],
        }
    }

    /// Checks that the parameters are finite and the focal lengths positive.
    pub fn validate(&self) -> Result<(), SlamError> {
        let all = [self.fx, self.fy, self.cx, self.cy];
        if all.iter().chain(self.dist.iter()).any(|v| !v.is_finite()) {
            return Err(SlamError::NonFinite("calibration"));
        }
        if self.fx <= 0.0 || self.fy <= 0.0 {
            return Err(SlamError::InvalidParameter {
                name: "fx/fy",
                reason: format!(
                    "focal lengths must be positive, got {} and {}",
                    self.fx, self.fy
                ),
            });
        }
        if self.width == 0 || self.height == 0 {
            return Err(SlamError::InvalidParameter {
                name: "width/height",
                reason: "image size is zero".into(),
            });
        }
        Ok(())
    }

    /// The camera matrix K.
    pub fn k(&self) -> Matrix3<f64> {
        Matrix3::new(self.fx, 0.0, self.cx, 0.0, self.fy, self.cy, 0.0, 0.0, 1.0)
    }

    /// K⁻¹ in closed form.
    pub fn k_inv(&self) -> Matrix3<f64> {
        Matrix3::new(
            1.0 / self.fx,
            0.0,
            -self.cx / self.fx,
            0.0,
            1.0 / self.fy,
            -self.cy / self.fy,
            0.0,
            0.0,
            1.0,
        )
    }

    /// True when every distortion coefficient is zero.
    pub fn is_pinhole(&self) -> bool {
        self.dist.iter().all(|&d| d == 0.0)
    }

    /// Applies the distortion to ideal normalized coordinates.
    pub fn distort_normalized(&self, p: Vector2<f64>) -> Vector2<f64> {
        let [k1, k2, p1, p2, k3] = self.dist;
        let (x, y) = (p.x, p.y);
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
        Vector2::new(
            x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
            y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y,
        )
    }

    /// Inverts the distortion: distorted normalized → ideal normalized coordinates.
    ///
    /// Newton's method on the 2×2 distortion map (converges to ~1e-15 in a handful of steps over
    /// the image of a typical lens); falls back to fixed-point iteration if the Jacobian is singular.
    pub fn undistort_normalized(&self, pd: Vector2<f64>) -> Vector2<f64> {
        if self.is_pinhole() {
            return pd;
        }
        let [k1, k2, p1, p2, k3] = self.dist;
        // Fixed-point initial guess (OpenCV style), then Newton refinement.
        let mut p = pd;
        for _ in 0..5 {
            let r2 = p.norm_squared();
            let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
            let dx = 2.0 * p1 * p.x * p.y + p2 * (r2 + 2.0 * p.x * p.x);
            let dy = p1 * (r2 + 2.0 * p.y * p.y) + 2.0 * p2 * p.x * p.y;
            p = Vector2::new((pd.x - dx) / radial, (pd.y - dy) / radial);
        }
        for _ in 0..20 {
            let (x, y) = (p.x, p.y);
            let r2 = x * x + y * y;
            let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
            let dradial = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2); // d radial / d r2
            let f = self.distort_normalized(p) - pd;
            // Jacobian of the distortion map.
            let j00 = radial + x * dradial * 2.0 * x + 2.0 * p1 * y + p2 * 6.0 * x;
            let j01 = x * dradial * 2.0 * y + 2.0 * p1 * x + p2 * 2.0 * y;
            let j10 = y * dradial * 2.0 * x + p1 * 2.0 * x + 2.0 * p2 * y;
            let j11 = radial + y * dradial * 2.0 * y + p1 * 6.0 * y + 2.0 * p2 * x;
            let det = j00 * j11 - j01 * j10;
            if det.abs() < 1e-300 || !det.is_finite() {
                break;
            }
            let step = Vector2::new(
                (j11 * f.x - j01 * f.y) / det,
                (-j10 * f.x + j00 * f.y) / det,
            );
            p -= step;
            if step.norm_squared() < 1e-32 {
                break;
            }
        }
        p
    }

    /// Pixel → ideal normalized coordinates (undistorted, K removed).
    pub fn pixel_to_normalized(&self, uv: Vector2<f64>) -> Vector2<f64> {
        let pd = Vector2::new((uv.x - self.cx) / self.fx, (uv.y - self.cy) / self.fy);
        self.undistort_normalized(pd)
    }

    /// Ideal normalized coordinates → pixel (distortion and K applied).
    pub fn normalized_to_pixel(&self, p: Vector2<f64>) -> Vector2<f64> {
        let d = self.distort_normalized(p);
        Vector2::new(self.fx * d.x + self.cx, self.fy * d.y + self.cy)
    }

    /// Projects a point in the camera optical frame; `None` when it is not in front (Z ≤ 0).
    pub fn project(&self, p_c: Vector3<f64>) -> Option<Vector2<f64>> {
        if p_c.z <= 0.0 || !p_c.iter().all(|v| v.is_finite()) {
            return None;
        }
        Some(self.normalized_to_pixel(Vector2::new(p_c.x / p_c.z, p_c.y / p_c.z)))
    }

    /// Pixel → ideal undistorted pixel (the pixel a distortion-free camera with the same K would see).
    pub fn undistort_pixel(&self, uv: Vector2<f64>) -> Vector2<f64> {
        let p = self.pixel_to_normalized(uv);
        Vector2::new(self.fx * p.x + self.cx, self.fy * p.y + self.cy)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distortion_round_trip_over_the_whole_image() {
        let cal = Calibration {
            dist: [0.016, 0.4792, 1e-3, -2e-3, 0.05],
            ..Calibration::thesis()
        };
        let mut worst: f64 = 0.0;
        for v in (0..480).step_by(4) {
            for u in (0..640).step_by(4) {
                let uv = Vector2::new(u as f64, v as f64);
                let n = cal.pixel_to_normalized(uv);
                let back = cal.normalized_to_pixel(n);
                worst = worst.max((back - uv).norm());
            }
        }
        assert!(worst < 1e-9, "worst round-trip error {worst} px");
    }

    #[test]
    fn k_inv_is_the_inverse() {
        let cal = Calibration::thesis();
        let err = (cal.k() * cal.k_inv() - Matrix3::identity()).norm();
        assert!(err < 1e-15, "{err}");
    }

    #[test]
    fn validate_rejects_bad_values() {
        let mut cal = Calibration::thesis();
        cal.fx = f64::NAN;
        assert!(matches!(cal.validate(), Err(SlamError::NonFinite(_))));
        cal.fx = -1.0;
        assert!(matches!(
            cal.validate(),
            Err(SlamError::InvalidParameter { .. })
        ));
    }
}
