//! The VSLAM entry point: [`Vslam::new`] and [`Vslam::process`], one camera frame at a time.
//!
//! Every frame brings the encoder windows completed since the previous frame; every `stride`-th
//! frame is a keyframe (the thesis processed 1 Hz of a 10 Hz camera). Three estimates are kept:
//! - odometry: dead reckoning of the encoder windows (Eq 2.30) with covariance (Eq 5.4–5.6);
//! - VO: the thesis's monocular VO — visual rotation and translation direction between keyframes,
//!   translation scaled by the encoder distance (§5.6, Figure 36), odometry where tracking is lost;
//! - fused: the EKF of [`super::fusion`] (encoder prediction, visual heading-change updates).
//!
//! Nothing here sees ground truth: the inputs are images, encoder readings, the calibration and
//! the robot's design values (wheel radius, track, camera mount).

use nalgebra::{Matrix3, Vector3};

pub use super::config::VslamConfig;
use super::extrinsics::body_motion_from_camera;
pub use super::frame::{Frame, FrameResult, Status};
use super::frontend::{extract, relative_motion, KeyframeFeatures, LostReason};
use super::fusion::{wrap, HeadingFusion};
use super::landmarks::pair_landmarks;
use super::loops::{GraphOdometry, LoopCloser, LoopEvent, Rejections};
use super::planar::refine_heading;
pub use super::se2::{between, compose, compose_with_jacobians, invert_with_jacobian};
use super::stereo_scale::{self, ScaleSource, StereoScale};
use crate::camera::Calibration;
use crate::error::SlamError;
use crate::image::GrayImage;
pub use crate::odometry::WheelReading;
use crate::odometry::{DiffDriveModel, RobotGeometry};

/// The VSLAM system.
pub struct Vslam {
    cfg: VslamConfig,
    cal: Calibration,
    model: DiffDriveModel,
    frame_index: u64,
    odometry: HeadingFusion,
    fused: HeadingFusion,
    vo: Vector3<f64>,
    vo_kf: Vector3<f64>,
    odom_kf: Vector3<f64>,
    keyframe: Option<KeyframeFeatures>,
    /// Odometry heading at the last keyframe attempt (successful or not), for the turn trigger.
    attempt_heading: f64,
    loops: Option<LoopCloser>,
    /// Per frame: the loop-closure node it hangs from and its motion relative to that node.
    links: Vec<(Option<usize>, Vector3<f64>)>,
    last_loop: Option<LoopEvent>,
    /// Inlier correspondences (feature indices, normalized points) of the last keyframe pair,
    /// triangulated into landmarks of the older keyframe once its metric motion is fused.
    pending_pairs: Option<PendingPairs>,
    stereo: Option<StereoScale>,
    /// The last VO step took its heading from the images (not the encoders' fallback).
    visual_step: bool,
    /// The last processed frame was a keyframe.
    last_was_keyframe: bool,
    /// The last visual heading change, radians.
    last_vo_dtheta: f64,
    /// The last VO step's translation when it took the VO direction (zero for pure rotation).
    last_vo_step: Vector3<f64>,
}

struct PendingPairs {
    pairs: Vec<(usize, usize)>,
    n1: Vec<nalgebra::Vector2<f64>>,
    n2: Vec<nalgebra::Vector2<f64>>,
}

impl Vslam {
    /// A new system starting at the origin with zero uncertainty (the thesis's convention: the
    /// start pose defines the map frame).
    pub fn new(cfg: VslamConfig, cal: Calibration) -> Result<Self, SlamError> {
        cal.validate()?;
        if cfg.stride == 0 {
            return Err(SlamError::InvalidParameter {
                name: "stride",
                reason: "must be at least 1".into(),
            });
        }
        for (name, v) in [
            ("wheel_radius_m", cfg.wheel_radius_m),
            ("track_m", cfg.track_m),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(SlamError::InvalidParameter {
                    name,
                    reason: format!("must be positive, got {v}"),
                });
            }
        }
        if !(cfg.encoder_sigma_rpm >= 0.0
            && cfg.vo_heading_sigma_deg > 0.0
            && cfg.vo_heading_sigma_rel >= 0.0
            && cfg.vo_direction_sigma_deg >= 0.0)
        {
            return Err(SlamError::InvalidParameter {
                name: "encoder_sigma_rpm/vo_heading_sigma_deg/vo_heading_sigma_rel/vo_direction_sigma_deg",
                reason: "σ must be non-negative (encoders) and positive (VO)".into(),
            });
        }
        let model = DiffDriveModel::new(
            RobotGeometry {
                wheel_radius_m: cfg.wheel_radius_m,
                track_m: cfg.track_m,
            },
            cfg.encoder_sigma_rpm,
        )?;
        let zero = HeadingFusion::new(Vector3::zeros(), Matrix3::zeros(), f64::INFINITY);
        let fused = HeadingFusion::new(Vector3::zeros(), Matrix3::zeros(), cfg.gate_chi2);
        Ok(Vslam {
            cfg,
            cal,
            model,
            frame_index: 0,
            odometry: zero,
            fused,
            vo: Vector3::zeros(),
            vo_kf: Vector3::zeros(),
            odom_kf: Vector3::zeros(),
            keyframe: None,
            attempt_heading: 0.0,
            loops: None,
            links: Vec::new(),
            last_loop: None,
            visual_step: false,
            last_was_keyframe: false,
            last_vo_dtheta: 0.0,
            last_vo_step: Vector3::zeros(),
            pending_pairs: None,
            stereo: None,
        })
    }

    /// Enables loop closure with a place-recognition vocabulary (if the configuration enables it).
    pub fn with_vocabulary(
        mut self,
        vocabulary: crate::place::Vocabulary,
    ) -> Result<Self, SlamError> {
        if self.cfg.loop_closure.enabled {
            let lc = LoopCloser::new(self.cfg.loop_closure.clone(), vocabulary).map_err(|e| {
                SlamError::InvalidParameter {
                    name: "loop_closure",
                    reason: e.to_string(),
                }
            })?;
            self.loops = Some(lc);
        }
        Ok(self)
    }

    /// Loop candidates refused so far, by reason (all zero without loop closure).
    pub fn loop_rejections(&self) -> Rejections {
        self.loops
            .as_ref()
            .map(|l| l.rejections)
            .unwrap_or_default()
    }

    /// Adds a stereo rig for [`ScaleSource::Stereo`].
    pub fn with_stereo(mut self, stereo: StereoScale) -> Self {
        self.stereo = Some(stereo);
        self
    }

    /// The stereo rig, if any (with its scale statistics).
    pub fn stereo(&self) -> Option<&StereoScale> {
        self.stereo.as_ref()
    }

    /// Loops verified so far.
    pub fn loops(&self) -> &[LoopEvent] {
        self.loops.as_ref().map(|l| &l.loops[..]).unwrap_or(&[])
    }

    /// The final trajectory, one pose per processed frame: keyframe poses as optimized by the
    /// last loop closure, frames between keyframes attached by their fused relative motion.
    pub fn trajectory(&self) -> Vec<Vector3<f64>> {
        let nodes = self.loops.as_ref().map(|l| l.nodes()).unwrap_or(&[]);
        self.links
            .iter()
            .map(|(node, rel)| match node.and_then(|k| nodes.get(k)) {
                Some(n) => compose(n, rel),
                None => *rel,
            })
            .collect()
    }

    /// Ends the sequence: with loop closure active, the last processed frame (whose `image` is
    /// given again) becomes a keyframe if it was not one, so that a run ending mid-turn still
    /// offers its final view for a loop (the thesis square ends facing its start). The last
    /// frame's trajectory link moves to that keyframe. Returns the loop it closed, if any.
    /// Without loop closure, or when the last frame was a keyframe, it does nothing.
    pub fn end_of_sequence(&mut self, image: Option<&GrayImage>) -> Option<LoopEvent> {
        if self.loops.is_none() || self.last_was_keyframe || self.frame_index == 0 {
            return None;
        }
        let image = image?;
        let odom = self.odometry.pose();
        self.attempt_heading = odom.z;
        self.last_was_keyframe = true;
        let nodes_before = self.loops.as_ref().map_or(0, |l| l.nodes().len());
        self.keyframe_step(Some(image), &odom);
        let lc = self.loops.as_ref()?;
        if lc.nodes().len() > nodes_before {
            if let Some(link) = self.links.last_mut() {
                *link = (Some(lc.nodes().len() - 1), Vector3::zeros());
            }
        }
        self.last_loop.take()
    }

    /// The configuration.
    pub fn config(&self) -> &VslamConfig {
        &self.cfg
    }

    /// The odometry increments (Eq 2.30) and their noise Q (Eq 5.6) of the valid readings; a
    /// corrupt reading is dropped, never propagated as NaN.
    fn increments<'w>(
        &'w self,
        wheels: &'w [WheelReading],
    ) -> impl Iterator<Item = (Vector3<f64>, Matrix3<f64>)> + 'w {
        wheels
            .iter()
            .filter(|w| {
                w.dt_s.is_finite()
                    && w.left_rpm.is_finite()
                    && w.right_rpm.is_finite()
                    && w.dt_s >= 0.0
            })
            .map(|w| {
                let inc = self.model.increment(w);
                let u = Vector3::new(inc.dx_m, inc.dy_m, inc.dtheta_rad);
                (u, self.model.body_noise(w))
            })
    }

    /// Whether the next frame, bringing these encoder windows, will be a keyframe: every
    /// `stride`-th frame, or once the odometry heading has turned `max_keyframe_rotation_deg`
    /// since the last keyframe attempt.
    fn keyframe_due(&self, odometry_heading: f64) -> bool {
        let turned = wrap(odometry_heading - self.attempt_heading)
            .abs()
            .to_degrees();
        self.frame_index.is_multiple_of(self.cfg.stride as u64)
            || (self.cfg.max_keyframe_rotation_deg > 0.0
                && turned >= self.cfg.max_keyframe_rotation_deg)
    }

    /// Whether [`Self::process`] will use the image of the next frame, which brings `wheels`
    /// (true exactly when that frame will be a keyframe): a simulation can skip rendering the
    /// others. The prediction runs the same odometry steps on a copy of the filter.
    pub fn needs_image(&self, wheels: &[WheelReading]) -> bool {
        let mut odometry = self.odometry.clone();
        for (u, q) in self.increments(wheels) {
            odometry.predict(u, &q);
        }
        self.keyframe_due(odometry.pose().z)
    }

    /// Processes one frame.
    pub fn process(&mut self, frame: &Frame<'_>) -> FrameResult {
        let steps: Vec<_> = self.increments(frame.wheels).collect();
        for (u, q) in steps {
            self.odometry.predict(u, &q);
            self.fused.predict(u, &q);
        }
        let odom = self.odometry.pose();
        let is_keyframe = self.keyframe_due(odom.z);
        self.frame_index += 1;
        self.last_was_keyframe = is_keyframe;
        let mut status = Status::Predicted;
        if is_keyframe {
            self.attempt_heading = odom.z;
            if let (ScaleSource::Stereo, Some(st)) = (self.cfg.scale, self.stereo.as_mut()) {
                st.stage(frame.image, frame.right);
            }
            status = self.keyframe_step(frame.image, &odom);
        } else {
            self.vo = compose(&self.vo_kf, &between(&self.odom_kf, &odom));
        }
        let pose = self.fused.pose();
        let graph_pose = self.graph_pose();
        let link = match (
            self.loops
                .as_ref()
                .and_then(|l| l.nodes().len().checked_sub(1)),
            self.loops.as_ref(),
        ) {
            (Some(k), Some(l)) => (Some(k), between(&l.nodes()[k], &graph_pose)),
            _ => (None, graph_pose),
        };
        self.links.push(link);
        FrameResult {
            t_s: frame.t_s,
            pose,
            cov: self.fused.cov(),
            odometry: odom,
            odometry_cov: self.odometry.cov(),
            vo: self.vo,
            keyframe: is_keyframe,
            status,
            loop_closed: self.last_loop.take(),
        }
    }

    /// Variance of a visual heading change `dtheta_rad` (see `vo_heading_sigma_rel`).
    fn vo_heading_variance(&self, dtheta_rad: f64) -> f64 {
        self.cfg.vo_heading_sigma_deg.to_radians().powi(2)
            + (self.cfg.vo_heading_sigma_rel * dtheta_rad).powi(2)
    }

    /// The current pose of the odometry the loop graph is built on.
    fn graph_pose(&self) -> Vector3<f64> {
        match self.cfg.loop_closure.odometry {
            GraphOdometry::Fused => self.fused.pose(),
            GraphOdometry::Vo => self.vo,
        }
    }

    /// The graph odometry's step since the last keyframe and its covariance.
    fn graph_step_covariance(&self) -> Matrix3<f64> {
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

    fn keyframe_step(&mut self, image: Option<&GrayImage>, odom: &Vector3<f64>) -> Status {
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

    fn start_keyframe(&mut self, features: KeyframeFeatures, odom: &Vector3<f64>) {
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
