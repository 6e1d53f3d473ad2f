//! Relative pose error (RPE) over a fixed frame delta (Sturm et al., TUM RGB-D benchmark).
//!
//! For associated pose pairs `(P_i, Q_i)` (estimate, ground truth) and a delta `Δ` (in
//! associated frames), `E_i = (Q_i⁻¹ Q_{i+Δ})⁻¹ (P_i⁻¹ P_{i+Δ})`; the translational error is
//! `‖trans(E_i)‖` and the rotational error `∠(E_i)`. RPE is invariant to a rigid transform of the
//! whole estimate, so no alignment is applied ([`Alignment::None`]).

use super::{associate, Alignment, ErrorStats, MetricsError, TimedPose};
use serde::{Deserialize, Serialize};

/// RPE result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RpeResult {
    /// Alignment used (always [`Alignment::None`]).
    pub alignment: Alignment,
    /// Frame delta between the compared poses (associated frames).
    pub delta: usize,
    /// Number of pose pairs.
    pub n: usize,
    /// Translational error statistics (m).
    pub translation_m: ErrorStats,
    /// Rotational error statistics (rad).
    pub rotation_rad: ErrorStats,
}

/// RPE of `est` against `gt` over `delta` associated frames.
pub fn rpe(
    est: &[TimedPose],
    gt: &[TimedPose],
    max_dt_s: f64,
    delta: usize,
) -> Result<RpeResult, MetricsError> {
    if delta == 0 {
        return Err(MetricsError::InvalidParameter("delta must be ≥ 1".into()));
    }
    let pairs = associate(est, gt, max_dt_s)?;
    if pairs.len() <= delta {
        return Err(MetricsError::TooFewPoses {
            got: pairs.len(),
            needed: delta + 1,
        });
    }
    let poses = pairs
        .iter()
        .map(|&(i, j)| Ok((est[i].isometry()?, gt[j].isometry()?)))
        .collect::<Result<Vec<_>, MetricsError>>()?;
    let mut tr = Vec::with_capacity(poses.len() - delta);
    let mut rot = Vec::with_capacity(poses.len() - delta);
    for k in 0..poses.len() - delta {
        let (p0, q0) = &poses[k];
        let (p1, q1) = &poses[k + delta];
        let e = (q0.inverse() * q1).inverse() * (p0.inverse() * p1);
        tr.push(e.translation.vector.norm());
        rot.push(e.rotation.angle());
    }
    Ok(RpeResult {
        alignment: Alignment::None,
        delta,
        n: tr.len(),
        translation_m: ErrorStats::of(&tr),
        rotation_rad: ErrorStats::of(&rot),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

    /// Chains `n` steps of `step` from the identity.
    fn chain(n: usize, step: &Isometry3<f64>) -> Vec<TimedPose> {
        let mut p = Isometry3::identity();
        (0..n)
            .map(|i| {
                let out = TimedPose::from_isometry(i as f64, &p);
                p *= step;
                out
            })
            .collect()
    }

    #[test]
    fn constant_heading_bias_gives_analytic_rpe() {
        // gt: 1 m steps straight ahead; est: each step also turns by δ.
        // Δ = 1: E = Rz(δ) → 0 m, δ rad. Δ = 2: trans = (cos δ − 1, sin δ), ‖·‖ = 2 sin(δ/2), 2δ.
        let delta_rad = 0.05;
        let gt = chain(40, &Isometry3::translation(1.0, 0.0, 0.0));
        let step = Isometry3::from_parts(
            Translation3::new(1.0, 0.0, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), delta_rad),
        );
        let est = chain(40, &step);
        let r1 = rpe(&est, &gt, 0.0, 1).unwrap();
        assert_eq!((r1.n, r1.delta, r1.alignment), (39, 1, Alignment::None));
        assert!(r1.translation_m.rmse < 1e-12);
        assert!((r1.rotation_rad.rmse - delta_rad).abs() < 1e-12);
        let r2 = rpe(&est, &gt, 0.0, 2).unwrap();
        assert!((r2.translation_m.rmse - 2.0 * (delta_rad / 2.0).sin()).abs() < 1e-12);
        assert!((r2.rotation_rad.rmse - 2.0 * delta_rad).abs() < 1e-12);
    }

    #[test]
    fn constant_scale_bias_and_rigid_invariance() {
        // est steps 1.1 m vs 1 m: translational RPE over Δ frames = 0.1 Δ.
        let gt = chain(
            20,
            &Isometry3::from_parts(
                Translation3::new(1.0, 0.0, 0.0),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.3),
            ),
        );
        let est = chain(
            20,
            &Isometry3::from_parts(
                Translation3::new(1.1, 0.0, 0.0),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.3),
            ),
        );
        let r = rpe(&est, &gt, 0.0, 1).unwrap();
        assert!((r.translation_m.rmse - 0.1).abs() < 1e-12);
        assert!(r.rotation_rad.max < 1e-7);
        // Moving the whole estimate rigidly does not change RPE.
        let a = Isometry3::from_parts(
            Translation3::new(5.0, -3.0, 1.0),
            UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3),
        );
        let moved: Vec<_> = est
            .iter()
            .map(|p| TimedPose::from_isometry(p.t_s, &(a * p.isometry().unwrap())))
            .collect();
        let r3 = rpe(&moved, &gt, 0.0, 3).unwrap();
        let r3o = rpe(&est, &gt, 0.0, 3).unwrap();
        assert!((r3.translation_m.rmse - r3o.translation_m.rmse).abs() < 1e-12);
        // Over 3 steps turning 0.3 rad each the chord is sin(0.45)/sin(0.15) m per metre of step.
        assert!((r3.translation_m.rmse - 0.1 * 0.45f64.sin() / 0.15f64.sin()).abs() < 1e-12);
        assert!(rpe(&est, &gt, 0.0, 0).is_err());
        // Two associated poses, Δ = 5: Δ + 1 = 6 are needed.
        assert_eq!(
            rpe(&est[..2], &gt, 0.0, 5),
            Err(MetricsError::TooFewPoses { got: 2, needed: 6 })
        );
    }
}
