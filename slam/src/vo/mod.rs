//! Encoder-scaled monocular visual odometry fused with dead reckoning (thesis §5.5–5.6).

/// Configuration of the VSLAM, including the thesis's own (§5.5–5.6).
pub mod config;
/// Camera-to-body geometry and the encoder scale of monocular VO (§5.6).
pub mod extrinsics;
/// The VSLAM's per-frame input and output (§5.5–5.6).
pub mod frame;
/// The visual front-end: features, matching, two-view motion (§5.5).
pub mod frontend;
/// EKF fusion of encoder odometry with visual relative motion (§3.2, §5.6, Eq 5.4–5.6).
pub mod fusion;
/// Keyframe landmarks triangulated with the encoder-scaled baseline (Eq 4.64–4.71).
pub mod landmarks;
/// Loop closure: keyframe graph, place recognition, verification (§3.5, §5.4, §5.6).
pub mod loops;
/// Tracking-loss detection for relocalization, the fourth VSLAM process of §1.1.
pub mod lost;
/// Encoder-constrained rotation refinement for a ground robot (§5.6).
pub mod planar;
/// VO translation scale from a stereo rig instead of the encoders (§4.3.1, §4.3.3, §5.6).
pub mod stereo_scale;
/// The VSLAM system: VO, fusion and loop closure frame by frame (§5.5–5.6, Figure 36).
pub mod vslam;

pub use vslam::{
    Frame, FrameResult, Relocalization, Status, TrackingState, Vslam, VslamConfig, WheelReading,
};
