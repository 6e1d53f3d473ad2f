//! The keyframe step of [`Vslam`]: the visual motion between consecutive keyframes (rotation
//! and translation direction from the two-view geometry, translation scaled by the encoders or
//! the stereo rig, heading refined given that translation), the EKF heading update, and the
//! hand-over of each keyframe to the loop closer with the odometry step and covariance of the
//! graph it builds (fused, or the thesis's VO path, Eq 5.6).

use nalgebra::{Matrix3, Vector3};

use super::{PendingPairs, Vslam};
use crate::image::GrayImage;
use crate::vo::extrinsics::body_motion_from_camera;
use crate::vo::frame::Status;
use crate::vo::frontend::{extract, relative_motion, KeyframeFeatures, LostReason};
use crate::vo::landmarks::pair_landmarks;
use crate::vo::loops::GraphOdometry;
use crate::vo::planar::refine_heading;
use crate::vo::se2::{between, compose};
use crate::vo::stereo_scale::{self, ScaleSource};

impl Vslam {
    /// Variance of a visual heading change `dtheta_rad` (see `vo_heading_sigma_rel`).
    pub(super) fn vo_heading_variance(&self, dtheta_rad: f64) -> f64 {
        self.cfg.vo_heading_sigma_deg.to_radians().powi(2)
            + (self.cfg.vo_heading_sigma_rel * dtheta_rad).powi(2)
    }

    /// The current pose of the odometry the loop graph is built on.
    pub(super) fn graph_pose(&self) -> Vector3<f64> {
        match self.cfg.loop_closure.odometry {
            GraphOdometry::Fused => self.fused.pose(),
            GraphOdometry::Vo => self.vo,
        }
    }

    /// The graph odometry's step since the last keyframe and its covariance.
    pub(super) fn graph_step_covariance(&self) -> Matrix3<f64> {
        match self.cfg.loop_closure.odometry {
            GraphOdometry::Fused => self.fused.relative_covariance(),
            GraphOdometry::Vo => {
                let mut c = self.odometry.relative_covariance();
                if self.visual_step {
                    for k in 0..2 {
                        c[(k, 2)] = 0.0;
                        c[(2, k)] = 0.0;
                    }
                    c[(2, 2)] = self.vo_heading_variance(self.last_vo_dtheta);
                    // A translation along the VO direction errs across it.
                    let (dx, dy) = (self.last_vo_step.x, self.last_vo_step.y);
                    let n = Vector3::new(-dy, dx, 0.0);
                    c += n * n.transpose() * self.cfg.vo_direction_sigma_deg.to_radians().powi(2);
                }
                c
            }
        }
    }

    pub(super) fn keyframe_step(
        &mut self,
        image: Option<&GrayImage>,
        odom: &Vector3<f64>,
    ) -> Status {
        let odom_rel = between(&self.odom_kf, odom);
        let features = match image {
            Some(img) => extract(img, &self.cfg.frontend),
            None => Err(LostReason::FewFeatures),
        };
        let features = match features {
            Ok(f) => f,
            Err(reason) => {
                // Keep the old keyframe (and the fusion clone) so the next view can still match it.
                self.vo = compose(&self.vo_kf, &odom_rel);
                return Status::Lost(reason);
            }
        };
        let Some(prev) = self.keyframe.take() else {
            self.start_keyframe(features, odom);
            return Status::Initialized;
        };
        let distance = (odom_rel.x * odom_rel.x + odom_rel.y * odom_rel.y).sqrt();
        let status = match relative_motion(&prev, &features, &self.cal, &self.cfg.frontend) {
            Err(reason) => {
                self.vo_kf = compose(&self.vo_kf, &odom_rel);
                self.visual_step = false;
                Status::Lost(reason)
            }
            Ok(m) => {
                let scale_distance = match (self.cfg.scale, self.stereo.as_mut()) {
                    _ if !self.cfg.encoder_scale => 1.0,
                    (ScaleSource::Stereo, Some(st)) => st.distance(&self.cfg.mount, &m, distance),
                    _ => distance,
                };
                match body_motion_from_camera(&self.cfg.mount, &m.r, &m.t_unit, scale_distance) {
                    Some(mut pm) if pm.tilt_rad <= self.cfg.max_tilt_deg.to_radians() => {
                        if self.cfg.encoder_scale {
                            // Heading given the encoder translation (removes the parallax bias of
                            // the camera's offset from the axle, see `planar`).
                            let (n1, n2) = &m.inliers_normalized;
                            let cap = (3.0 / self.cal.fx).powi(2);
                            // Stereo: the stereo length along the encoders' direction (a free
                            // visual direction would re-open the rotation–translation ambiguity).
                            let (tx, ty) = match (self.cfg.scale, &self.stereo) {
                                (ScaleSource::Stereo, Some(_)) => {
                                    stereo_scale::along(odom_rel.x, odom_rel.y, scale_distance)
                                }
                                _ => (odom_rel.x, odom_rel.y),
                            };
                            pm.dtheta_rad = refine_heading(
                                &self.cfg.mount,
                                tx,
                                ty,
                                pm.dtheta_rad,
                                2f64.to_radians(),
                                n1,
                                n2,
                                cap,
                            );
                        }
                        let step = if m.pure_rotation || distance < 1e-4 {
                            self.last_vo_step = Vector3::zeros();
                            Vector3::new(odom_rel.x, odom_rel.y, pm.dtheta_rad)
                        } else {
                            self.last_vo_step = Vector3::new(pm.dx_m, pm.dy_m, 0.0);
                            Vector3::new(pm.dx_m, pm.dy_m, pm.dtheta_rad)
                        };
                        self.vo_kf = compose(&self.vo_kf, &step);
                        self.visual_step = true;
                        self.last_vo_dtheta = pm.dtheta_rad;
                        let accepted = if self.cfg.fuse {
                            let r = self.vo_heading_variance(pm.dtheta_rad);
                            self.fused.update_heading_change(pm.dtheta_rad, r).accepted
                        } else {
                            true
                        };
                        if accepted && self.loops.is_some() {
                            self.pending_pairs = Some(PendingPairs {
                                pairs: m.inlier_pairs.clone(),
                                n1: m.inliers_normalized.0.clone(),
                                n2: m.inliers_normalized.1.clone(),
                            });
                        }
                        if accepted {
                            Status::Tracking {
                                model: m.model,
                                inliers: m.inliers,
                                pure_rotation: m.pure_rotation,
                            }
                        } else {
                            Status::Rejected
                        }
                    }
                    _ => {
                        self.vo_kf = compose(&self.vo_kf, &odom_rel);
                        self.visual_step = false;
                        Status::Lost(LostReason::Implausible)
                    }
                }
            }
        };
        self.vo = self.vo_kf;
        self.start_keyframe(features, odom);
        status
    }

    pub(super) fn start_keyframe(&mut self, features: KeyframeFeatures, odom: &Vector3<f64>) {
        let pending = self.pending_pairs.take();
        self.vo = self.vo_kf;
        let graph_pose = self.graph_pose();
        let rel_cov = self.graph_step_covariance();
        let odometry = self.cfg.loop_closure.odometry;
        if let Some(lc) = self.loops.as_mut() {
            // Landmarks of the previous keyframe from the pair just fused (metric baseline).
            let mut backward = Vec::new();
            if let (Some(pp), Some(prev)) = (pending, lc.nodes().last()) {
                let u = between(prev, &graph_pose);
                let forward;
                (forward, backward) = pair_landmarks(
                    &self.cfg.mount,
                    &u,
                    &pp.pairs,
                    (&pp.n1, &pp.n2),
                    lc.config().min_parallax_deg.to_radians(),
                    2.0 / self.cal.fx,
                    lc.config().keypoint_sigma_px / self.cal.fx,
                );
                let last = lc.nodes().len() - 1;
                lc.add_landmarks(last, forward);
            }
            let ev = lc.add_keyframe(
                self.frame_index.saturating_sub(1),
                graph_pose,
                &rel_cov,
                features.clone(),
                &self.cal,
                &self.cfg.frontend,
                &self.cfg.mount,
            );
            let newest = lc.nodes().len() - 1;
            lc.add_landmarks(newest, backward);
            if let Some(ev) = ev {
                if let Some(p) = lc.nodes().last() {
                    match odometry {
                        GraphOdometry::Fused => self.fused.set_pose(*p),
                        GraphOdometry::Vo => self.vo_kf = *p,
                    }
                }
                self.last_loop = Some(ev);
            }
        }
        if let Some(st) = self.stereo.as_mut() {
            st.commit();
        }
        self.keyframe = Some(features);
        self.odom_kf = *odom;
        self.vo = self.vo_kf;
        self.fused.reset_clone();
        self.odometry.reset_clone();
    }
}
