//! Corner RMSE (thesis Eq 5.3) and drift per metre travelled.
//!
//! The thesis measured the corners of the square path by hand and compared them with the
//! estimated positions at the corner times: `RMSE = √(Σ_t ‖x_t − x̂_t‖² / n)`. Here each corner
//! is a ground-truth position with a time; the estimate nearest in time (within a tolerance) is
//! used. Drift per metre is the final position error divided by the ground-truth path length.

use super::align::{align_points, AlignmentTransform};
use super::{associate, Alignment, MetricsError, TimedPose};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// A ground-truth corner: time and position.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Corner {
    /// Time at which the robot is at the corner (s).
    pub t_s: f64,
    /// Ground-truth world x (m).
    pub x: f64,
    /// Ground-truth world y (m).
    pub y: f64,
    /// Ground-truth world z (m).
    pub z: f64,
}

impl Corner {
    /// Ground-truth position.
    pub fn position(&self) -> Vector3<f64> {
        Vector3::new(self.x, self.y, self.z)
    }
}

/// Corner RMSE result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CornerResult {
    /// Alignment used (estimated from the corner pairs themselves).
    pub alignment: Alignment,
    /// The alignment transform applied to the estimate.
    pub transform: AlignmentTransform,
    /// RMSE over the corners (m), Eq 5.3.
    pub rmse_m: f64,
    /// Per-corner position errors (m).
    pub errors_m: Vec<f64>,
}

/// Corner RMSE of `est` at the given corners, each matched to the estimate nearest in time within
/// `max_dt_s`; an unmatched corner is an error.
pub fn corner_rmse(
    est: &[TimedPose],
    corners: &[Corner],
    max_dt_s: f64,
    alignment: Alignment,
) -> Result<CornerResult, MetricsError> {
    if corners.is_empty() {
        return Err(MetricsError::TooFewPoses { got: 0, needed: 1 });
    }
    let mut sorted: Vec<TimedPose> = est.to_vec();
    sorted.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
    let targets: Vec<TimedPose> = corners
        .iter()
        .map(|c| TimedPose {
            t_s: c.t_s,
            x: 0.0,
            y: 0.0,
            z: 0.0,
            qx: 0.0,
            qy: 0.0,
            qz: 0.0,
            qw: 1.0,
        })
        .collect();
    // corner (as "estimate" side) → nearest estimate pose.
    let pairs = associate(&targets, &sorted, max_dt_s)?;
    if pairs.len() != corners.len() {
        return Err(MetricsError::InvalidParameter(format!(
            "{} of {} corners have no estimate within {max_dt_s} s",
            corners.len() - pairs.len(),
            corners.len()
        )));
    }
    let src: Vec<Vector3<f64>> = pairs.iter().map(|&(_, j)| sorted[j].position()).collect();
    let dst: Vec<Vector3<f64>> = pairs.iter().map(|&(i, _)| corners[i].position()).collect();
    let transform = align_points(&src, &dst, alignment)?;
    let errors_m: Vec<f64> = src
        .iter()
        .zip(&dst)
        .map(|(s, d)| (d - transform.apply(s)).norm())
        .collect();
    Ok(CornerResult {
        alignment,
        transform,
        rmse_m: super::rms(&errors_m),
        errors_m,
    })
}

/// Drift per metre result.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DriftResult {
    /// Alignment used (always [`Alignment::None`]: estimate and truth share the start frame).
    pub alignment: Alignment,
    /// Position error at the last associated pose (m).
    pub final_error_m: f64,
    /// Ground-truth path length from the first to the last associated pose (m).
    pub path_length_m: f64,
    /// `final_error_m / path_length_m` (m per m).
    pub drift_ratio: f64,
}

/// Drift per metre travelled: final position error / ground-truth path length.
pub fn drift_per_metre(
    est: &[TimedPose],
    gt: &[TimedPose],
    max_dt_s: f64,
) -> Result<DriftResult, MetricsError> {
    let pairs = associate(est, gt, max_dt_s)?;
    if pairs.len() < 2 {
        return Err(MetricsError::TooFewPoses {
            got: pairs.len(),
            needed: 2,
        });
    }
    let first = pairs.iter().map(|p| p.1).min().unwrap_or(0);
    let &(ie, jg) = pairs.iter().max_by_key(|p| p.1).unwrap_or(&pairs[0]);
    let path_length_m: f64 = gt[first..=jg]
        .windows(2)
        .map(|w| (w[1].position() - w[0].position()).norm())
        .sum();
    if path_length_m <= 0.0 {
        return Err(MetricsError::Degenerate("ground truth does not move"));
    }
    let final_error_m = (est[ie].position() - gt[jg].position()).norm();
    Ok(DriftResult {
        alignment: Alignment::None,
        final_error_m,
        path_length_m,
        drift_ratio: final_error_m / path_length_m,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thesis_style_corner_rmse_by_hand() {
        // Four corners of a 1 m square; estimate off by (0.03, 0), (0, 0.04), (0, 0), (0.03, 0.04).
        let gt = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)];
        let off = [(0.03, 0.0), (0.0, 0.04), (0.0, 0.0), (0.03, 0.04)];
        let corners: Vec<Corner> = gt
            .iter()
            .enumerate()
            .map(|(i, &(x, y))| Corner {
                t_s: 10.0 * i as f64,
                x,
                y,
                z: 0.0,
            })
            .collect();
        let est: Vec<TimedPose> = gt
            .iter()
            .zip(off)
            .enumerate()
            .map(|(i, (&(x, y), (dx, dy)))| {
                TimedPose::from_se2(10.0 * i as f64 + 0.01, x + dx, y + dy, 0.0)
            })
            .collect();
        let r = corner_rmse(&est, &corners, 0.05, Alignment::None).unwrap();
        let expect = ((0.03f64.powi(2) + 0.04f64.powi(2) + 0.0 + 0.05f64.powi(2)) / 4.0).sqrt();
        assert!((r.rmse_m - expect).abs() < 1e-15);
        assert!((r.errors_m[3] - 0.05).abs() < 1e-15);
        assert_eq!(r.alignment, Alignment::None);
        assert!(corner_rmse(&est, &corners, 0.001, Alignment::None).is_err());
    }

    #[test]
    fn drift_ratio_by_hand() {
        let gt: Vec<_> = (0..=10)
            .map(|i| TimedPose::from_se2(i as f64, i as f64 * 0.5, 0.0, 0.0))
            .collect();
        let est: Vec<_> = (0..=10)
            .map(|i| TimedPose::from_se2(i as f64, i as f64 * 0.5, i as f64 * 0.01, 0.0))
            .collect();
        let d = drift_per_metre(&est, &gt, 0.0).unwrap();
        assert!((d.path_length_m - 5.0).abs() < 1e-12);
        assert!((d.final_error_m - 0.1).abs() < 1e-12);
        assert!((d.drift_ratio - 0.02).abs() < 1e-12);
        let still: Vec<_> = (0..3)
            .map(|i| TimedPose::from_se2(i as f64, 0.0, 0.0, 0.0))
            .collect();
        assert!(matches!(
            drift_per_metre(&still, &still, 0.0),
            Err(MetricsError::Degenerate(_))
        ));
        // Two associated poses are enough: 0.5 m of truth, 0.01 m off at the end.
        let two = drift_per_metre(&est[..2], &gt[..2], 0.0).unwrap();
        assert!((two.path_length_m - 0.5).abs() < 1e-15);
        assert!((two.drift_ratio - 0.02).abs() < 1e-15);
        // One is not, and none neither (an error, not a panic).
        assert_eq!(
            drift_per_metre(&est[..1], &gt, 0.0),
            Err(MetricsError::TooFewPoses { got: 1, needed: 2 })
        );
        assert_eq!(
            drift_per_metre(&[], &gt, 0.0),
            Err(MetricsError::TooFewPoses { got: 0, needed: 2 })
        );
    }
}
