//! The VSLAM's per-frame input ([`Frame`]) and output ([`FrameResult`], [`Status`]).

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use super::frontend::LostReason;
use super::loops::{KeyframeId, LoopEvent};
use crate::geometry::two_view::ModelKind;
use crate::image::GrayImage;
use crate::odometry::WheelReading;

/// One input frame: timestamp, image (if the camera produced one) and encoder windows.
#[derive(Debug, Clone, Copy)]
pub struct Frame<'a> {
    /// Timestamp, seconds.
    pub t_s: f64,
    /// The camera image.
    pub image: Option<&'a GrayImage>,
    /// Encoder windows completed since the previous frame (with a car's steering angle, when
    /// it has a steering encoder: [`WheelReading::steer_deg`]).
    pub wheels: &'a [WheelReading],
    /// The right image of a stereo rig (used with [`super::stereo_scale::ScaleSource::Stereo`]).
    pub right: Option<&'a GrayImage>,
}

/// What happened at a frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Status {
    /// Not a keyframe: odometry prediction only.
    Predicted,
    /// First keyframe: features stored.
    Initialized,
    /// Keyframe tracked: the visual estimate was used.
    Tracking {
        /// Model chosen by the two-view geometry.
        model: ModelKind,
        /// Its inliers.
        inliers: usize,
        /// Rotation only (translation from the encoders).
        pure_rotation: bool,
    },
    /// Keyframe not tracked: the estimate fell back to odometry.
    Lost(LostReason),
    /// Tracked but the fusion gate rejected the visual heading.
    Rejected,
}

/// Whether the SLAM believes it knows where it is ([`super::lost`]); always `Tracking` with
/// relocalization off.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TrackingState {
    /// Not lost.
    Tracking,
    /// Lost: the pose is dead reckoning with inflated covariance.
    Lost,
    /// Found again at this frame; the pose has jumped to the relocalized one.
    Relocalized(Relocalization),
}

/// How the SLAM found itself again.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Relocalization {
    /// It tracked the keyframe it had before the loss again (the camera came back on the view
    /// it lost).
    Retracked,
    /// Bag of words, PnP of the stored landmarks and the window refinement against an earlier
    /// keyframe; the graph is re-anchored on that loop.
    Database {
        /// The keyframe it relocalized against.
        match_kf: KeyframeId,
        /// PnP inliers.
        inliers: usize,
    },
}

/// The estimate after a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameResult {
    /// Timestamp, seconds.
    pub t_s: f64,
    /// Final estimate (x, y, θ) of the body in the world.
    pub pose: Vector3<f64>,
    /// Its covariance.
    pub cov: Matrix3<f64>,
    /// Dead-reckoning estimate.
    pub odometry: Vector3<f64>,
    /// Covariance of the dead-reckoning estimate (Eq 5.6).
    pub odometry_cov: Matrix3<f64>,
    /// Thesis-style VO estimate (on the VO graph, [`super::loops::GraphOdometry::Vo`], moved by
    /// each closed loop).
    pub vo: Vector3<f64>,
    /// The same VO path never corrected by a loop: the thesis's path before loop closing (equals
    /// `vo` without loop closure or on the fused graph).
    pub vo_open_loop: Vector3<f64>,
    /// Whether this frame was a keyframe.
    pub keyframe: bool,
    /// What happened.
    pub status: Status,
    /// The loop closed at this frame, if any.
    pub loop_closed: Option<LoopEvent>,
    /// Lost, tracking or relocalized (see [`super::lost`]).
    pub tracking: TrackingState,
}
