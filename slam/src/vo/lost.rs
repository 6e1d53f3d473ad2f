//! Tracking-loss detection for relocalization ([`LostDetector`], settings [`RelocConfig`]).
//!
//! The detector sees, per keyframe, only what the robot has: whether the image gave features,
//! whether the visual motion against the previous keyframe was usable (tracked, not lost, not
//! rejected by the fusion gate), and the encoder step since that keyframe. It declares the
//! robot lost when
//! - `max_failures` consecutive keyframes failed to track (a black or blank camera), or
//! - one keyframe *with* features failed while the encoders say the two views overlap: the
//!   step is at most `overlap_m` long and turned at most `overlap_deg`. Two views that close
//!   always match on the textured scenes this SLAM is built for; when they do not (or the visual
//!   heading contradicts the encoders beyond the fusion's χ² gate), the images say the robot is
//!   elsewhere while the wheels say it stood still: a kidnap.
//!
//! While lost, the pose follows the fused odometry (encoders + the visual heading between the
//! new keyframes) with its covariance inflated by `Q_lost = diag(σ_m², σ_m², σ_θ²)`
//! (`lost_sigma_m`, `lost_sigma_deg`), and the pose-graph edge across the gap carries the same
//! inflation. The robot is found again either by tracking the keyframe it had before the loss
//! (the camera came back on the view it lost, [`Verdict::Retracked`]) or by a relocalization
//! against the keyframe database (bag of words, PnP, window refinement within
//! `max_distance_m` / `max_angle_deg`, confirmed by a second consistent one; see
//! [`crate::vo::loops`]' `reloc`), which the caller reports with [`LostDetector::relocalized`].

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// Relocalization settings. Off by default: nothing is ever declared lost and every output is
/// that of the SLAM without it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RelocConfig {
    /// Detect tracking loss and relocalize (the database needs loop closure on).
    pub enabled: bool,
    /// Consecutive failed keyframes that make the robot lost (≥ 1).
    pub max_failures: usize,
    /// A failed keyframe with features whose encoder step is at most this long, metres …
    pub overlap_m: f64,
    /// … and turned at most this much, degrees, makes the robot lost at once.
    pub overlap_deg: f64,
    /// σ of the position uncertainty added when the robot becomes lost, metres.
    pub lost_sigma_m: f64,
    /// σ of the heading uncertainty added when the robot becomes lost, degrees.
    pub lost_sigma_deg: f64,
    /// A relocalization loop is at most this long, metres: tighter than the loop closer's
    /// revisit bound (0.8 m), as a look-alike tile of a periodic poster verified 0.5 m off.
    pub max_distance_m: f64,
    /// … and turns at most this much, degrees.
    pub max_angle_deg: f64,
}

impl Default for RelocConfig {
    /// Off; 3 failures, a 0.15 m / 15° overlapping step (a keyframe is at most 10 frames and 12°
    /// apart at the default stride), σ 1 m and 90° while lost, relocalization loops within
    /// 0.3 m and 12°.
    fn default() -> Self {
        RelocConfig {
            enabled: false,
            max_failures: 3,
            overlap_m: 0.15,
            overlap_deg: 15.0,
            lost_sigma_m: 1.0,
            lost_sigma_deg: 90.0,
            max_distance_m: 0.3,
            max_angle_deg: 12.0,
        }
    }
}

impl RelocConfig {
    /// The first invalid field and why, if any.
    pub fn invalid(&self) -> Option<(&'static str, String)> {
        if self.max_failures == 0 {
            return Some(("relocalization.max_failures", "must be at least 1".into()));
        }
        for (name, v) in [
            ("relocalization.overlap_m", self.overlap_m),
            ("relocalization.overlap_deg", self.overlap_deg),
        ] {
            if !(v >= 0.0 && v.is_finite()) {
                return Some((name, format!("must be finite and ≥ 0, got {v}")));
            }
        }
        for (name, v) in [
            ("relocalization.lost_sigma_m", self.lost_sigma_m),
            ("relocalization.lost_sigma_deg", self.lost_sigma_deg),
            ("relocalization.max_distance_m", self.max_distance_m),
            ("relocalization.max_angle_deg", self.max_angle_deg),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return Some((name, format!("must be finite and > 0, got {v}")));
            }
        }
        None
    }

    /// `Q_lost = diag(σ_m², σ_m², σ_θ²)` (m², rad²).
    pub fn lost_covariance(&self) -> Matrix3<f64> {
        let s = self.lost_sigma_m * self.lost_sigma_m;
        Matrix3::from_diagonal(&Vector3::new(
            s,
            s,
            self.lost_sigma_deg.to_radians().powi(2),
        ))
    }
}

/// What one keyframe showed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KeyframeOutcome {
    /// The image gave enough features.
    pub features: bool,
    /// The visual motion against the previous keyframe was used.
    pub tracked: bool,
    /// Encoder translation since the previous keyframe, metres.
    pub step_m: f64,
    /// Encoder rotation since the previous keyframe, radians.
    pub step_rad: f64,
}

/// Why the robot became lost.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum LostCause {
    /// `max_failures` keyframes in a row failed.
    Failures,
    /// The images contradict the encoders (overlapping views that do not match).
    Contradiction,
}

/// The detector's verdict on a keyframe.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Not lost.
    Tracking,
    /// Lost from this keyframe on.
    BecameLost(LostCause),
    /// Still lost.
    StillLost,
    /// Tracked the keyframe it had before the loss: found again.
    Retracked,
}

/// The lost / tracking state machine of the module docs.
#[derive(Debug, Clone)]
pub struct LostDetector {
    cfg: RelocConfig,
    failures: usize,
    lost: bool,
    /// The keyframe to track against is the one from before the loss.
    anchor_kept: bool,
}

impl LostDetector {
    /// A detector that starts tracking.
    pub fn new(cfg: RelocConfig) -> Self {
        LostDetector {
            cfg,
            failures: 0,
            lost: false,
            anchor_kept: false,
        }
    }

    /// True while lost.
    pub fn is_lost(&self) -> bool {
        self.lost
    }

    /// Whether the keyframe to be tracked against next is still the one from before the loss
    /// (the caller clears it with [`Self::anchor_replaced`] when it starts a new keyframe).
    pub fn anchor_kept(&self) -> bool {
        self.anchor_kept
    }

    /// The caller started a new keyframe (while lost, it is no longer the pre-loss view).
    pub fn anchor_replaced(&mut self) {
        self.anchor_kept = false;
    }

    /// The verdict on one keyframe.
    pub fn observe(&mut self, o: &KeyframeOutcome) -> Verdict {
        if self.lost {
            if o.tracked && self.anchor_kept {
                self.found();
                return Verdict::Retracked;
            }
            return Verdict::StillLost;
        }
        if o.tracked {
            self.failures = 0;
            return Verdict::Tracking;
        }
        self.failures += 1;
        let overlap =
            o.step_m <= self.cfg.overlap_m && o.step_rad.abs() <= self.cfg.overlap_deg.to_radians();
        let cause = if o.features && overlap {
            Some(LostCause::Contradiction)
        } else if self.failures >= self.cfg.max_failures {
            Some(LostCause::Failures)
        } else {
            None
        };
        match cause {
            Some(c) => {
                self.lost = true;
                // A keyframe without features is never started: the old one stays.
                self.anchor_kept = !o.features;
                Verdict::BecameLost(c)
            }
            None => Verdict::Tracking,
        }
    }

    /// A relocalization against the database succeeded.
    pub fn relocalized(&mut self) {
        self.found();
    }

    fn found(&mut self) {
        self.lost = false;
        self.failures = 0;
        self.anchor_kept = false;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kf(features: bool, tracked: bool, step_m: f64, step_deg: f64) -> KeyframeOutcome {
        KeyframeOutcome {
            features,
            tracked,
            step_m,
            step_rad: step_deg.to_radians(),
        }
    }

    #[test]
    fn tracking_keyframes_never_make_it_lost() {
        let mut d = LostDetector::new(RelocConfig::default());
        for _ in 0..100 {
            assert_eq!(d.observe(&kf(true, true, 0.08, 3.0)), Verdict::Tracking);
        }
        assert!(!d.is_lost());
    }

    #[test]
    fn black_frames_make_it_lost_after_max_failures_and_the_kept_view_finds_it() {
        let mut d = LostDetector::new(RelocConfig::default());
        assert_eq!(d.observe(&kf(false, false, 0.0, 0.0)), Verdict::Tracking);
        assert_eq!(d.observe(&kf(false, false, 0.0, 0.0)), Verdict::Tracking);
        assert_eq!(
            d.observe(&kf(false, false, 0.0, 0.0)),
            Verdict::BecameLost(LostCause::Failures)
        );
        assert!(d.is_lost() && d.anchor_kept());
        assert_eq!(d.observe(&kf(false, false, 0.0, 0.0)), Verdict::StillLost);
        assert_eq!(d.observe(&kf(true, true, 0.0, 0.0)), Verdict::Retracked);
        assert!(!d.is_lost());
    }

    #[test]
    fn a_success_in_between_resets_the_failure_count() {
        let mut d = LostDetector::new(RelocConfig::default());
        for _ in 0..10 {
            d.observe(&kf(false, false, 0.3, 0.0));
            d.observe(&kf(false, false, 0.3, 0.0));
            assert_eq!(d.observe(&kf(true, true, 0.3, 0.0)), Verdict::Tracking);
        }
        assert!(!d.is_lost());
    }

    #[test]
    fn overlapping_views_that_do_not_match_are_a_kidnap() {
        let mut d = LostDetector::new(RelocConfig::default());
        // The encoders say 2 cm and 1°: the views must overlap, yet they did not match.
        assert_eq!(
            d.observe(&kf(true, false, 0.02, 1.0)),
            Verdict::BecameLost(LostCause::Contradiction)
        );
        assert!(d.is_lost() && !d.anchor_kept());
        // Tracking between the new keyframes does not find it: the view before is gone.
        assert_eq!(d.observe(&kf(true, true, 0.08, 0.0)), Verdict::StillLost);
        d.relocalized();
        assert!(!d.is_lost());
        assert_eq!(d.observe(&kf(true, true, 0.08, 0.0)), Verdict::Tracking);
    }

    #[test]
    fn a_long_step_that_fails_is_not_a_contradiction() {
        let mut d = LostDetector::new(RelocConfig::default());
        assert_eq!(d.observe(&kf(true, false, 0.5, 0.0)), Verdict::Tracking);
        assert_eq!(d.observe(&kf(true, false, 0.0, 40.0)), Verdict::Tracking);
        assert_eq!(
            d.observe(&kf(true, false, 0.5, 0.0)),
            Verdict::BecameLost(LostCause::Failures)
        );
    }

    #[test]
    fn a_kept_view_lost_once_more_after_a_new_keyframe_is_no_retrack() {
        let mut d = LostDetector::new(RelocConfig::default());
        for _ in 0..3 {
            d.observe(&kf(false, false, 0.0, 0.0));
        }
        assert!(d.anchor_kept());
        d.anchor_replaced();
        assert_eq!(d.observe(&kf(true, true, 0.05, 0.0)), Verdict::StillLost);
    }

    #[test]
    fn bad_settings_name_their_field() {
        let mut c = RelocConfig {
            max_failures: 0,
            ..RelocConfig::default()
        };
        assert_eq!(
            c.invalid().map(|e| e.0),
            Some("relocalization.max_failures")
        );
        c.max_failures = 2;
        c.lost_sigma_m = f64::NAN;
        assert_eq!(
            c.invalid().map(|e| e.0),
            Some("relocalization.lost_sigma_m")
        );
        c.lost_sigma_m = 1.0;
        c.overlap_deg = -1.0;
        assert_eq!(c.invalid().map(|e| e.0), Some("relocalization.overlap_deg"));
        assert!(RelocConfig::default().invalid().is_none());
        let q = RelocConfig::default().lost_covariance();
        assert!((q[(2, 2)] - std::f64::consts::FRAC_PI_2.powi(2)).abs() < 1e-12);
    }
}
