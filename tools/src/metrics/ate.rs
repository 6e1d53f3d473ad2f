//! Absolute trajectory error (ATE): after associating estimate and ground truth by time and
//! (optionally) aligning the estimate ([`super::align`]), the per-pose position error
//! `‖p_gt − (s R p_est + t)‖` and rotation error `∠(R_gtᵀ R R_est)`.

use super::align::{align_origin, align_points, AlignmentTransform};
use super::{associate, Alignment, ErrorStats, MetricsError, TimedPose};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// ATE result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AteResult {
    /// Alignment used.
    pub alignment: Alignment,
    /// The estimated alignment transform (identity for [`Alignment::None`]).
    pub transform: AlignmentTransform,
    /// Number of associated poses.
    pub n: usize,
    /// Position error statistics (m).
    pub translation_m: ErrorStats,
    /// Rotation error statistics (rad).
    pub rotation_rad: ErrorStats,
    /// Per-pose position errors (m), in estimate order.
    pub errors_m: Vec<f64>,
}

/// ATE of `est` against `gt` with timestamp tolerance `max_dt_s` and the given alignment.
pub fn ate(
    est: &[TimedPose],
    gt: &[TimedPose],
    max_dt_s: f64,
    alignment: Alignment,
) -> Result<AteResult, MetricsError> {
    let pairs = associate(est, gt, max_dt_s)?;
    if pairs.is_empty() {
        return Err(MetricsError::TooFewPoses { got: 0, needed: 1 });
    }
    let mut src = Vec::with_capacity(pairs.len());
    let mut dst = Vec::with_capacity(pairs.len());
    let mut isos = Vec::with_capacity(pairs.len());
    for &(i, j) in &pairs {
        let e = est[i].isometry()?;
        let g = gt[j].isometry()?;
        src.push(e.translation.vector);
        dst.push(g.translation.vector);
        isos.push((e, g));
    }
    let transform = match (alignment, isos.first()) {
        (Alignment::Origin, Some((e0, g0))) => align_origin(e0, g0),
        _ => align_points(&src, &dst, alignment)?,
    };
    let mut errors_m = Vec::with_capacity(pairs.len());
    let mut rot = Vec::with_capacity(pairs.len());
    for (e, g) in &isos {
        let a = transform.apply_pose(e);
        let d: Vector3<f64> = g.translation.vector - a.translation.vector;
        errors_m.push(d.norm());
        rot.push(g.rotation.angle_to(&a.rotation));
    }
    Ok(AteResult {
        alignment,
        transform,
        n: pairs.len(),
        translation_m: ErrorStats::of(&errors_m),
        rotation_rad: ErrorStats::of(&rot),
        errors_m,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Isometry3, Rotation3, Translation3, UnitQuaternion};

    fn square_path() -> Vec<TimedPose> {
        // Planar wobbling path with some height so SE(3) is well determined.
        (0..50)
            .map(|i| {
                let t = i as f64 * 0.1;
                let iso = Isometry3::from_parts(
                    Translation3::new(t.cos() + 0.3 * t, (1.3 * t).sin(), 0.1 * (2.0 * t).sin()),
                    UnitQuaternion::from_euler_angles(0.05 * t.sin(), 0.02 * t, 0.4 * t),
                );
                TimedPose::from_isometry(t, &iso)
            })
            .collect()
    }

    #[test]
    fn rigidly_moved_trajectory_has_zero_aligned_ate() {
        let est = square_path();
        let r = UnitQuaternion::from_euler_angles(0.2, -0.1, 1.2);
        let t = Vector3::new(3.0, -1.0, 0.5);
        let a = Isometry3::from_parts(Translation3::from(t), r);
        let gt: Vec<_> = est
            .iter()
            .map(|p| TimedPose::from_isometry(p.t_s, &(a * p.isometry().unwrap())))
            .collect();
        for al in [Alignment::Se3, Alignment::Sim3] {
            let res = ate(&est, &gt, 1e-9, al).unwrap();
            assert_eq!(res.alignment, al);
            assert_eq!(res.n, 50);
            assert!(
                res.translation_m.rmse < 1e-12,
                "{al:?} {}",
                res.translation_m.rmse
            );
            assert!(res.rotation_rad.max < 1e-7); // angle_to ~ sqrt(eps) resolution
            assert!(
                (res.transform.rotation() - r.to_rotation_matrix().matrix())
                    .abs()
                    .max()
                    < 1e-12
            );
            assert!((res.transform.translation() - t).abs().max() < 1e-12);
            assert!((res.transform.scale - 1.0).abs() < 1e-12);
        }
        // Unaligned ATE is large.
        assert!(
            ate(&est, &gt, 1e-9, Alignment::None)
                .unwrap()
                .translation_m
                .rmse
                > 1.0
        );
    }

    #[test]
    fn planar_se2_alignment_recovers_yaw_and_offset() {
        let est: Vec<_> = (0..30)
            .map(|i| {
                let s = i as f64 * 0.2;
                TimedPose::from_se2(s, s.cos() * 2.0, s.sin(), 0.3 * s)
            })
            .collect();
        let (phi, tx, ty) = (0.7f64, 1.0, -2.0);
        let gt: Vec<_> = est
            .iter()
            .map(|p| {
                let (s, c) = phi.sin_cos();
                TimedPose::from_se2(
                    p.t_s,
                    c * p.x - s * p.y + tx,
                    s * p.x + c * p.y + ty,
                    p.yaw().unwrap() + phi,
                )
            })
            .collect();
        let res = ate(&est, &gt, 0.0, Alignment::Se2).unwrap();
        assert!(res.translation_m.rmse < 1e-12);
        let rz = Rotation3::from_axis_angle(&Vector3::z_axis(), phi);
        assert!((res.transform.rotation() - rz.matrix()).abs().max() < 1e-12);
        assert!(
            (res.transform.translation() - Vector3::new(tx, ty, 0.0))
                .abs()
                .max()
                < 1e-12
        );
    }

    #[test]
    fn hand_computed_unaligned_and_translation_aligned() {
        // est: (0,0), (1,0), (2,0); gt: (0,0), (1,1), (2,0): errors 0, 1, 0.
        let est: Vec<_> = [(0.0, 0.0), (1.0, 0.0), (2.0, 0.0)]
            .iter()
            .enumerate()
            .map(|(i, &(x, y))| TimedPose::from_se2(i as f64, x, y, 0.0))
            .collect();
        let gt: Vec<_> = [(0.0, 0.0), (1.0, 1.0), (2.0, 0.0)]
            .iter()
            .enumerate()
            .map(|(i, &(x, y))| TimedPose::from_se2(i as f64, x, y, 0.0))
            .collect();
        let r = ate(&est, &gt, 0.0, Alignment::None).unwrap();
        assert!((r.translation_m.rmse - (1.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert!((r.translation_m.mean - 1.0 / 3.0).abs() < 1e-15);
        assert_eq!(r.translation_m.median, 0.0);
        assert_eq!(r.translation_m.max, 1.0);
        // SE(2): symmetric about x = 1, so φ = 0 and t = (0, 1/3): errors 1/3, 2/3, 1/3.
        let a = ate(&est, &gt, 0.0, Alignment::Se2).unwrap();
        assert!(
            (a.transform.translation() - Vector3::new(0.0, 1.0 / 3.0, 0.0))
                .abs()
                .max()
                < 1e-15
        );
        let expect = ((1.0 / 9.0 + 4.0 / 9.0 + 1.0 / 9.0) / 3.0f64).sqrt();
        assert!((a.translation_m.rmse - expect).abs() < 1e-15);
        // Heading error of 0.1 rad on every pose.
        let rot: Vec<_> = est
            .iter()
            .map(|p| TimedPose::from_se2(p.t_s, p.x, p.y, 0.1))
            .collect();
        let b = ate(&rot, &est, 0.0, Alignment::None).unwrap();
        assert!((b.rotation_rad.rmse - 0.1).abs() < 1e-12);
        assert!(ate(&est, &gt, 0.0, Alignment::Se3).is_err()); // collinear estimate
    }

    #[test]
    fn origin_alignment_uses_the_first_pose_pair() {
        // est (0, 0, 0°), (1, 0, 0°); truth (1, 1, 90°), (1, 2.5, 90°). T = G₀ E₀⁻¹ turns by 90°
        // and shifts by (1, 1): est₁ ↦ (1, 2), 0.5 m short of the truth; headings agree.
        let half_pi = std::f64::consts::FRAC_PI_2;
        let est = [
            TimedPose::from_se2(0.0, 0.0, 0.0, 0.0),
            TimedPose::from_se2(1.0, 1.0, 0.0, 0.0),
        ];
        let gt = [
            TimedPose::from_se2(0.0, 1.0, 1.0, half_pi),
            TimedPose::from_se2(1.0, 1.0, 2.5, half_pi),
        ];
        let r = ate(&est, &gt, 0.0, Alignment::Origin).unwrap();
        assert_eq!(
            (r.alignment, r.transform.alignment),
            (Alignment::Origin, Alignment::Origin)
        );
        assert!((r.transform.translation() - Vector3::new(1.0, 1.0, 0.0)).norm() < 1e-12);
        assert!(r.errors_m[0] < 1e-12);
        assert!((r.errors_m[1] - 0.5).abs() < 1e-12);
        assert!(r.rotation_rad.max < 1e-7);
    }
}
