//! # Trajectory metrics
//!
//! Timestamped poses ([`TimedPose`]), association of an estimate with ground truth by timestamp
//! ([`associate`]), rigid / similarity alignment ([`align`]: SE(2), SE(3) Umeyama, Sim(3)),
//! absolute trajectory error ([`ate`]), relative pose error ([`rpe`]), the thesis corner RMSE
//! (Eq 5.3) and drift per metre travelled ([`corner`]), the ground truth of loop closures
//! ([`revisit`]), the errors at each return to the start ([`laps`]), and the map's landmarks against the true surfaces ([`map`]). Every result records the alignment used
//! ([`Alignment`]).
//!
//! Frames: world x forward, y left, z up. Poses are body-to-world (`w_T_b`): position of the body
//! origin and orientation quaternion `(qx, qy, qz, qw)` (Hamilton, as in the TUM format).

/// Least-squares alignment of an estimated trajectory to ground truth on associated positions.
pub mod align;
/// Association of estimated poses with ground-truth poses by timestamp.
pub mod associate;
/// Absolute trajectory error (ATE).
pub mod ate;
/// Corner RMSE (thesis Eq 5.3) and drift per metre travelled.
pub mod corner;
/// Position errors where the path returns to its start (UMBmark).
pub mod laps;
/// The SLAM's map against the true world (thesis §1.1, Fig 36).
pub mod map;
/// Ground truth for loop closure.
pub mod revisit;
/// Relative pose error (RPE) over a fixed frame delta (Sturm et al., TUM RGB-D benchmark).
pub mod rpe;

pub use align::{align_points, AlignmentTransform};
pub use associate::associate;
pub use ate::{ate, AteResult};
pub use corner::{corner_rmse, drift_per_metre, Corner, CornerResult, DriftResult};
pub use revisit::{judge_loops, views_overlap, LoopError, LoopVerdict, MeasuredLoop};
pub use rpe::{rpe, RpeResult};

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use std::fmt;

/// One timestamped body-to-world pose.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TimedPose {
    /// Time (s).
    pub t_s: f64,
    /// World x (m).
    pub x: f64,
    /// World y (m).
    pub y: f64,
    /// World z (m).
    pub z: f64,
    /// Quaternion x.
    pub qx: f64,
    /// Quaternion y.
    pub qy: f64,
    /// Quaternion z.
    pub qz: f64,
    /// Quaternion w.
    pub qw: f64,
}

impl TimedPose {
    /// Planar pose at height 0 with heading `theta_rad` about z.
    pub fn from_se2(t_s: f64, x: f64, y: f64, theta_rad: f64) -> Self {
        let h = 0.5 * theta_rad;
        Self {
            t_s,
            x,
            y,
            z: 0.0,
            qx: 0.0,
            qy: 0.0,
            qz: h.sin(),
            qw: h.cos(),
        }
    }

    /// Pose from an isometry.
    pub fn from_isometry(t_s: f64, iso: &Isometry3<f64>) -> Self {
        let q = iso.rotation.quaternion();
        let p = iso.translation.vector;
        Self {
            t_s,
            x: p[0],
            y: p[1],
            z: p[2],
            qx: q.i,
            qy: q.j,
            qz: q.k,
            qw: q.w,
        }
    }

    /// Position.
    pub fn position(&self) -> Vector3<f64> {
        Vector3::new(self.x, self.y, self.z)
    }

    /// Orientation (normalised); errors on a zero or non-finite quaternion.
    pub fn rotation(&self) -> Result<UnitQuaternion<f64>, MetricsError> {
        let q = Quaternion::new(self.qw, self.qx, self.qy, self.qz);
        let n = q.norm();
        if !(n.is_finite() && n > 1e-12) {
            return Err(MetricsError::InvalidPose { t_s: self.t_s });
        }
        Ok(UnitQuaternion::new_normalize(q))
    }

    /// The pose as an isometry `w_T_b`.
    pub fn isometry(&self) -> Result<Isometry3<f64>, MetricsError> {
        if !self.is_finite() {
            return Err(MetricsError::InvalidPose { t_s: self.t_s });
        }
        Ok(Isometry3::from_parts(
            Translation3::new(self.x, self.y, self.z),
            self.rotation()?,
        ))
    }

    /// Heading about z (rad): yaw of the orientation.
    pub fn yaw(&self) -> Result<f64, MetricsError> {
        Ok(self.rotation()?.euler_angles().2)
    }

    /// Whether every field is finite.
    pub fn is_finite(&self) -> bool {
        [
            self.t_s, self.x, self.y, self.z, self.qx, self.qy, self.qz, self.qw,
        ]
        .iter()
        .all(|v| v.is_finite())
    }
}

/// Which alignment was applied to the estimate before measuring the error.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Alignment {
    /// None: the estimate is compared in its own frame (both start at the same origin).
    None,
    /// The first associated estimate pose moved onto the first truth pose (`T = G₀ E₀⁻¹`, evo's
    /// `--align_origin`); on poses, not positions ([`align::align_origin`]).
    Origin,
    /// Rotation about z and translation in x, y (planar rigid), least squares on positions.
    Se2,
    /// Rigid SE(3) Umeyama alignment on positions (no scale).
    Se3,
    /// Similarity Sim(3) Umeyama alignment (rotation, translation, scale).
    Sim3,
}

/// Errors from the metric functions.
#[derive(Debug, Clone, PartialEq)]
pub enum MetricsError {
    /// Too few associated poses for the metric or alignment.
    TooFewPoses {
        /// Poses available.
        got: usize,
        /// Poses needed.
        needed: usize,
    },
    /// A pose has non-finite values or a zero quaternion.
    InvalidPose {
        /// Its timestamp.
        t_s: f64,
    },
    /// A parameter is out of range.
    InvalidParameter(String),
    /// The point configuration does not determine the alignment (all points coincident …).
    Degenerate(&'static str),
}

impl fmt::Display for MetricsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::TooFewPoses { got, needed } => {
                write!(f, "too few poses: {got} given, {needed} needed")
            }
            Self::InvalidPose { t_s } => write!(f, "invalid pose at t = {t_s} s"),
            Self::InvalidParameter(s) => write!(f, "invalid parameter: {s}"),
            Self::Degenerate(s) => write!(f, "degenerate configuration: {s}"),
        }
    }
}

impl std::error::Error for MetricsError {}

/// Root mean square of a list of non-negative errors (0 for an empty list).
pub(crate) fn rms(v: &[f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    (v.iter().map(|e| e * e).sum::<f64>() / v.len() as f64).sqrt()
}

/// Summary statistics of per-pose errors.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ErrorStats {
    /// Root mean square.
    pub rmse: f64,
    /// Mean.
    pub mean: f64,
    /// Median.
    pub median: f64,
    /// Maximum.
    pub max: f64,
}

impl ErrorStats {
    /// Statistics of `v` (all zeros for an empty list).
    pub fn of(v: &[f64]) -> Self {
        if v.is_empty() {
            return Self {
                rmse: 0.0,
                mean: 0.0,
                median: 0.0,
                max: 0.0,
            };
        }
        let mut s = v.to_vec();
        s.sort_by(|a, b| a.total_cmp(b));
        let n = s.len();
        let median = if n % 2 == 1 {
            s[n / 2]
        } else {
            0.5 * (s[n / 2 - 1] + s[n / 2])
        };
        Self {
            rmse: rms(v),
            mean: v.iter().sum::<f64>() / n as f64,
            median,
            max: s[n - 1],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose(qw: f64) -> TimedPose {
        TimedPose {
            qw,
            ..TimedPose::from_se2(1.5, 0.0, 0.0, 0.0)
        }
    }

    #[test]
    fn error_stats_by_hand_for_odd_and_even_counts() {
        // Shuffled 1..=n for n = 1…5: the median is the middle value (odd n) or the mean of the
        // two middle ones (even n), (n + 1)/2 either way, as is the mean; the mean square is
        // (n + 1)(2n + 1)/6 and the maximum n.
        for v in [
            vec![1.0],
            vec![2.0, 1.0],
            vec![3.0, 1.0, 2.0],
            vec![4.0, 1.0, 3.0, 2.0],
            vec![5.0, 1.0, 4.0, 2.0, 3.0],
        ] {
            let s = ErrorStats::of(&v);
            let n = v.len() as f64;
            assert_eq!(s.median, (n + 1.0) / 2.0, "{v:?}");
            assert_eq!(s.max, n, "{v:?}");
            assert!((s.mean - (n + 1.0) / 2.0).abs() < 1e-15, "{v:?}");
            let ms = (n + 1.0) * (2.0 * n + 1.0) / 6.0;
            assert!((s.rmse - ms.sqrt()).abs() < 1e-15, "{v:?}");
        }
        assert_eq!(ErrorStats::of(&[]).max, 0.0);
        assert_eq!(rms(&[3.0, 4.0]), 12.5f64.sqrt());
    }

    #[test]
    fn poses_with_bad_quaternions_or_values_are_errors() {
        let bad =
            |p: TimedPose| Err::<UnitQuaternion<f64>, _>(MetricsError::InvalidPose { t_s: p.t_s });
        // |q| = 1e-12 exactly (√(x²) = |x| in IEEE arithmetic) is refused, 2e-12 is normalised.
        assert_eq!(pose(1e-12).rotation(), bad(pose(1e-12)));
        assert_eq!(pose(2e-12).rotation().unwrap(), UnitQuaternion::identity());
        assert_eq!(pose(f64::INFINITY).rotation(), bad(pose(f64::INFINITY)));
        assert_eq!(pose(f64::NAN).rotation(), bad(pose(f64::NAN)));
        let far = TimedPose {
            x: f64::NAN,
            ..pose(1.0)
        };
        assert!(!far.is_finite());
        assert_eq!(far.isometry(), Err(MetricsError::InvalidPose { t_s: 1.5 }));
        let p = TimedPose::from_se2(0.0, 1.0, 2.0, 0.5);
        assert!(p.is_finite());
        assert_eq!(p.position(), Vector3::new(1.0, 2.0, 0.0));
        assert!((p.yaw().unwrap() - 0.5).abs() < 1e-12);
        assert!((p.isometry().unwrap().rotation.angle() - 0.5).abs() < 1e-12);
    }

    #[test]
    fn errors_name_what_went_wrong() {
        let msg = |e: MetricsError| e.to_string();
        assert_eq!(
            msg(MetricsError::TooFewPoses { got: 1, needed: 3 }),
            "too few poses: 1 given, 3 needed"
        );
        assert_eq!(
            msg(MetricsError::InvalidPose { t_s: 2.5 }),
            "invalid pose at t = 2.5 s"
        );
        assert_eq!(
            msg(MetricsError::InvalidParameter("delta must be ≥ 1".into())),
            "invalid parameter: delta must be ≥ 1"
        );
        assert_eq!(
            msg(MetricsError::Degenerate("points coincide")),
            "degenerate configuration: points coincide"
        );
    }
}
