//! Encoder-scaled monocular visual odometry fused with dead reckoning (thesis §5.5–5.6).

pub mod config;
pub mod extrinsics;
pub mod frame;
pub mod frontend;
pub mod fusion;
pub mod landmarks;
pub mod loops;
pub mod lost;
pub mod planar;
pub mod stereo_scale;
pub mod vslam;

pub use vslam::{
    Frame, FrameResult, Relocalization, Status, TrackingState, Vslam, VslamConfig, WheelReading,
};
