//! Camera calibration from views of a planar checkerboard (thesis §4.2 and §5.3): Zhang's
//! closed form ([`zhang`]), linear radial distortion, then Levenberg–Marquardt over all
//! parameters ([`refine`]). The result is a [`crate::Calibration`] plus per-view and total RMS.
//!
//! Board frame: inner corners at (i·s, j·s, 0) for i < cols, j < rows, square size s (metres);
//! corner (i, j) is observation index j·cols + i. Pixel coordinates are those of the (distorted)
//! image, origin at the centre of the top-left pixel.

/// Checkerboard corner detection: Harris, not FAST (§5.3).
pub mod detect;
/// Ordering corner candidates into the board's grid of inner corners (§5.3).
pub mod grid;
/// Board-to-image homography by the normalized DLT (§4.2, Eq 4.29–4.34).
pub mod homography;
/// Levenberg–Marquardt refinement of every calibration parameter on the reprojection error (§4.2).
pub mod refine;
/// Zhang's closed-form calibration from planar views (§4.2, Eq 4.28–4.57).
pub mod zhang;

use nalgebra::Vector2;
use thiserror::Error;

use crate::camera::Calibration;
pub use refine::DistortionModel;
use refine::{refine, CameraParams};
use zhang::{
    check_rotation_diversity, homographies, intrinsics_from_homographies, pose_from_homography,
    radial_least_squares,
};
pub use zhang::{BoardPose, Intrinsics};

/// Why a calibration could not be computed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CalibError {
    /// Fewer views than the closed form needs.
    #[error("too few views: {0} given, at least 3 needed")]
    TooFewViews(usize),
    /// The views do not determine the parameters.
    #[error("degenerate views: {0}")]
    Degenerate(String),
    /// Malformed input.
    #[error("invalid input: {0}")]
    Input(String),
    /// A numerical step failed.
    #[error("numerical failure: {0}")]
    Numerical(String),
}

/// The checkerboard's geometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pattern {
    /// Inner corners per row.
    pub cols: usize,
    /// Inner corners per column.
    pub rows: usize,
    /// Square size, metres.
    pub square_m: f64,
}

impl Pattern {
    /// Board coordinates of the inner corners, row-major.
    pub fn board_points(&self) -> Vec<Vector2<f64>> {
        (0..self.rows)
            .flat_map(|j| {
                (0..self.cols)
                    .map(move |i| Vector2::new(i as f64 * self.square_m, j as f64 * self.square_m))
            })
            .collect()
    }
}

/// A finished calibration.
#[derive(Debug, Clone)]
pub struct CalibrationResult {
    /// The estimated camera.
    pub calibration: Calibration,
    /// The closed-form (Zhang) intrinsics before refinement.
    pub initial: Intrinsics,
    /// Board pose per view.
    pub poses: Vec<BoardPose>,
    /// RMS reprojection error per view, pixels.
    pub view_rms_px: Vec<f64>,
    /// RMS reprojection error over all corners, pixels.
    pub rms_px: f64,
    /// Levenberg–Marquardt iterations.
    pub iterations: usize,
}

/// True when every board faces the camera within 3° (its normal along the optical axis).
fn fronto_parallel(poses: &[BoardPose]) -> bool {
    poses
        .iter()
        .all(|p| (p.r * nalgebra::Vector3::z()).z.abs() > 3f64.to_radians().cos())
}

/// Calibrates from the corner observations of several views (each in board-point order).
pub fn calibrate(
    pattern: &Pattern,
    views: &[Vec<Vector2<f64>>],
    width: usize,
    height: usize,
    model: DistortionModel,
) -> Result<CalibrationResult, CalibError> {
    if views.len() < 3 {
        return Err(CalibError::TooFewViews(views.len()));
    }
    if !(pattern.square_m > 0.0) || pattern.cols < 2 || pattern.rows < 2 {
        return Err(CalibError::Input(
            "pattern needs at least 2×2 inner corners and a positive square size".into(),
        ));
    }
    let board = pattern.board_points();
    for (i, v) in views.iter().enumerate() {
        if v.len() != board.len() {
            return Err(CalibError::Input(format!(
                "view {i} has {} corners, the pattern {}",
                v.len(),
                board.len()
            )));
        }
    }
    let hs = homographies(&board, views)?;
    let k0 = intrinsics_from_homographies(&hs, width, height)?;
    let poses: Vec<BoardPose> = hs
        .iter()
        .map(|h| pose_from_homography(h, &k0))
        .collect::<Result<_, _>>()?;
    let (k1, k2) = radial_least_squares(&k0, &poses, &board, views)?;
    let camera: CameraParams = [k0.fx, k0.fy, k0.cx, k0.cy, k1, k2, 0.0, 0.0, 0.0];
    let r = refine(camera, poses, &board, views, model, 200)?;
    // Judge the orientation diversity on the refined (accurate) board poses.
    check_rotation_diversity(&r.poses, 5.0).map_err(|e| match (e, fronto_parallel(&r.poses)) {
        (CalibError::Degenerate(_), true) => CalibError::Degenerate(
            "all views are parallel to the image plane: no perspective; tilt the board about both image axes".into(),
        ),
        (e, _) => e,
    })?;
    let [fx, fy, cx, cy, k1, k2, p1, p2, k3] = r.camera;
    let calibration = Calibration {
        width,
        height,
        fx,
        fy,
        cx,
        cy,
        dist: [k1, k2, p1, p2, k3],
    };
    calibration
        .validate()
        .map_err(|e| CalibError::Numerical(e.to_string()))?;
    Ok(CalibrationResult {
        calibration,
        initial: k0,
        poses: r.poses,
        view_rms_px: r.view_rms_px,
        rms_px: r.rms_px,
        iterations: r.iterations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Vector3};

    fn truth() -> Calibration {
        Calibration::thesis()
    }

    fn views_for(rotations: &[(f64, f64, f64)], pattern: &Pattern) -> Vec<Vec<Vector2<f64>>> {
        let cal = truth();
        let board = pattern.board_points();
        let (w, h) = (
            (pattern.cols - 1) as f64 * pattern.square_m,
            (pattern.rows - 1) as f64 * pattern.square_m,
        );
        rotations
            .iter()
            .enumerate()
            .map(|(k, &(rx, ry, rz))| {
                let r =
                    Rotation3::from_euler_angles(rx.to_radians(), ry.to_radians(), rz.to_radians());
                let dist = 0.34 + 0.03 * (k % 3) as f64;
                // Board centres spread over the image so that distortion is observed.
                let centre = Vector3::new(
                    0.05 * ((k % 3) as f64 - 1.0),
                    0.035 * (((k / 3) % 3) as f64 - 1.0),
                    dist,
                );
                let t = centre - r * Vector3::new(w / 2.0, h / 2.0, 0.0);
                board
                    .iter()
                    .map(|b| {
                        cal.project(r * Vector3::new(b.x, b.y, 0.0) + t)
                            .expect("in front")
                    })
                    .collect()
            })
            .collect()
    }

    const NINE: [(f64, f64, f64); 9] = [
        (20.0, 0.0, 0.0),
        (-20.0, 5.0, 3.0),
        (0.0, 25.0, -4.0),
        (5.0, -25.0, 2.0),
        (15.0, 15.0, 10.0),
        (-15.0, -15.0, -8.0),
        (25.0, -10.0, 0.0),
        (-10.0, 20.0, 5.0),
        (10.0, 10.0, -12.0),
    ];

    #[test]
    fn exact_corners_recover_the_camera_to_1e_6_relative() {
        let pattern = Pattern {
            cols: 9,
            rows: 6,
            square_m: 0.025,
        };
        let views = views_for(&NINE, &pattern);
        let res =
            calibrate(&pattern, &views, 640, 480, DistortionModel::default()).expect("calibrates");
        let (c, t) = (res.calibration, truth());
        for (name, e, g) in [
            ("fx", c.fx, t.fx),
            ("fy", c.fy, t.fy),
            ("cx", c.cx, t.cx),
            ("cy", c.cy, t.cy),
            ("k1", c.dist[0], t.dist[0]),
            ("k2", c.dist[1], t.dist[1]),
        ] {
            let rel = (e - g).abs() / g.abs().max(1e-12);
            assert!(rel < 1e-6, "{name}: {e} vs {g} (rel {rel:e})");
        }
        assert!(res.rms_px < 1e-6, "rms {}", res.rms_px);
    }

    #[test]
    fn too_few_views_is_an_error() {
        let pattern = Pattern {
            cols: 9,
            rows: 6,
            square_m: 0.025,
        };
        let views = views_for(&NINE[..2], &pattern);
        assert_eq!(
            calibrate(&pattern, &views, 640, 480, DistortionModel::default()).unwrap_err(),
            CalibError::TooFewViews(2)
        );
    }

    #[test]
    fn fronto_parallel_views_are_degenerate() {
        let pattern = Pattern {
            cols: 9,
            rows: 6,
            square_m: 0.025,
        };
        let views = views_for(
            &[
                (0.0, 0.0, 0.0),
                (0.0, 0.0, 20.0),
                (0.0, 0.0, -15.0),
                (0.0, 0.0, 40.0),
            ],
            &pattern,
        );
        match calibrate(&pattern, &views, 640, 480, DistortionModel::default()) {
            Err(CalibError::Degenerate(msg)) => {
                assert!(msg.contains("parallel to the image plane"), "{msg}")
            }
            other => panic!("expected degenerate, got {other:?}"),
        }
    }

    #[test]
    fn rotations_about_one_axis_only_are_degenerate() {
        let pattern = Pattern {
            cols: 9,
            rows: 6,
            square_m: 0.025,
        };
        let views = views_for(
            &[
                (20.0, 0.0, 0.0),
                (-20.0, 0.0, 0.0),
                (35.0, 0.0, 0.0),
                (-30.0, 0.0, 0.0),
            ],
            &pattern,
        );
        match calibrate(&pattern, &views, 640, 480, DistortionModel::default()) {
            Err(CalibError::Degenerate(msg)) => assert!(msg.contains("one axis"), "{msg}"),
            other => panic!("expected degenerate, got {other:?}"),
        }
    }

    #[test]
    fn noisy_corners_meet_the_tolerances() {
        use rand::SeedableRng;
        use rand_distr::{Distribution, Normal};
        let pattern = Pattern {
            cols: 9,
            rows: 6,
            square_m: 0.025,
        };
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let noise = Normal::new(0.0, 0.1).expect("σ");
        let views: Vec<Vec<Vector2<f64>>> = views_for(&NINE, &pattern)
            .into_iter()
            .map(|v| {
                v.into_iter()
                    .map(|p| p + Vector2::new(noise.sample(&mut rng), noise.sample(&mut rng)))
                    .collect()
            })
            .collect();
        let res =
            calibrate(&pattern, &views, 640, 480, DistortionModel::default()).expect("calibrates");
        let (c, t) = (res.calibration, truth());
        println!(
            "0.1 px noise: fx {:.3} fy {:.3} cx {:.3} cy {:.3} k1 {:.4} k2 {:.4} rms {:.4}",
            c.fx, c.fy, c.cx, c.cy, c.dist[0], c.dist[1], res.rms_px
        );
        assert!((c.fx / t.fx - 1.0).abs() < 1e-3 && (c.fy / t.fy - 1.0).abs() < 1e-3);
        assert!((c.cx - t.cx).abs() < 0.5 && (c.cy - t.cy).abs() < 0.5);
        assert!((c.dist[0] - t.dist[0]).abs() < 0.005 && (c.dist[1] - t.dist[1]).abs() < 0.05);
        // The RMS of a correct fit is the noise level (2 residuals per corner, 0.1 px each).
        assert!(
            (res.rms_px / (0.1 * 2f64.sqrt()) - 1.0).abs() < 0.15,
            "rms {}",
            res.rms_px
        );
    }
}
