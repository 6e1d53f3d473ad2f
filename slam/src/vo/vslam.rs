//! The VSLAM system [`Vslam`]: its entry points [`Vslam::new`] and [`Vslam::process`], one camera
//! frame at a time.
//!
//! Every frame brings the encoder windows completed since the previous frame; every `stride`-th
//! frame is a keyframe (the thesis processed 1 Hz of a 10 Hz camera). Three estimates are kept:
//! - odometry: dead reckoning of the encoder windows (Eq 2.30) with covariance (Eq 5.4–5.6);
//!   on an Ackermann car ([`VslamConfig::ackermann`]) the windows that carry a steering angle
//!   take the bicycle model's arc and covariance instead ([`crate::odometry::ackermann`]);
//! - VO: the thesis's monocular VO — visual rotation and translation direction between keyframes,
//!   translation scaled by the encoder distance (§5.6, Figure 36), odometry where tracking is lost;
//!   by default the heading is then refined given the encoder translation (`refine_heading`,
//!   [`super::planar`]), which the thesis did not do;
//! - fused: the EKF of [`super::fusion`] (encoder prediction, visual heading-change updates).
//!
//! [`VslamConfig::thesis`] configures it as the thesis's own pipeline: fixed stride, 8-point F, no
//! heading refinement, no fusion, the §5.6 pose graph on the VO path.
//!
//! Frames: the map frame is the body frame at the first frame (x forward, y left, θ CCW);
//! poses are (x, y, θ) of the body in it, metres and radians.
//!
//! Nothing here sees ground truth: the inputs are images, encoder readings, the calibration and
//! the robot's design values (wheel radius, track, camera mount; a car's wheelbase and
//! steering-encoder σ).

mod keyframe;
mod relocate;

use nalgebra::{Matrix3, Vector3};

pub use super::config::VslamConfig;
pub use super::frame::{Frame, FrameResult, Relocalization, Status, TrackingState};
use super::frontend::KeyframeFeatures;
use super::fusion::HeadingFusion;
use super::loops::{KeyframeId, LoopCloser, LoopEvent, Rejections};
use super::lost::LostDetector;
use super::stereo_scale::{ScaleSource, StereoScale};
use crate::camera::Calibration;
use crate::error::SlamError;
use crate::image::GrayImage;
pub use crate::odometry::WheelReading;
use crate::odometry::{AckermannModel, DiffDriveModel, RobotGeometry};
use crate::se2::{between, compose, wrap_angle};

/// The VSLAM system.
pub struct Vslam {
    cfg: VslamConfig,
    cal: Calibration,
    model: DiffDriveModel,
    /// The Ackermann odometry of a car ([`VslamConfig::ackermann`]), used for the windows that
    /// carry a steering angle.
    ackermann: Option<AckermannModel>,
    frame_index: u64,
    odometry: HeadingFusion,
    fused: HeadingFusion,
    vo: Vector3<f64>,
    vo_kf: Vector3<f64>,
    /// The VO path without loop corrections (equal to `vo` unless a loop closed on the VO graph).
    vo_open: Vector3<f64>,
    vo_open_kf: Vector3<f64>,
    odom_kf: Vector3<f64>,
    keyframe: Option<KeyframeFeatures>,
    /// Odometry heading at the last keyframe attempt (successful or not), for the turn trigger.
    attempt_heading: f64,
    loops: Option<LoopCloser>,
    /// Per frame: the loop-closure node it hangs from and its motion relative to that node.
    links: Vec<(Option<KeyframeId>, Vector3<f64>)>,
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
    /// Tracking-loss detection ([`super::lost`]; idle with relocalization off).
    lost: LostDetector,
    /// The fused covariance when the robot became lost, restored once it is found again.
    lost_saved_cov: Option<Matrix3<f64>>,
    /// Restore `lost_saved_cov` after the keyframe being started.
    restore_cov: bool,
    /// Found again at the frame being processed.
    reloc_now: Option<Relocalization>,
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
        for (name, v, (lo, hi)) in [
            (
                "wheel_radius_m",
                cfg.wheel_radius_m,
                super::config::WHEEL_RADIUS_RANGE_M,
            ),
            ("track_m", cfg.track_m, super::config::TRACK_RANGE_M),
        ] {
            if !(v >= lo && v <= hi) {
                return Err(SlamError::InvalidParameter {
                    name,
                    reason: format!("must be within [{lo}, {hi}] m, got {v:e}"),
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
        cfg.loop_closure.validate()?;
        if let Some((name, reason)) = cfg.relocalization.invalid() {
            return Err(SlamError::InvalidParameter { name, reason });
        }
        let geometry = RobotGeometry {
            wheel_radius_m: cfg.wheel_radius_m,
            track_m: cfg.track_m,
        };
        let model = DiffDriveModel::new(geometry, cfg.encoder_sigma_rpm)?;
        let ackermann = cfg
            .ackermann
            .map(|a| a.model(geometry, cfg.encoder_sigma_rpm))
            .transpose()
            .map_err(|e| match e {
                SlamError::InvalidParameter { name, reason } => SlamError::InvalidParameter {
                    name: match name {
                        "wheelbase_m" => "ackermann.wheelbase_m",
                        "sigma_steer_deg" => "ackermann.steer_sigma_deg",
                        "steer_weight" => "ackermann.steer_weight",
                        other => other,
                    },
                    reason,
                },
                other => other,
            })?;
        let zero = HeadingFusion::new(Vector3::zeros(), Matrix3::zeros(), f64::INFINITY);
        let fused = HeadingFusion::new(Vector3::zeros(), Matrix3::zeros(), cfg.gate_chi2);
        Ok(Vslam {
            cal,
            model,
            ackermann,
            frame_index: 0,
            odometry: zero,
            fused,
            vo: Vector3::zeros(),
            vo_kf: Vector3::zeros(),
            vo_open: Vector3::zeros(),
            vo_open_kf: Vector3::zeros(),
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
            lost: LostDetector::new(cfg.relocalization.clone()),
            lost_saved_cov: None,
            restore_cov: false,
            reloc_now: None,
            cfg,
        })
    }

    /// Enables loop closure with a place-recognition vocabulary (if the configuration enables it).
    pub fn with_vocabulary(
        mut self,
        vocabulary: crate::place::Vocabulary,
    ) -> Result<Self, SlamError> {
        if self.cfg.loop_closure.enabled {
            let lc = LoopCloser::new(self.cfg.loop_closure.clone(), vocabulary)?;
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

    /// The loop closer (keyframe graph, loop edges, settings), when loop closure is active.
    pub fn loop_closer(&self) -> Option<&LoopCloser> {
        self.loops.as_ref()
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
            .map(
                |(node, rel)| match node.and_then(|k| nodes.get(k.index())) {
                    Some(n) => compose(n, rel),
                    None => *rel,
                },
            )
            .collect()
    }

    /// Ends the sequence: with loop closure active, the last processed frame (whose `image` is
    /// given again) becomes a keyframe if it was not one, so that a run ending mid-turn still
    /// offers its final view for a loop (the thesis square ends facing its start). The last
    /// frame's trajectory link moves to that keyframe. Returns the loop it closed, if any.
    /// Without loop closure, or when the last frame was a keyframe, it adds nothing. Loops whose
    /// solve was deferred ([`crate::vo::loops::LoopClosureConfig::defer_chi2`]) are solved now,
    /// so that [`Self::trajectory`] holds them.
    pub fn end_of_sequence(&mut self, image: Option<&GrayImage>) -> Option<LoopEvent> {
        let ev = self.last_keyframe(image);
        if let Some(lc) = self.loops.as_mut() {
            lc.flush();
        }
        ev
    }

    fn last_keyframe(&mut self, image: Option<&GrayImage>) -> Option<LoopEvent> {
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
                *link = (lc.newest(), Vector3::zeros());
            }
        }
        self.last_loop.take()
    }

    /// The configuration.
    pub fn config(&self) -> &VslamConfig {
        &self.cfg
    }

    /// The odometry increments (Eq 2.30) and their noise Q (Eq 5.6) of the valid readings; a
    /// corrupt reading is dropped, never propagated as NaN. On a car ([`VslamConfig::ackermann`])
    /// a window with a steering angle takes the Ackermann model's arc and Q (§2.2,
    /// [`crate::odometry::ackermann`]); every other window the differential drive's.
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
                let car = self
                    .ackermann
                    .as_ref()
                    .and_then(|m| AckermannModel::reading_of(w).map(|r| (m, r)));
                match car {
                    Some((m, r)) => (m.increment(&r).as_vector(), m.body_noise(&r)),
                    None => {
                        let inc = self.model.increment(w);
                        let u = inc.as_vector();
                        (u, self.model.body_noise(w))
                    }
                }
            })
    }

    /// Whether the next frame, bringing these encoder windows, will be a keyframe: every
    /// `stride`-th frame, or once the odometry heading has turned `max_keyframe_rotation_deg`
    /// since the last keyframe attempt.
    fn keyframe_due(&self, odometry_heading: f64) -> bool {
        let turned = wrap_angle(odometry_heading - self.attempt_heading)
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
            self.vo_from_keyframe(Some(&between(&self.odom_kf, &odom)));
        }
        let pose = self.fused.pose();
        let graph_pose = self.graph_pose();
        let link = match (
            self.loops.as_ref().and_then(|l| l.newest()),
            self.loops.as_ref(),
        ) {
            (Some(k), Some(l)) => (Some(k), between(&l.nodes()[k.index()], &graph_pose)),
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
            vo_open_loop: self.vo_open,
            keyframe: is_keyframe,
            status,
            loop_closed: self.last_loop.take(),
            tracking: self.tracking_state(),
        }
    }
}
