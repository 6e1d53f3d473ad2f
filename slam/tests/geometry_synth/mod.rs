//! Synthetic two-view scenes with exact ground truth for the geometry tests and benchmarks.
//! Relative pose convention: X2 = R X1 + t (camera optical frames: x right, y down, z forward).
#![allow(dead_code)]

use nalgebra::{Matrix3, Rotation3, Unit, Vector2, Vector3};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use slam::Calibration;

/// A synthetic pair of views.
pub struct Scene {
    pub x1: Vec<Vector2<f64>>,
    pub x2: Vec<Vector2<f64>>,
    pub inlier: Vec<bool>,
    pub r: Matrix3<f64>,
    pub t: Vector3<f64>,
}

/// Where the 3-D points lie.
#[derive(Clone, Copy)]
pub enum Structure {
    /// Depth uniform in [z_min, z_max] along random pixel rays of view 1.
    Depths(f64, f64),
    /// On the plane nᵀX1 = d (camera-1 frame).
    Plane(Vector3<f64>, f64),
}

/// Rotation error (radians) between two rotations.
pub fn rot_err(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    let m = a * b.transpose();
    let c = (m.trace() - 1.0) * 0.5;
    let v = Vector3::new(
        m[(2, 1)] - m[(1, 2)],
        m[(0, 2)] - m[(2, 0)],
        m[(1, 0)] - m[(0, 1)],
    );
    (0.5 * v.norm()).atan2(c)
}

/// Angle (radians) between two directions.
pub fn dir_err(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let c = a.cross(b).norm().atan2(a.dot(b));
    c.abs()
}

/// Random rotation with angle uniform in [0, max_angle] about a random axis.
pub fn random_rotation(rng: &mut ChaCha8Rng, max_angle: f64) -> Matrix3<f64> {
    let axis = random_unit(rng);
    let ang = rng.random_range(0.0..max_angle);
    *Rotation3::from_axis_angle(&Unit::new_normalize(axis), ang).matrix()
}

/// Random unit vector.
pub fn random_unit(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    let n = Normal::new(0.0, 1.0).unwrap();
    loop {
        let v = Vector3::new(n.sample(rng), n.sample(rng), n.sample(rng));
        if v.norm() > 1e-3 {
            return v.normalize();
        }
    }
}

/// Ground-robot motion: forward `fwd_m` along the optical axis while yawing `yaw_rad` about the
/// camera's vertical (y) axis, on an arc. Returns (R, t) with X2 = R X1 + t.
pub fn robot_motion(fwd_m: f64, yaw_rad: f64) -> (Matrix3<f64>, Vector3<f64>) {
    let ry = *Rotation3::from_axis_angle(&Vector3::y_axis(), yaw_rad).matrix();
    // Camera-2 centre in camera-1 coordinates (chord of the arc).
    let c = Vector3::new(
        fwd_m * (0.5 * yaw_rad).sin(),
        0.0,
        fwd_m * (0.5 * yaw_rad).cos(),
    );
    let r = ry.transpose();
    (r, -(r * c))
}

/// Generic motion: random rotation up to `max_angle`, translation of length `baseline` in a
/// random direction.
pub fn generic_motion(
    rng: &mut ChaCha8Rng,
    max_angle: f64,
    baseline: f64,
) -> (Matrix3<f64>, Vector3<f64>) {
    (random_rotation(rng, max_angle), random_unit(rng) * baseline)
}

/// Builds a scene with `n` matches, Gaussian pixel noise and a fraction of outliers (random
/// pixels in view 2).
#[allow(clippy::too_many_arguments)]
pub fn make_scene(
    rng: &mut ChaCha8Rng,
    cal: &Calibration,
    r: Matrix3<f64>,
    t: Vector3<f64>,
    n: usize,
    noise_px: f64,
    outlier_frac: f64,
    structure: Structure,
) -> Scene {
    let (w, h) = (cal.width as f64, cal.height as f64);
    let noise = Normal::new(0.0, noise_px.max(1e-300)).unwrap();
    let mut s = Scene {
        x1: vec![],
        x2: vec![],
        inlier: vec![],
        r,
        t,
    };
    let n_out = (n as f64 * outlier_frac).round() as usize;
    let mut tries = 0;
    while s.x1.len() < n && tries < 1000 * n {
        tries += 1;
        let uv = Vector2::new(rng.random_range(0.0..w), rng.random_range(0.0..h));
        let m = cal.pixel_to_normalized(uv);
        let ray = Vector3::new(m.x, m.y, 1.0);
        let p1 = match structure {
            Structure::Depths(a, b) => ray * rng.random_range(a..b),
            Structure::Plane(nrm, d) => {
                let den = nrm.dot(&ray);
                if den.abs() < 1e-9 {
                    continue;
                }
                let z = d / den;
                if !(0.3..50.0).contains(&z) {
                    continue;
                }
                ray * z
            }
        };
        let p2 = r * p1 + t;
        let Some(uv2) = cal.project(p2) else { continue };
        if !(0.0..w).contains(&uv2.x) || !(0.0..h).contains(&uv2.y) {
            continue;
        }
        let outlier = s.x1.len() < n_out;
        let (a, b) = if noise_px > 0.0 {
            (
                uv + Vector2::new(noise.sample(rng), noise.sample(rng)),
                uv2 + Vector2::new(noise.sample(rng), noise.sample(rng)),
            )
        } else {
            (uv, uv2)
        };
        let b = if outlier {
            Vector2::new(rng.random_range(0.0..w), rng.random_range(0.0..h))
        } else {
            b
        };
        s.x1.push(a);
        s.x2.push(b);
        s.inlier.push(!outlier);
    }
    s
}

/// Median and maximum of a list.
pub fn median_max(v: &[f64]) -> (f64, f64) {
    let mut s = v.to_vec();
    s.sort_by(|a, b| a.total_cmp(b));
    (s[s.len() / 2], *s.last().unwrap())
}
