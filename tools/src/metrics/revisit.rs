//! Ground truth for loop closure: whether two camera views see the same place, judged from the
//! true camera poses (the SLAM never sees them), and the verdict on the loops a run closed.
//!
//! Two views overlap when their optical centres are within a distance and their optical axes
//! (camera z, forward) within an angle. Poses are camera-to-world (`w_T_c`), optical frame
//! x right, y down, z forward.
//!
//! A closed loop is *true* by its metric error: its measured relative pose (body motion from the
//! earlier keyframe to the current one, in the earlier body's frame) within
//! [`TRUE_LOOP_TRANSLATION_M`] and [`TRUE_LOOP_ROTATION_DEG`] of the true relative body pose,
//! `between(truth_i, truth_j)` from the ground-truth body poses of the same two frames. A loop
//! whose views merely overlap (within [`REVISIT_DISTANCE_M`] / [`REVISIT_ANGLE_DEG`]) is a
//! *revisit*: the place was right, the measurement may not be.

use nalgebra::{Isometry3, Matrix3, Vector3};
use serde::Serialize;

/// Two views are a *revisit* when their centres are within this distance, metres…
pub const REVISIT_DISTANCE_M: f64 = 1.0;
/// …and their optical axes within this angle, degrees.
pub const REVISIT_ANGLE_DEG: f64 = 30.0;
/// A closed loop is *true* when its measured relative pose is within this translation of the
/// true relative pose, metres…
pub const TRUE_LOOP_TRANSLATION_M: f64 = 0.05;
/// …and within this rotation, degrees.
pub const TRUE_LOOP_ROTATION_DEG: f64 = 2.0;

/// Whether views `a` and `b` (camera-to-world) have centres within `max_distance_m` and optical
/// axes within `max_angle_deg`.
pub fn views_overlap(
    a: &Isometry3<f64>,
    b: &Isometry3<f64>,
    max_distance_m: f64,
    max_angle_deg: f64,
) -> bool {
    let za = a.rotation * Vector3::z();
    let zb = b.rotation * Vector3::z();
    (a.translation.vector - b.translation.vector).norm() <= max_distance_m
        && za.dot(&zb).clamp(-1.0, 1.0).acos().to_degrees() <= max_angle_deg
}

/// SE(2) relative pose `a⁻¹ b` of (x, y, θ) poses (the convention of the loop measurement).
fn between(a: &Vector3<f64>, b: &Vector3<f64>) -> Vector3<f64> {
    let (s, c) = a.z.sin_cos();
    let d = b.xy() - a.xy();
    let dth = b.z - a.z;
    Vector3::new(
        c * d.x + s * d.y,
        -s * d.x + c * d.y,
        dth.sin().atan2(dth.cos()),
    )
}

/// One closed loop measured against ground truth.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LoopError {
    /// Frame of the earlier keyframe.
    pub match_frame: usize,
    /// Frame of the current keyframe.
    pub query_frame: usize,
    /// Translation error of the measured relative pose, metres (the position part of
    /// `true⁻¹ measured`).
    pub translation_m: f64,
    /// Its rotation error, degrees (absolute).
    pub rotation_deg: f64,
    /// Whether the two views overlap ([`REVISIT_DISTANCE_M`] / [`REVISIT_ANGLE_DEG`]).
    pub revisit: bool,
    /// The loop's NEES against its own covariance: eᵀ Σ⁻¹ e with e = measured − true motion
    /// (dx, dy, dθ; θ wrapped), χ²(3) when the covariance is honest. `None` without a
    /// covariance, or when it is not invertible.
    pub nees: Option<f64>,
    /// 1σ of the loop's position along its least certain direction (the root of the largest
    /// eigenvalue of the covariance's translation block), metres.
    pub sigma_translation_m: Option<f64>,
    /// 1σ of its heading, degrees.
    pub sigma_rotation_deg: Option<f64>,
}

/// A closed loop as the SLAM measured it, for [`judge_loops`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeasuredLoop {
    /// Frame of the earlier keyframe.
    pub match_frame: usize,
    /// Frame of the current keyframe.
    pub query_frame: usize,
    /// Measured body motion (dx, dy, dθ) from the earlier to the current frame, in the earlier
    /// body's frame.
    pub motion: Vector3<f64>,
    /// Its covariance, if the SLAM gives one.
    pub covariance: Option<Matrix3<f64>>,
}

/// The root of the largest eigenvalue of a symmetric 2×2 block (a, b; b, d).
fn sigma_major(a: f64, b: f64, d: f64) -> f64 {
    (0.5 * (a + d) + (0.25 * (a - d) * (a - d) + b * b).sqrt())
        .max(0.0)
        .sqrt()
}

impl LoopError {
    /// True by the metric error (within [`TRUE_LOOP_TRANSLATION_M`] and
    /// [`TRUE_LOOP_ROTATION_DEG`]).
    pub fn is_true(&self) -> bool {
        self.translation_m <= TRUE_LOOP_TRANSLATION_M && self.rotation_deg <= TRUE_LOOP_ROTATION_DEG
    }
}

/// The loops a run closed, judged against ground truth.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LoopVerdict {
    /// Loops closed.
    pub closed: usize,
    /// Of those, true by their metric error ([`LoopError::is_true`]).
    pub true_loops: usize,
    /// Of those, joining overlapping views (true or not).
    pub revisits: usize,
    /// Every loop's error, in the order given.
    pub errors: Vec<LoopError>,
}

/// Judges measured loops against the per-frame true body poses (x, y, θ) and camera poses. A
/// frame outside `truth` or `cameras` makes its loop false with infinite errors.
pub fn judge_loops(
    loops: impl IntoIterator<Item = MeasuredLoop>,
    truth: &[Vector3<f64>],
    cameras: &[Isometry3<f64>],
) -> LoopVerdict {
    let mut v = LoopVerdict::default();
    for l in loops {
        let (i, j, measured) = (l.match_frame, l.query_frame, l.motion);
        v.closed += 1;
        let true_motion = match (truth.get(i), truth.get(j)) {
            (Some(a), Some(b)) => Some(between(a, b)),
            _ => None,
        };
        let (translation_m, rotation_deg) = match true_motion {
            Some(t) => {
                let e = between(&t, &measured);
                (e.xy().norm(), e.z.abs().to_degrees())
            }
            None => (f64::INFINITY, f64::INFINITY),
        };
        let nees = match (true_motion, l.covariance) {
            (Some(t), Some(cov)) => {
                let mut e = measured - t;
                e.z = e.z.sin().atan2(e.z.cos());
                cov.try_inverse()
                    .map(|si| (e.transpose() * si * e)[0])
                    .filter(|d| d.is_finite())
            }
            _ => None,
        };
        let sigma_translation_m = l
            .covariance
            .map(|c| sigma_major(c[(0, 0)], 0.5 * (c[(0, 1)] + c[(1, 0)]), c[(1, 1)]));
        let sigma_rotation_deg = l.covariance.map(|c| c[(2, 2)].max(0.0).sqrt().to_degrees());
        let revisit = match (cameras.get(i), cameras.get(j)) {
            (Some(a), Some(b)) => views_overlap(a, b, REVISIT_DISTANCE_M, REVISIT_ANGLE_DEG),
            _ => false,
        };
        let e = LoopError {
            match_frame: i,
            query_frame: j,
            translation_m,
            rotation_deg,
            revisit,
            nees,
            sigma_translation_m,
            sigma_rotation_deg,
        };
        v.true_loops += usize::from(e.is_true());
        v.revisits += usize::from(revisit);
        v.errors.push(e);
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    /// A camera at (x, y) on the floor plane looking along heading `yaw_deg`.
    fn cam(x: f64, y: f64, yaw_deg: f64) -> Isometry3<f64> {
        // Optical z along the body's x axis, rotated by the yaw about world z.
        let base = UnitQuaternion::from_basis_unchecked(&[
            Vector3::new(0.0, -1.0, 0.0),
            Vector3::new(0.0, 0.0, -1.0),
            Vector3::new(1.0, 0.0, 0.0),
        ]);
        let yaw = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw_deg.to_radians());
        Isometry3::from_parts(Translation3::new(x, y, 0.3), yaw * base)
    }

    /// A loop from frame `i` to `j` measured as `motion`, without a covariance.
    fn ml(i: usize, j: usize, motion: Vector3<f64>) -> MeasuredLoop {
        MeasuredLoop {
            match_frame: i,
            query_frame: j,
            motion,
            covariance: None,
        }
    }

    #[test]
    fn a_loops_nees_is_its_error_against_its_own_covariance() {
        let truth = [Vector3::new(0.0, 0.0, 0.0), Vector3::new(0.3, 0.1, 0.2)];
        let cams = [cam(0.0, 0.0, 0.0), cam(0.3, 0.1, 0.2f64.to_degrees())];
        // σ = (2 cm, 1 cm, 0.5°), x and y correlated by 0.5; error (1 cm, −1 cm, 0.25°) on
        // the true motion (0.3, 0.1, 0.2) from the origin.
        let (sx, sy, st) = (0.02, 0.01, 0.5f64.to_radians());
        let rho = 0.5;
        let cov = Matrix3::new(
            sx * sx,
            rho * sx * sy,
            0.0,
            rho * sx * sy,
            sy * sy,
            0.0,
            0.0,
            0.0,
            st * st,
        );
        let e = Vector3::new(0.01, -0.01, 0.25f64.to_radians());
        let l = MeasuredLoop {
            covariance: Some(cov),
            ..ml(0, 1, truth[1] + e)
        };
        let v = judge_loops([l, ml(0, 1, truth[1])], &truth, &cams);
        // By hand: the 2×2 block's Mahalanobis (u² − 2ρuv + v²)/(1 − ρ²) with u = ex/sx = 0.5,
        // v = ey/sy = −1, plus (eθ/sθ)² = 0.25.
        let (u, w) = (0.5, -1.0);
        let want = (u * u - 2.0 * rho * u * w + w * w) / (1.0 - rho * rho) + 0.25;
        let got = v.errors[0].nees.expect("covariance given");
        assert!((got - want).abs() < 1e-9, "{got} vs {want}");
        // The major axis of the position block: eigenvalues of [[4, 1], [1, 1]]·1e-4.
        let lam = (2.5 + (2.25f64 + 1.0).sqrt()) * 1e-4;
        let sig = v.errors[0].sigma_translation_m.expect("covariance given");
        assert!((sig - lam.sqrt()).abs() < 1e-12, "{sig}");
        let sr = v.errors[0].sigma_rotation_deg.expect("covariance given");
        assert!((sr - 0.5).abs() < 1e-12, "{sr}");
        // Without a covariance there is no NEES, and a singular one gives none either.
        assert_eq!(v.errors[1].nees, None);
        let singular = MeasuredLoop {
            covariance: Some(Matrix3::zeros()),
            ..ml(0, 1, truth[1] + e)
        };
        assert_eq!(judge_loops([singular], &truth, &cams).errors[0].nees, None);
    }

    #[test]
    fn overlap_is_judged_by_distance_and_axis_angle() {
        let a = cam(0.0, 0.0, 0.0);
        assert!(views_overlap(&a, &cam(0.99, 0.0, 29.9), 1.0, 30.0));
        assert!(!views_overlap(&a, &cam(1.01, 0.0, 0.0), 1.0, 30.0));
        assert!(!views_overlap(&a, &cam(0.0, 0.0, 30.1), 1.0, 30.0));
        assert!(!views_overlap(&a, &cam(0.0, 0.0, 180.0), 1.0, 30.0));
    }

    #[test]
    fn loops_are_true_by_their_metric_error() {
        let cams = vec![cam(0.0, 0.0, 0.0), cam(5.0, 0.0, 0.0), cam(0.2, 0.1, 10.0)];
        let truth = vec![
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(5.0, 0.0, 0.0),
            Vector3::new(0.2, 0.1, 10f64.to_radians()),
        ];
        let exact = Vector3::new(0.2, 0.1, 10f64.to_radians());
        let v = judge_loops(
            [
                ml(0, 2, exact),
                // 4.9 cm and 1.9° off: true; 5.1 cm or 2.1° off: a revisit, not true.
                ml(0, 2, exact + Vector3::new(0.049, 0.0, 1.9f64.to_radians())),
                ml(0, 2, exact + Vector3::new(0.0, 0.051, 0.0)),
                ml(0, 2, exact + Vector3::new(0.0, 0.0, 2.1f64.to_radians())),
                // The right motion between views of different places is still exact.
                ml(0, 1, Vector3::new(5.0, 0.0, 0.0)),
                ml(1, 7, exact),
            ],
            &truth,
            &cams,
        );
        assert_eq!((v.closed, v.true_loops, v.revisits), (6, 3, 4));
        let t: Vec<bool> = v.errors.iter().map(LoopError::is_true).collect();
        assert_eq!(t, [true, true, false, false, true, false]);
        assert!(v.errors[0].translation_m < 1e-15 && v.errors[0].rotation_deg < 1e-12);
        // The translation error is measured in the true relative frame (its norm as offset).
        assert!((v.errors[1].translation_m - 0.049).abs() < 1e-12);
        assert!((v.errors[3].rotation_deg - 2.1).abs() < 1e-9);
        assert!(v.errors[5].translation_m.is_infinite() && !v.errors[5].revisit);
    }

    #[test]
    fn loop_error_is_the_offset_in_the_true_relative_frame() {
        // Truth (1, 2, 30°) → (1.5, 2.7, 50°); the measured motion is the true one composed with
        // e = (3 cm, −2 cm, 1.5°) (both by nalgebra isometries, not `between`): its error is ‖e‖.
        let iso = |x: f64, y: f64, deg: f64| {
            Isometry3::from_parts(
                Translation3::new(x, y, 0.0),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), deg.to_radians()),
            )
        };
        let (a, b) = (iso(1.0, 2.0, 30.0), iso(1.5, 2.7, 50.0));
        let m = a.inverse() * b * iso(0.03, -0.02, 1.5);
        let measured = Vector3::new(
            m.translation.x,
            m.translation.y,
            m.rotation.euler_angles().2,
        );
        let truth = [
            Vector3::new(1.0, 2.0, 30f64.to_radians()),
            Vector3::new(1.5, 2.7, 50f64.to_radians()),
        ];
        let cams = [cam(1.0, 2.0, 30.0), cam(1.5, 2.7, 50.0)];
        let v = judge_loops([ml(0, 1, measured)], &truth, &cams);
        let e = v.errors[0];
        assert!((e.translation_m - 0.0013f64.sqrt()).abs() < 1e-12, "{e:?}");
        assert!((e.rotation_deg - 1.5).abs() < 1e-9, "{e:?}");
        assert!(e.revisit && e.is_true());
        assert_eq!((v.closed, v.true_loops, v.revisits), (1, 1, 1));
    }
}
