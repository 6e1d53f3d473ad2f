//! Rectification of a calibrated two-camera rig, thesis §4.3.3, Eq 4.108–4.116 (the Trucco–Verri
//! construction).
//!
//! Input: both calibrations and the rig pose of camera 2 relative to camera 1, `X2 = R X1 + t`.
//! The rectified frame `R_rect = [r1; r2; r3]` (rows, expressed in camera-1 coordinates):
//! - `r1 = e1`, the unit baseline from camera 1 towards camera 2: `e1 = C2 / |C2|` with
//!   `C2 = -Rᵀ t` (Eq 4.108 — the thesis writes `t/|t|`; the sign is fixed here so that the
//!   rectified x axis points from the left camera to the right one and disparities are positive);
//! - `r2 = z × e1 / |z × e1| = (-e1y, e1x, 0) / sqrt(e1x² + e1y²)`, orthogonal to the new x axis
//!   and to the old optical axis `z = (0, 0, 1)` of camera 1 (Eq 4.109–4.110);
//! - `r3 = r1 × r2` (Eq 4.111).
//!
//! (If camera 2 is physically to the *left* of camera 1, the rectified x axis points left and the
//! rectified images come out rotated by 180°; swap the cameras to keep them upright.)
//!
//! Camera 1 is rotated by `r1_rect = R_rect` and camera 2 by `r2_rect = R_rect Rᵀ`; both then
//! share the orientation of the rectified frame and camera 2 sits at `(b, 0, 0)` in it, with
//! `b = |t|`. The pixel homographies of Eq 4.113–4.114 (`A R_rect A⁻¹`, `A R_rect R⁻¹ A⁻¹`) are
//! applied here point-wise on undistorted normalized rays, with the common new camera matrix
//! `k_new` on the output side, because lens distortion makes the original → rectified map
//! non-projective.
//!
//! Choice of `k_new` (documented policy "keep the whole field of view"): square pixels
//! (`fx = fy = f`), zero skew. The borders of both original images are undistorted, rotated into
//! the rectified frame and projected on the plane z = 1; `f` is the largest focal length for which
//! the bounding box of the union of the two regions fits in the output image (same size as the
//! left image), and the principal point centres that box. No source pixel is lost; rectified pixels
//! outside a camera's original image are flagged invalid in its [`RemapTable`] (black after
//! [`remap_bilinear`](super::remap_bilinear)).

use nalgebra::{Matrix3, Rotation3, Vector2, Vector3};

use super::remap::{remap_bilinear, RemapTable};
use crate::camera::Calibration;
use crate::error::SlamError;
use crate::image::GrayImage;

/// Which camera of the pair.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StereoSide {
    /// Camera 1, the reference (left) camera.
    Left,
    /// Camera 2, displaced along +x of the rectified frame.
    Right,
}

/// A rectified stereo rig: common intrinsics, baseline, per-camera rectifying rotations and the
/// look-up tables to resample the original (distorted) images.
#[derive(Debug, Clone)]
pub struct RectifiedRig {
    /// Common camera matrix of both rectified images (`fx = fy`, zero skew).
    pub k_new: Matrix3<f64>,
    /// Rectified image width, pixels (that of the left original).
    pub width: usize,
    /// Rectified image height, pixels.
    pub height: usize,
    /// Baseline b = |t| (metres for a calibrated rig; 1 for a rig from an essential matrix).
    pub baseline_m: f64,
    /// Rotation camera-1 frame → rectified frame (`X_rect = r1_rect · X1`).
    pub r1_rect: Rotation3<f64>,
    /// Rotation camera-2 frame → rectified frame of camera 2 (`X_rect2 = r2_rect · X2`).
    pub r2_rect: Rotation3<f64>,
    /// Calibration of the original left camera.
    pub cal_left: Calibration,
    /// Calibration of the original right camera.
    pub cal_right: Calibration,
    /// Source pixel in the original left image for every rectified left pixel.
    pub map_left: RemapTable,
    /// Source pixel in the original right image for every rectified right pixel.
    pub map_right: RemapTable,
}

impl RectifiedRig {
    /// The rectified focal length (pixels).
    pub fn focal_px(&self) -> f64 {
        self.k_new[(0, 0)]
    }

    /// Rectified pixel of an original (distorted) pixel of one camera; `None` when the ray points
    /// backwards in the rectified frame.
    pub fn rectify_point(&self, side: StereoSide, uv: Vector2<f64>) -> Option<Vector2<f64>> {
        let (cal, rot) = match side {
            StereoSide::Left => (&self.cal_left, &self.r1_rect),
            StereoSide::Right => (&self.cal_right, &self.r2_rect),
        };
        rectify_point(cal, rot, &self.k_new, uv)
    }

    /// Resamples an original (distorted) left/right image pair into the rectified pair
    /// (bilinear; pixels without a source are black). Errors when an image size differs from
    /// its calibration.
    pub fn rectify_images(
        &self,
        left: &GrayImage,
        right: &GrayImage,
    ) -> Result<(GrayImage, GrayImage), SlamError> {
        Ok((
            remap_bilinear(left, &self.map_left)?,
            remap_bilinear(right, &self.map_right)?,
        ))
    }

    /// A point in the left rectified camera frame expressed in the original camera-1 frame.
    pub fn rect_to_left(&self, p_rect: Vector3<f64>) -> Vector3<f64> {
        self.r1_rect.inverse() * p_rect
    }
}

/// Rectified pixel of the original pixel `uv` of a camera with calibration `cal` and rectifying
/// rotation `rot`, under the common camera matrix `k_new`. `None` for a backward ray or a
/// non-finite result.
pub fn rectify_point(
    cal: &Calibration,
    rot: &Rotation3<f64>,
    k_new: &Matrix3<f64>,
    uv: Vector2<f64>,
) -> Option<Vector2<f64>> {
    let n = cal.pixel_to_normalized(uv);
    let ray = rot * Vector3::new(n.x, n.y, 1.0);
    if ray.z <= 1e-12 {
        return None;
    }
    let h = k_new * (ray / ray.z);
    let out = Vector2::new(h.x, h.y);
    out.iter().all(|v| v.is_finite()).then_some(out)
}

/// The rectifying rotation of camera 1 (`R_rect`, Eq 4.108–4.112) for a rig `X2 = R X1 + t`,
/// together with the baseline length `|t|`.
pub fn rectifying_rotation(
    r: &Rotation3<f64>,
    t: &Vector3<f64>,
) -> Result<(Rotation3<f64>, f64), SlamError> {
    if !t.iter().chain(r.matrix().iter()).all(|v| v.is_finite()) {
        return Err(SlamError::NonFinite("rig pose"));
    }
    let b = t.norm();
    if b < 1e-12 {
        return Err(SlamError::Degenerate("zero baseline"));
    }
    let e1 = -(r.inverse() * t) / b;
    let n = (e1.x * e1.x + e1.y * e1.y).sqrt();
    if n < 1e-6 {
        return Err(SlamError::Degenerate(
            "baseline along the optical axis: rows cannot be made parallel",
        ));
    }
    let r2 = Vector3::new(-e1.y, e1.x, 0.0) / n;
    let r3 = e1.cross(&r2);
    let m = Matrix3::from_rows(&[e1.transpose(), r2.transpose(), r3.transpose()]);
    Ok((Rotation3::from_matrix_unchecked(m), b))
}

/// Rectifies a calibrated rig (`X2 = R X1 + t`, metres): builds `k_new`, the rotations and both
/// remap tables. Errors: invalid calibrations, zero baseline, baseline along the optical axis, a
/// field of view reaching 180° in the rectified frame.
pub fn rectify_rig(
    cal_left: &Calibration,
    cal_right: &Calibration,
    r: &Rotation3<f64>,
    t: &Vector3<f64>,
) -> Result<RectifiedRig, SlamError> {
    cal_left.validate()?;
    cal_right.validate()?;
    let (r_rect, baseline_m) = rectifying_rotation(r, t)?;
    let r1_rect = r_rect;
    let r2_rect = r_rect * r.inverse();
    let (width, height) = (cal_left.width, cal_left.height);
    if width < 2 || height < 2 {
        return Err(SlamError::ImageTooSmall {
            width,
            height,
            min: 2,
        });
    }
    let k_new = choose_k_new(
        &[(cal_left, &r1_rect), (cal_right, &r2_rect)],
        width,
        height,
    )?;
    let map_left = RemapTable::build(width, height, &k_new, &r1_rect, cal_left);
    let map_right = RemapTable::build(width, height, &k_new, &r2_rect, cal_right);
    Ok(RectifiedRig {
        k_new,
        width,
        height,
        baseline_m,
        r1_rect,
        r2_rect,
        cal_left: *cal_left,
        cal_right: *cal_right,
        map_left,
        map_right,
    })
}

/// The "keep the whole field of view" camera matrix (see the module docs).
fn choose_k_new(
    cams: &[(&Calibration, &Rotation3<f64>)],
    width: usize,
    height: usize,
) -> Result<Matrix3<f64>, SlamError> {
    const SAMPLES: usize = 64;
    let (mut xmin, mut xmax, mut ymin, mut ymax) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (cal, rot) in cams {
        let (w, h) = ((cal.width - 1) as f64, (cal.height - 1) as f64);
        for i in 0..=SAMPLES {
            let s = i as f64 / SAMPLES as f64;
            for uv in [(s * w, 0.0), (s * w, h), (0.0, s * h), (w, s * h)] {
                let n = cal.pixel_to_normalized(Vector2::new(uv.0, uv.1));
                let ray = *rot * Vector3::new(n.x, n.y, 1.0);
                if ray.z <= 1e-6 || !ray.iter().all(|v| v.is_finite()) {
                    return Err(SlamError::Degenerate(
                        "field of view reaches 180 degrees in the rectified frame",
                    ));
                }
                let (x, y) = (ray.x / ray.z, ray.y / ray.z);
                xmin = xmin.min(x);
                xmax = xmax.max(x);
                ymin = ymin.min(y);
                ymax = ymax.max(y);
            }
        }
    }
    let (wo, ho) = ((width - 1) as f64, (height - 1) as f64);
    let f = (wo / (xmax - xmin)).min(ho / (ymax - ymin));
    if !f.is_finite() || f <= 0.0 {
        return Err(SlamError::Degenerate("empty rectified field of view"));
    }
    let cx = -xmin * f + 0.5 * (wo - f * (xmax - xmin));
    let cy = -ymin * f + 0.5 * (ho - f * (ymax - ymin));
    Ok(Matrix3::new(f, 0.0, cx, 0.0, f, cy, 0.0, 0.0, 1.0))
}
