//! Rectification look-up tables and bilinear resampling.
//!
//! For every pixel (u, v) of a rectified image the table stores the pixel of the *original,
//! distorted* image that sees the same ray: `ray = rotᵀ · k_new⁻¹ · (u, v, 1)`, then
//! `Calibration::normalized_to_pixel(ray.xy / ray.z)` (distortion applied, so undistortion and
//! rectification happen in a single resampling). Entries whose ray points backwards, whose source
//! falls outside the original image, or where the distortion polynomial is outside its invertible
//! range (checked by a round trip through `pixel_to_normalized`) are flagged invalid.

use nalgebra::{Matrix3, Rotation3, Vector2, Vector3};

use crate::camera::Calibration;
use crate::error::SlamError;
use crate::image::GrayImage;

/// Source pixel for every output pixel, row-major; invalid entries are flagged, never NaN.
#[derive(Debug, Clone, PartialEq)]
pub struct RemapTable {
    /// Output (rectified) width.
    pub width: usize,
    /// Output (rectified) height.
    pub height: usize,
    /// Width of the source image the table reads from.
    pub src_width: usize,
    /// Height of the source image the table reads from.
    pub src_height: usize,
    /// Source (x, y) per output pixel, `src[v * width + u]`; (0, 0) where invalid.
    pub src: Vec<[f32; 2]>,
    /// Whether the output pixel has a source inside the original image.
    pub valid: Vec<bool>,
}

impl RemapTable {
    /// Builds the table of a rectified camera with matrix `k_new` and rectifying rotation `rot`
    /// (original camera frame → rectified frame) for an original camera `cal`.
    pub fn build(
        width: usize,
        height: usize,
        k_new: &Matrix3<f64>,
        rot: &Rotation3<f64>,
        cal: &Calibration,
    ) -> RemapTable {
        let (f, cx, cy) = (k_new[(0, 0)], k_new[(0, 2)], k_new[(1, 2)]);
        let fy = k_new[(1, 1)];
        let back = rot.inverse();
        let mut src = vec![[0.0f32; 2]; width * height];
        let mut valid = vec![false; width * height];
        let (xmax, ymax) = (cal.width as f64 - 0.5, cal.height as f64 - 0.5);
        for v in 0..height {
            for u in 0..width {
                let ray_rect = Vector3::new((u as f64 - cx) / f, (v as f64 - cy) / fy, 1.0);
                let ray = back * ray_rect;
                if ray.z <= 1e-9 {
                    continue;
                }
                let n = Vector2::new(ray.x / ray.z, ray.y / ray.z);
                let p = cal.normalized_to_pixel(n);
                if !(p.x >= -0.5 && p.x <= xmax && p.y >= -0.5 && p.y <= ymax) {
                    continue;
                }
                // Reject folds of the distortion polynomial far outside the calibrated range.
                if (cal.pixel_to_normalized(p) - n).norm() > 1e-6 * (1.0 + n.norm()) {
                    continue;
                }
                let i = v * width + u;
                src[i] = [p.x as f32, p.y as f32];
                valid[i] = true;
            }
        }
        RemapTable {
            width,
            height,
            src_width: cal.width,
            src_height: cal.height,
            src,
            valid,
        }
    }

    /// Fraction of valid output pixels.
    pub fn valid_fraction(&self) -> f64 {
        self.valid.iter().filter(|&&v| v).count() as f64 / self.valid.len().max(1) as f64
    }
}

/// Resamples `src` through `table` with bilinear interpolation; invalid pixels become 0 (black).
/// Errors when the image size differs from the table's source size.
pub fn remap_bilinear(src: &GrayImage, table: &RemapTable) -> Result<GrayImage, SlamError> {
    if src.width() != table.src_width || src.height() != table.src_height {
        return Err(SlamError::InvalidParameter {
            name: "src",
            reason: format!(
                "image is {}x{} but the remap table reads a {}x{} image",
                src.width(),
                src.height(),
                table.src_width,
                table.src_height
            ),
        });
    }
    let n = table.width * table.height;
    if table.src.len() != n || table.valid.len() != n {
        return Err(SlamError::InvalidParameter {
            name: "table",
            reason: "src/valid lengths do not match width x height".into(),
        });
    }
    let mut data = vec![0u8; n];
    for (i, out) in data.iter_mut().enumerate() {
        if table.valid[i] {
            let [x, y] = table.src[i];
            let g = src.sample_bilinear(x as f64, y as f64);
            *out = (g + 0.5).clamp(0.0, 255.0) as u8;
        }
    }
    GrayImage::new(table.width, table.height, data)
}
