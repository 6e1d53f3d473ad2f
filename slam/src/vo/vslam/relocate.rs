//! Tracking loss and relocalization in [`Vslam`] ([`crate::vo::lost`]): the detector's verdict
//! on each keyframe, the covariance inflation `Q_lost` of the fused pose and of the graph's gap
//! edge while lost, and the hand-back once found (by re-tracking the pre-loss keyframe, or by a
//! relocalization loop of the loop closer, after which the fused pose has jumped to the
//! relocalized node and its covariance is the one it had before the loss).
//!
//! With `relocalization.enabled` false nothing here acts: the state is always `Tracking`.

use nalgebra::Vector3;

use super::{Relocalization, TrackingState, Vslam};
use crate::vo::loops::{LoopEvent, RelocLimits};
use crate::vo::lost::{KeyframeOutcome, Verdict};

impl Vslam {
    /// Runs the detector on a keyframe: `features` (the image gave features), `tracked` (the
    /// visual motion was used) and the encoder step `odom_rel` since the previous keyframe.
    pub(super) fn lost_check(&mut self, features: bool, tracked: bool, odom_rel: &Vector3<f64>) {
        if !self.cfg.relocalization.enabled {
            return;
        }
        let o = KeyframeOutcome {
            features,
            tracked,
            step_m: odom_rel.xy().norm(),
            step_rad: odom_rel.z,
        };
        match self.lost.observe(&o) {
            Verdict::BecameLost(_) => {
                let q = self.cfg.relocalization.lost_covariance();
                self.lost_saved_cov = Some(self.fused.cov());
                self.fused.inflate(&q);
                let limits = RelocLimits {
                    max_distance_m: self.cfg.relocalization.max_distance_m,
                    max_angle_deg: self.cfg.relocalization.max_angle_deg,
                };
                if let Some(lc) = self.loops.as_mut() {
                    lc.mark_lost(q, limits);
                }
            }
            Verdict::Retracked => {
                if let Some(lc) = self.loops.as_mut() {
                    lc.cancel_lost();
                }
                self.restore_cov = true;
                self.reloc_now = Some(Relocalization::Retracked);
            }
            Verdict::Tracking | Verdict::StillLost => {}
        }
    }

    /// A relocalization loop re-anchored the graph (the fused pose is already the node's).
    pub(super) fn relocalized(&mut self, ev: &LoopEvent) {
        self.lost.relocalized();
        self.restore_cov = true;
        self.reloc_now = Some(Relocalization::Database {
            match_kf: ev.match_kf,
            inliers: ev.inliers,
        });
    }

    /// A keyframe was started: while lost it replaces the pre-loss view; once found, the
    /// covariance from before the loss comes back.
    pub(super) fn after_keyframe_started(&mut self) {
        if self.lost.is_lost() {
            self.lost.anchor_replaced();
        }
        if std::mem::take(&mut self.restore_cov) {
            if let Some(c) = self.lost_saved_cov.take() {
                self.fused.set_covariance(&c);
                self.fused.reset_clone();
            }
        }
    }

    /// The state reported with the frame.
    pub(super) fn tracking_state(&mut self) -> TrackingState {
        match self.reloc_now.take() {
            Some(r) => TrackingState::Relocalized(r),
            None if self.lost.is_lost() => TrackingState::Lost,
            None => TrackingState::Tracking,
        }
    }

    /// True while the SLAM believes it is lost.
    pub fn is_lost(&self) -> bool {
        self.lost.is_lost()
    }
}
