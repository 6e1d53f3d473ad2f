//! The `camera:` section: pinhole intrinsics and Brown–Conrady distortion in OpenCV's convention,
//! the mount on the robot, an optional stereo partner, and how frames are formed (supersampling,
//! noise, sensor, rolling shutter, motion blur, timing).
//!
//! Optical frame: x right, y down, z forward. A point (X, Y, Z) in the optical frame projects to
//! x' = X/Z, y' = Y/Z; r² = x'² + y'²; radial = 1 + k1 r² + k2 r⁴ + k3 r⁶;
//! x'' = x' radial + 2 p1 x' y' + p2 (r² + 2 x'²); y'' = y' radial + p1 (r² + 2 y'²) + 2 p2 x' y';
//! u = fx x'' + cx, v = fy y'' + cy — exactly `cv2.projectPoints` ([`crate::camera_model`]).

use serde::{Deserialize, Serialize};

use super::sensor::SensorSpec;
use super::timing::TimingSpec;

/// Camera intrinsics, distortion, mounting and image formation settings (the `camera:` section).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CameraSpec {
    /// Image width in pixels.
    #[serde(default = "w640")]
    pub width: u32,
    /// Image height in pixels.
    #[serde(default = "h480")]
    pub height: u32,
    /// Focal length x, pixels.
    #[serde(default = "fx0")]
    pub fx: f64,
    /// Focal length y, pixels.
    #[serde(default = "fy0")]
    pub fy: f64,
    /// Principal point x, pixels.
    #[serde(default = "cx0")]
    pub cx: f64,
    /// Principal point y, pixels.
    #[serde(default = "cy0")]
    pub cy: f64,
    /// Radial distortion k1.
    #[serde(default = "k10")]
    pub k1: f64,
    /// Radial distortion k2.
    #[serde(default = "k20")]
    pub k2: f64,
    /// Tangential distortion p1.
    #[serde(default)]
    pub p1: f64,
    /// Tangential distortion p2.
    #[serde(default)]
    pub p2: f64,
    /// Radial distortion k3.
    #[serde(default)]
    pub k3: f64,
    /// Frame rate, Hz (thesis: 10).
    #[serde(default = "rate10")]
    pub rate_hz: f64,
    /// Mounting of the camera on the robot body.
    #[serde(default)]
    pub mount: MountSpec,
    /// Supersampling factor per axis (1 = one sample per pixel, 2 = 4 samples, …).
    #[serde(default = "one")]
    pub supersample: u32,
    /// Gaussian pixel noise σ in gray levels (0 = off).
    #[serde(default)]
    pub pixel_noise_sigma: f64,
    /// Vignetting strength: gain = 1 − vignetting · (r / r_corner)² (0 = off).
    #[serde(default)]
    pub vignetting: f64,
    /// The image sensor between the rendered radiance and the 8-bit frame: exposure and auto
    /// exposure, cos⁴ vignetting, shot and read noise, defocus, MJPEG ([`crate::sensor`]).
    /// Every effect is off by default (the sensor is then the identity).
    #[serde(default)]
    pub sensor: SensorSpec,
    /// An optional second (right) camera forming a stereo rig with this one (thesis §1.1
    /// Figure 2: two webcams side by side). `None` (the default) = monocular.
    #[serde(default)]
    pub stereo: Option<StereoRigSpec>,
    /// Rolling shutter: time from the start of row 0's exposure to the start of the last row's,
    /// seconds (0 = global shutter). Row j starts exposing j·readout_s/height after row 0.
    #[serde(default)]
    pub readout_s: f64,
    /// When frames reach the SLAM and which are lost ([`crate::timing`]).
    #[serde(default)]
    pub timing: TimingSpec,
    /// Integrate each row over its exposure (motion blur). `false` samples the scene once at
    /// mid-exposure instead: the same brightness and timing, no blur (an ablation switch).
    #[serde(default = "yes")]
    pub motion_blur: bool,
    /// How the motion blur is evaluated ([`BlurMethod`]); `Exact` by default.
    #[serde(default)]
    pub blur: BlurMethod,
}

/// How a blurred frame's exposure integral is evaluated.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize)]
pub enum BlurMethod {
    /// K full sub-exposure renders, every row from its own pose ([`crate::capture`]): exact to
    /// the ≤ 1 px sample spacing, K sharp frames' cost.
    #[default]
    Exact,
    /// One wider sharp render at mid-exposure, each pixel integrated along its reprojected path
    /// ([`crate::reproject`]): about 7 sharp frames' cost at the thesis robot's turn (K ≈ 26 exact); falls
    /// back to `Exact` when a path leaves the reference's margin.
    Reprojected,
}

fn yes() -> bool {
    true
}

impl CameraSpec {
    /// How much past motion the simulation must keep to render a frame: readout, the longest
    /// possible exposure (one frame period), the delivery delay (mean + 6σ) and a margin.
    pub fn history_horizon_s(&self) -> f64 {
        let period = if self.rate_hz > 0.0 {
            1.0 / self.rate_hz
        } else {
            0.0
        };
        (self.readout_s + period + self.timing.latency_s + 6.0 * self.timing.jitter_s + 0.5)
            .clamp(0.5, 60.0)
    }
}

/// The right camera of a stereo rig, relative to the left (the `camera:` section's own camera).
///
/// Frames: the offsets and angles are in the *left optical frame* (x right, y down, z forward).
/// The right optical centre sits at `(baseline_m + dx_m, dy_m, dz_m)`; its orientation is the
/// left's rotated by `R_lr = Rx(pitch) · Ry(yaw) · Rz(roll)` (about the left optical axes, applied
/// right to left). Intrinsics and distortion default to the left camera's when absent; image size,
/// rate, supersampling, noise and vignetting are always the left camera's.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct StereoRigSpec {
    /// Distance between the optical centres along left optical +x (to the right), metres (> 0).
    pub baseline_m: f64,
    /// Extra offset along left optical x beyond the baseline, metres.
    #[serde(default)]
    pub dx_m: f64,
    /// Offset along left optical y (down), metres.
    #[serde(default)]
    pub dy_m: f64,
    /// Offset along left optical z (forward), metres.
    #[serde(default)]
    pub dz_m: f64,
    /// Rotation about the left optical z axis, degrees.
    #[serde(default)]
    pub roll_deg: f64,
    /// Rotation about the left optical x axis, degrees.
    #[serde(default)]
    pub pitch_deg: f64,
    /// Rotation about the left optical y axis, degrees.
    #[serde(default)]
    pub yaw_deg: f64,
    /// Right focal length x, pixels (default: the left's).
    #[serde(default)]
    pub fx: Option<f64>,
    /// Right focal length y, pixels (default: the left's).
    #[serde(default)]
    pub fy: Option<f64>,
    /// Right principal point x, pixels (default: the left's).
    #[serde(default)]
    pub cx: Option<f64>,
    /// Right principal point y, pixels (default: the left's).
    #[serde(default)]
    pub cy: Option<f64>,
    /// Right radial distortion k1 (default: the left's).
    #[serde(default)]
    pub k1: Option<f64>,
    /// Right radial distortion k2 (default: the left's).
    #[serde(default)]
    pub k2: Option<f64>,
    /// Right tangential distortion p1 (default: the left's).
    #[serde(default)]
    pub p1: Option<f64>,
    /// Right tangential distortion p2 (default: the left's).
    #[serde(default)]
    pub p2: Option<f64>,
    /// Right radial distortion k3 (default: the left's).
    #[serde(default)]
    pub k3: Option<f64>,
}

/// Pose of the camera on the robot body. Body frame: x forward, y left, z up, origin at the
/// midpoint of the wheel axle on the floor. With yaw = pitch = 0 the camera looks along body x.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MountSpec {
    /// Forward offset, metres.
    #[serde(default = "x0")]
    pub x_m: f64,
    /// Left offset, metres.
    #[serde(default)]
    pub y_m: f64,
    /// Height of the optical centre above the floor, metres.
    #[serde(default = "z0")]
    pub z_m: f64,
    /// Yaw about body z (positive = looking left), degrees.
    #[serde(default)]
    pub yaw_deg: f64,
    /// Pitch (positive = looking down), degrees.
    #[serde(default)]
    pub pitch_deg: f64,
}

impl Default for MountSpec {
    fn default() -> Self {
        MountSpec {
            x_m: x0(),
            y_m: 0.0,
            z_m: z0(),
            yaw_deg: 0.0,
            pitch_deg: 0.0,
        }
    }
}

fn w640() -> u32 {
    640
}

fn h480() -> u32 {
    480
}

fn fx0() -> f64 {
    816.2478
}

fn fy0() -> f64 {
    809.7487
}

fn cx0() -> f64 {
    301.3167
}

fn cy0() -> f64 {
    242.6526
}

fn k10() -> f64 {
    0.016
}

fn k20() -> f64 {
    0.4792
}

fn rate10() -> f64 {
    10.0
}

fn one() -> u32 {
    1
}

fn x0() -> f64 {
    0.05
}

fn z0() -> f64 {
    0.15
}
