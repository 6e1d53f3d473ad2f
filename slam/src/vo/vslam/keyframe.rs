//! The keyframe step of [`Vslam`]: the visual motion between consecutive keyframes (rotation
//! and translation direction from the two-view geometry, translation scaled by the encoders or
//! the stereo rig, heading refined given that translation), the EKF heading update, and the
//! hand-over of each keyframe to the loop closer with the odometry step and covariance of the
//! graph it builds (fused, or the thesis's VO path, Eq 5.6). The VO path is kept twice: as the
//! graph corrects it after a loop, and open-loop (never corrected, the thesis's "path before loop
//! closing").

use nalgebra::{Matrix3, Vector3};

use super::{PendingPairs, Vslam};
use crate::image::GrayImage;
use crate::se2::{between, compose};
use crate::vo::extrinsics::body_motion_from_camera;
use crate::vo::frame::Status;
use crate::vo::frontend::{extract, relative_motion, KeyframeFeatures, LostReason};
use crate::vo::landmarks::pair_landmarks;
use crate::vo::loops::{GraphOdometry, StepCovariance};
use crate::vo::planar::refine_heading;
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

    /// Appends a keyframe step to the VO path and to its open-loop copy.
    pub(super) fn vo_advance(&mut self, step: &Vector3<f64>) {
        self.vo_kf = compose(&self.vo_kf, step);
        self.vo_open_kf = compose(&self.vo_open_kf, step);
    }

    /// The current VO poses (loop-corrected and open-loop): their keyframe poses, composed with
    /// `rel` when given.
    pub(super) fn vo_from_keyframe(&mut self, rel: Option<&Vector3<f64>>) {
        match rel {
            Some(r) => {
                self.vo = compose(&self.vo_kf, r);
                self.vo_open = compose(&self.vo_open_kf, r);
            }
            None => {
                self.vo = self.vo_kf;
                self.vo_open = self.vo_open_kf;
            }
        }
    }

    /// The covariance of the graph odometry's step since the last keyframe (see
    /// [`StepCovariance`]).
    pub(super) fn graph_step_covariance(&self) -> Matrix3<f64> {
        if self.cfg.loop_closure.step_covariance == StepCovariance::DeadReckoning {
            return self.odometry.relative_covariance();
        }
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
                self.vo_from_keyframe(Some(&odom_rel));
                self.lost_check(false, false, &odom_rel);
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
                self.vo_advance(&odom_rel);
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
                        if self.cfg.encoder_scale && self.cfg.refine_heading {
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
                        self.vo_advance(&step);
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
                        self.vo_advance(&odom_rel);
                        self.visual_step = false;
                        Status::Lost(LostReason::Implausible)
                    }
                }
            }
        };
        self.lost_check(true, matches!(status, Status::Tracking { .. }), &odom_rel);
        self.vo_from_keyframe(None);
        self.start_keyframe(features, odom);
        status
    }

    pub(super) fn start_keyframe(&mut self, features: KeyframeFeatures, odom: &Vector3<f64>) {
        let pending = self.pending_pairs.take();
        self.vo_from_keyframe(None);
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
                if let Some(last) = lc.newest() {
                    lc.add_landmarks(last, forward);
                }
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
            if let Some(newest) = lc.newest() {
                lc.add_landmarks(newest, backward);
            }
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
        if let Some(ev) = self.last_loop.filter(|e| e.relocalization) {
            self.relocalized(&ev);
        }
        if let Some(st) = self.stereo.as_mut() {
            st.commit();
        }
        self.keyframe = Some(features);
        self.odom_kf = *odom;
        self.vo_from_keyframe(None);
        self.fused.reset_clone();
        self.odometry.reset_clone();
        self.after_keyframe_started();
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{Matrix3, Vector3};

    use crate::camera::Calibration;
    use crate::odometry::{DiffDriveModel, RobotGeometry, WheelReading};
    use crate::se2::{compose, compose_with_jacobians};
    use crate::vo::loops::StepCovariance;
    use crate::vo::{Frame, Vslam, VslamConfig};

    /// Drives `frames` frames of one 0.1 s encoder window each, with no image.
    fn drive(v: &mut Vslam, wheels: &[WheelReading], frames: usize) {
        for k in 0..frames {
            let w = &wheels[k..k + 1];
            v.process(&Frame {
                t_s: 0.1 * k as f64,
                image: None,
                wheels: w,
                right: None,
            });
        }
    }

    #[test]
    fn a_loop_correction_moves_the_vo_path_but_not_its_open_loop_copy() {
        let mut v = Vslam::new(VslamConfig::thesis(), Calibration::thesis()).expect("valid");
        let wheels: Vec<WheelReading> = (0..25)
            .map(|k| WheelReading::new(0.1, 20.0 + k as f64 * 0.1, 21.5))
            .collect();
        drive(&mut v, &wheels[..4], 4);
        // What a closed loop on the VO graph does (`start_keyframe`): the keyframe pose moves.
        let c = Vector3::new(0.01, -0.02, 0.03);
        v.vo_kf = compose(&c, &v.vo_kf);
        let mut last = None;
        for (k, w) in wheels.iter().enumerate().skip(4) {
            last = Some(v.process(&Frame {
                t_s: 0.1 * k as f64,
                image: None,
                wheels: std::slice::from_ref(w),
                right: None,
            }));
        }
        // Frames 4–24 include the keyframes 10 and 20 (no image: the VO takes the encoders).
        let r = last.expect("frames");
        assert!((r.vo_open_loop - r.odometry).abs().max() < 1e-12);
        let moved = compose(&c, &r.vo_open_loop);
        assert!((r.vo - moved).abs().max() < 1e-12, "{} vs {moved}", r.vo);
    }

    #[test]
    fn dead_reckoning_steps_carry_the_encoder_covariance_of_eq_5_6() {
        let cfg = VslamConfig::thesis();
        let mut v = Vslam::new(cfg.clone(), Calibration::thesis()).expect("valid");
        let wheels: Vec<WheelReading> = (0..8)
            .map(|k| WheelReading::new(0.1, 20.0 + k as f64 * 0.3, 21.0 - k as f64 * 0.2))
            .collect();
        drive(&mut v, &wheels, wheels.len());
        // A visual step as the keyframe step would leave it: the thesis's edge ignores it.
        v.visual_step = true;
        v.last_vo_dtheta = 0.2;
        v.last_vo_step = Vector3::new(0.08, 0.0, 0.0);
        let c = v.graph_step_covariance();
        // Eq 5.4–5.6 from zero, independently: P ← J_s P J_sᵀ + J_i Q J_iᵀ per window. With no
        // image no keyframe was started, so the step runs from the start pose (identity frame).
        let model = DiffDriveModel::new(
            RobotGeometry {
                wheel_radius_m: cfg.wheel_radius_m,
                track_m: cfg.track_m,
            },
            cfg.encoder_sigma_rpm,
        )
        .expect("model");
        let (mut pose, mut p) = (Vector3::zeros(), Matrix3::zeros());
        for w in &wheels {
            let inc = model.increment(w);
            let u = inc.as_vector();
            let (next, js, ji) = compose_with_jacobians(&pose, &u);
            p = js * p * js.transpose() + ji * model.body_noise(w) * ji.transpose();
            pose = next;
        }
        assert!(p[(2, 2)] > 0.0 && p[(1, 1)] > 0.0);
        let rel = (c - p).abs().max() / p.abs().max();
        assert!(rel < 1e-12, "{c} vs {p}");
        // The VO graph's own model replaces the heading variance by the visual one.
        let mut model_cfg = cfg;
        model_cfg.loop_closure.step_covariance = StepCovariance::Model;
        v.cfg = model_cfg;
        let m = v.graph_step_covariance();
        assert_eq!(m[(2, 2)], v.vo_heading_variance(0.2));
        assert!((m[(2, 2)] - p[(2, 2)]).abs() > 1e-6);
    }
}
