//! The simulator's own camera: pinhole projection with Brown–Conrady distortion (thesis §4.2,
//! Eq 4.25–4.27 for the pinhole, Eq 4.58–4.60 for the radial distortion, extended to OpenCV's
//! five-coefficient model k1 k2 p1 p2 k3 exactly as `cv2.projectPoints`).
//!
//! Frames: the optical frame has x right, y down, z forward. Pixel centres sit at integer
//! coordinates (OpenCV convention), so pixel (i, j) covers u ∈ [i − ½, i + ½], v ∈ [j − ½, j + ½].
//! The body frame has x forward, y left, z up; [`camera_pose_in_world`] gives w_T_c, the
//! isometry mapping optical-frame points into the world.
//!
//! The renderer works backwards, from pixels to rays: [`CameraModel::undistort_normalized`]
//! inverts the distortion with Newton's method (residual < 1e-12 in normalized coordinates), and
//! [`CameraModel::ray_table`] precomputes unit viewing rays for every pixel and supersample.

use crate::spec::camera::{CameraSpec, MountSpec};
use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector2, Vector3};
use rayon::prelude::*;

/// Invalid camera parameters.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CameraModelError {
    /// Width or height is zero.
    #[error("image size must be positive, got {width}x{height}")]
    BadSize {
        /// Width, pixels.
        width: u32,
        /// Height, pixels.
        height: u32,
    },
    /// Focal lengths must be finite and positive, the principal point and distortion finite.
    #[error("invalid intrinsics: {0}")]
    BadIntrinsics(String),
    /// Supersampling must be 1–8 per axis.
    #[error("supersample must be in 1..=8, got {0}")]
    BadSupersample(u32),
}

/// Pinhole + Brown–Conrady camera (OpenCV convention).
#[derive(Debug, Clone, PartialEq)]
pub struct CameraModel {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Focal length x, pixels.
    pub fx: f64,
    /// Focal length y, pixels.
    pub fy: f64,
    /// Principal point x, pixels.
    pub cx: f64,
    /// Principal point y, pixels.
    pub cy: f64,
    /// Distortion coefficients `[k1, k2, p1, p2, k3]` (OpenCV order).
    pub dist: [f64; 5],
}

/// Unit viewing rays (optical frame, f32) for every pixel and every supersample.
#[derive(Debug, Clone)]
pub struct RayTable {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Supersamples per axis.
    pub supersample: u32,
    /// Rays of the supersamples: index `((j·width + i)·S + sy)·S + sx` for pixel (i, j) and
    /// subsample (sx, sy) at u = i − ½ + (sx + ½)/S, v = j − ½ + (sy + ½)/S. `[0, 0, 0]` marks a
    /// pixel where the distortion could not be inverted (rendered as background).
    pub samples: Vec<[f32; 3]>,
    /// Ray through each pixel centre (u = i, v = j), index `j·width + i`; used for depth.
    pub centres: Vec<[f32; 3]>,
}

impl CameraModel {
    /// Builds the model from the scenario's camera section, validating it.
    pub fn from_spec(spec: &CameraSpec) -> Result<Self, CameraModelError> {
        if spec.width == 0 || spec.height == 0 {
            return Err(CameraModelError::BadSize {
                width: spec.width,
                height: spec.height,
            });
        }
        let ok_f = |f: f64| f.is_finite() && f > 0.0;
        if !ok_f(spec.fx) || !ok_f(spec.fy) {
            return Err(CameraModelError::BadIntrinsics(format!(
                "fx = {}, fy = {}",
                spec.fx, spec.fy
            )));
        }
        let dist = [spec.k1, spec.k2, spec.p1, spec.p2, spec.k3];
        if !spec.cx.is_finite() || !spec.cy.is_finite() || dist.iter().any(|d| !d.is_finite()) {
            return Err(CameraModelError::BadIntrinsics(
                "principal point and distortion must be finite".into(),
            ));
        }
        Ok(CameraModel {
            width: spec.width,
            height: spec.height,
            fx: spec.fx,
            fy: spec.fy,
            cx: spec.cx,
            cy: spec.cy,
            dist,
        })
    }

    /// Applies the distortion to normalized coordinates (x', y') → (x'', y'').
    pub fn distort_normalized(&self, x: f64, y: f64) -> (f64, f64) {
        let [k1, k2, p1, p2, k3] = self.dist;
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
        let xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
        let yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
        (xd, yd)
    }

    /// Jacobian of [`Self::distort_normalized`] with respect to (x', y').
    fn distort_jacobian(&self, x: f64, y: f64) -> [[f64; 2]; 2] {
        let [k1, k2, p1, p2, k3] = self.dist;
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
        let dr = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2);
        [
            [
                radial + 2.0 * x * x * dr + 2.0 * p1 * y + 6.0 * p2 * x,
                2.0 * x * y * dr + 2.0 * p1 * x + 2.0 * p2 * y,
            ],
            [
                2.0 * x * y * dr + 2.0 * p1 * x + 2.0 * p2 * y,
                radial + 2.0 * y * y * dr + 6.0 * p1 * y + 2.0 * p2 * x,
            ],
        ]
    }

    /// Inverts the distortion: finds (x', y') with distort(x', y') = (xd, yd) by Newton's method,
    /// converged to a residual below 1e-12. `None` if it does not converge or lands where the
    /// distortion folds over (non-positive Jacobian determinant).
    pub fn undistort_normalized(&self, xd: f64, yd: f64) -> Option<(f64, f64)> {
        if !xd.is_finite() || !yd.is_finite() {
            return None;
        }
        let (mut x, mut y) = (xd, yd);
        for _ in 0..100 {
            let (fx, fy) = self.distort_normalized(x, y);
            let (ex, ey) = (fx - xd, fy - yd);
            let j = self.distort_jacobian(x, y);
            let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
            let res = ex.abs().max(ey.abs());
            if res < 1e-12 {
                // One more Newton step polishes to machine precision.
                if det > 0.0 {
                    let dx = (j[1][1] * ex - j[0][1] * ey) / det;
                    let dy = (-j[1][0] * ex + j[0][0] * ey) / det;
                    return Some((x - dx, y - dy));
                }
                return None;
            }
            if !det.is_finite() || det <= 1e-12 {
                return None;
            }
            let dx = (j[1][1] * ex - j[0][1] * ey) / det;
            let dy = (-j[1][0] * ex + j[0][0] * ey) / det;
            x -= dx;
            y -= dy;
            if !x.is_finite() || !y.is_finite() || x.abs() > 1e3 || y.abs() > 1e3 {
                return None;
            }
        }
        None
    }

    /// Projects an optical-frame point to pixel coordinates exactly as `cv2.projectPoints`
    /// (with identity rvec and zero tvec). `None` for points not strictly in front (z ≤ 0).
    pub fn project(&self, p_c: &Vector3<f64>) -> Option<Vector2<f64>> {
        if p_c.z.is_nan() || p_c.z <= 0.0 {
            return None;
        }
        let (xd, yd) = self.distort_normalized(p_c.x / p_c.z, p_c.y / p_c.z);
        Some(Vector2::new(self.fx * xd + self.cx, self.fy * yd + self.cy))
    }

    /// Distorted normalized coordinates of a pixel: ((u − cx)/fx, (v − cy)/fy).
    pub fn pixel_to_distorted(&self, u: f64, v: f64) -> (f64, f64) {
        ((u - self.cx) / self.fx, (v - self.cy) / self.fy)
    }

    /// Unit viewing ray in the optical frame through pixel (u, v); `None` where the distortion
    /// cannot be inverted.
    pub fn unproject(&self, u: f64, v: f64) -> Option<Vector3<f64>> {
        let (xd, yd) = self.pixel_to_distorted(u, v);
        let (x, y) = self.undistort_normalized(xd, yd)?;
        Some(Vector3::new(x, y, 1.0).normalize())
    }

    /// Precomputes the unit rays of all pixels and `supersample`² subsamples per pixel.
    pub fn ray_table(&self, supersample: u32) -> Result<RayTable, CameraModelError> {
        if !(1..=8).contains(&supersample) {
            return Err(CameraModelError::BadSupersample(supersample));
        }
        let (w, h, s) = (
            self.width as usize,
            self.height as usize,
            supersample as usize,
        );
        let to_f32 = |r: Option<Vector3<f64>>| match r {
            Some(r) => [r.x as f32, r.y as f32, r.z as f32],
            None => [0.0; 3],
        };
        let mut samples = vec![[0.0f32; 3]; w * h * s * s];
        let mut centres = vec![[0.0f32; 3]; w * h];
        samples
            .par_chunks_mut(w * s * s)
            .zip(centres.par_chunks_mut(w))
            .enumerate()
            .for_each(|(j, (srow, crow))| {
                for i in 0..w {
                    crow[i] = to_f32(self.unproject(i as f64, j as f64));
                    for sy in 0..s {
                        let v = j as f64 - 0.5 + (sy as f64 + 0.5) / s as f64;
                        for sx in 0..s {
                            let u = i as f64 - 0.5 + (sx as f64 + 0.5) / s as f64;
                            srow[(i * s + sy) * s + sx] = to_f32(self.unproject(u, v));
                        }
                    }
                }
            });
        Ok(RayTable {
            width: self.width,
            height: self.height,
            supersample,
            samples,
            centres,
        })
    }
}

/// Rotation taking optical-frame axes (x right, y down, z forward) to body axes
/// (x forward, y left, z up) for a camera looking along body x.
pub fn body_r_optical() -> Matrix3<f64> {
    Matrix3::new(0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 0.0, -1.0, 0.0)
}

/// w_T_c: the camera pose in the world for a robot body at (x_m, y_m) with heading `theta_rad`
/// and the camera mounted as `mount` (yaw left positive, pitch down positive). Maps optical-frame
/// points to world points.
pub fn camera_pose_in_world(
    x_m: f64,
    y_m: f64,
    theta_rad: f64,
    mount: &MountSpec,
) -> Isometry3<f64> {
    let rz_body = Rotation3::from_axis_angle(&Vector3::z_axis(), theta_rad);
    let rz_mount = Rotation3::from_axis_angle(&Vector3::z_axis(), mount.yaw_deg.to_radians());
    let ry_mount = Rotation3::from_axis_angle(&Vector3::y_axis(), mount.pitch_deg.to_radians());
    let b_r_o = Rotation3::from_matrix_unchecked(body_r_optical());
    let w_r_c = rz_body * rz_mount * ry_mount * b_r_o;
    let w_p_c =
        Vector3::new(x_m, y_m, 0.0) + rz_body * Vector3::new(mount.x_m, mount.y_m, mount.z_m);
    Isometry3::from_parts(
        Translation3::from(w_p_c),
        UnitQuaternion::from_rotation_matrix(&w_r_c),
    )
}

/// Like [`camera_pose_in_world`] for a body tilted by `roll_rad` (about body x, left side up) and
/// `pitch_rad` (about body y, nose down) about the axle midpoint, raised by `dz_m`:
/// w_R_c = Rz(θ)·Ry(pitch)·Rx(roll)·Rz(mount yaw)·Ry(mount pitch)·b_R_o.
pub fn camera_pose_with_attitude(
    x_m: f64,
    y_m: f64,
    theta_rad: f64,
    (roll_rad, pitch_rad, dz_m): (f64, f64, f64),
    mount: &MountSpec,
) -> Isometry3<f64> {
    let w_r_b = Rotation3::from_axis_angle(&Vector3::z_axis(), theta_rad)
        * Rotation3::from_axis_angle(&Vector3::y_axis(), pitch_rad)
        * Rotation3::from_axis_angle(&Vector3::x_axis(), roll_rad);
    let rz_mount = Rotation3::from_axis_angle(&Vector3::z_axis(), mount.yaw_deg.to_radians());
    let ry_mount = Rotation3::from_axis_angle(&Vector3::y_axis(), mount.pitch_deg.to_radians());
    let b_r_o = Rotation3::from_matrix_unchecked(body_r_optical());
    let w_r_c = w_r_b * rz_mount * ry_mount * b_r_o;
    let w_p_c =
        Vector3::new(x_m, y_m, dz_m) + w_r_b * Vector3::new(mount.x_m, mount.y_m, mount.z_m);
    Isometry3::from_parts(
        Translation3::from(w_p_c),
        UnitQuaternion::from_rotation_matrix(&w_r_c),
    )
}
