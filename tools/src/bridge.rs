//! The bridge: the one place where what the simulator knows becomes what the SLAM is given.
//!
//! `sim` and `slam` know nothing of each other; every conversion between their types lives here,
//! so that a reader can check in one file what the SLAM under test is told:
//! - the camera: [`calibration_of`] maps a `sim` camera (pinhole, Brown–Conrady k1 k2 p1 p2 k3,
//!   pixel centres at integer coordinates) to a `slam` [`Calibration`] with the same numbers;
//!   [`true_calibration`] is that of a perfectly calibrated robot;
//! - the stereo rig: [`rig_calibration`] gives both calibrations and `X_r = R X_l + t` (right
//!   camera from left, metres), [`vo_stereo_scale`] the VO's stereo scale source built on it;
//! - the robot's design values: [`slam_config`] and [`thesis_config`] fill the wheel radius,
//!   track, camera mount (body frame x forward, y left, z up), encoder σ and, for an Ackermann
//!   car, its wheelbase and steering σ ([`ackermann_config`]) that the scenario's `slam` section
//!   does not set;
//! - the encoders: [`wheel_readings`] turns one frame's encoder windows into `slam` readings
//!   (window length, left and right wheel speed in RPM, a car's steering angle in degrees, as
//!   the robot's software reads them);
//! - an Ackermann car's encoders: [`ackermann_readings`] (rear wheels and steering angle per
//!   window) and [`ackermann_model`] (its odometry model from the design values; σ_δ covers the
//!   steering encoder's noise and quantization q: σ_δ² = σ² + q²/12);
//! - the images: [`gray`] turns a rendered frame's gray plane into the `slam` image type (the
//!   depth plane is ground truth and stays behind).
//!
//! Ground truth never crosses here: the SLAM is given images, encoder readings, timestamps and a
//! calibration.

use anyhow::{anyhow, Result};
use nalgebra::{Rotation3, Vector3};
use sim::render::RenderedFrame;
use sim::spec::scenario::Scenario;
use sim::stereo_rig::StereoRig;
use slam::vo::{VslamConfig, WheelReading};
use slam::{Calibration, GrayImage};

/// The calibration a perfectly calibrated robot would use: the scenario's true camera.
pub fn true_calibration(s: &Scenario) -> Calibration {
    calibration_of(&s.camera)
}

/// The simulated camera's intrinsics and distortion as a SLAM calibration (the one place where
/// the simulator's camera description crosses into the SLAM's camera model).
pub fn calibration_of(c: &sim::spec::camera::CameraSpec) -> Calibration {
    Calibration {
        width: c.width as usize,
        height: c.height as usize,
        fx: c.fx,
        fy: c.fy,
        cx: c.cx,
        cy: c.cy,
        dist: [c.k1, c.k2, c.p1, c.p2, c.k3],
    }
}

/// The SLAM configuration a scenario asks for: its `slam` section over the defaults (or over the
/// preset it names), with the robot's design values (wheel radius, track, camera mount, encoder σ)
/// filled in.
pub fn slam_config(s: &Scenario) -> Result<VslamConfig> {
    slam_config_with(s, None)
}

/// The configuration of `twin run --estimator thesis`: the scenario's `slam` section over the
/// thesis preset ([`VslamConfig::thesis`]) unless it names another, design values filled in as
/// for [`slam_config`].
pub fn thesis_config(s: &Scenario) -> Result<VslamConfig> {
    slam_config_with(s, Some(crate::scenario::SlamPreset::Thesis))
}

fn slam_config_with(
    s: &Scenario,
    preset: Option<crate::scenario::SlamPreset>,
) -> Result<VslamConfig> {
    let mut cfg = crate::scenario::slam_section_with(s, preset)?;
    if !crate::scenario::slam_section_sets(s, "mount") {
        let m = &s.camera.mount;
        cfg.mount = slam::vo::extrinsics::CameraMount {
            x_m: m.x_m,
            y_m: m.y_m,
            z_m: m.z_m,
            yaw_deg: m.yaw_deg,
            pitch_deg: m.pitch_deg,
        };
    }
    if !crate::scenario::slam_section_sets(s, "wheel_radius_m") {
        cfg.wheel_radius_m = s.robot.wheel_diameter_m / 2.0;
    }
    if !crate::scenario::slam_section_sets(s, "track_m") {
        cfg.track_m = s.robot.track_m;
    }
    if !crate::scenario::slam_section_sets(s, "encoder_sigma_rpm") {
        cfg.encoder_sigma_rpm = s.noise.encoder_sigma_rpm;
    }
    if !crate::scenario::slam_section_sets(s, "ackermann") {
        cfg.ackermann = ackermann_config(s, 1.0);
    }
    Ok(cfg)
}

/// What the SLAM knows of a scenario's rig: both calibrations and `X_r = R X_l + t` (metres).
#[derive(Debug, Clone)]
pub struct RigCalibration {
    /// Left camera calibration.
    pub left: Calibration,
    /// Right camera calibration.
    pub right: Calibration,
    /// Rotation of the rig, right from left.
    pub r: Rotation3<f64>,
    /// Translation of the rig, right from left, metres.
    pub t: Vector3<f64>,
}

/// The rig of a scenario as the SLAM would know it (true calibrations, true rig pose); errors when
/// the scenario has no `camera.stereo` section.
pub fn rig_calibration(s: &Scenario) -> Result<RigCalibration> {
    let rig = StereoRig::of(&s.camera).ok_or_else(|| {
        anyhow!(
            "{}: the scenario has no camera.stereo rig (add `stereo: Some((baseline_m: …))`)",
            s.origin
        )
    })?;
    let (r, t) = rig.rig_r_t();
    Ok(RigCalibration {
        left: calibration_of(&s.camera),
        right: calibration_of(&rig.right),
        r: Rotation3::from_matrix_unchecked(r),
        t,
    })
}

/// The VO's stereo rig for a scenario (true calibrations and rig pose, default parameters).
pub fn vo_stereo_scale(s: &Scenario) -> Result<slam::vo::stereo_scale::StereoScale> {
    let c = rig_calibration(s)?;
    Ok(slam::vo::stereo_scale::StereoScale::new(
        &c.left,
        &c.right,
        &c.r,
        &c.t,
        slam::vo::stereo_scale::StereoScaleConfig::default(),
    )?)
}

/// One frame's encoder windows as the SLAM reads them (cleared and refilled, so the runner keeps
/// one buffer): window length in seconds, left and right wheel speed in RPM, and an Ackermann
/// car's steering-encoder angle in degrees (none for a differential drive).
pub fn wheel_readings(tick: &sim::simulation::FrameTick, wheels: &mut Vec<WheelReading>) {
    wheels.clear();
    wheels.extend(tick.encoders.iter().map(|e| {
        let w = WheelReading::new(e.dt_s, e.left_rpm, e.right_rpm);
        match e.steer_deg {
            Some(d) => w.with_steer_deg(d),
            None => w,
        }
    }));
}

/// A rendered frame's gray plane as the image the SLAM is given (8-bit, row-major, the same
/// bytes); errors for an empty frame. The one conversion from `sim`'s image to `slam`'s.
pub fn gray(frame: &RenderedFrame) -> Result<GrayImage> {
    Ok(GrayImage::new(
        frame.width as usize,
        frame.height as usize,
        frame.gray.clone(),
    )?)
}

/// An estimator's pose (x, y, θ in its map frame, which starts at the robot's start pose) as a
/// world-frame pose for the robot's controller: start ⊕ estimate, with the start pose the
/// scenario gives the robot (what the robot itself is told, not measured truth).
pub fn believed_pose_in_world(
    start: &sim::spec::robot::StartPose,
    est: &nalgebra::Vector3<f64>,
) -> sim::robot::kinematics::Pose2 {
    let th0 = start.theta_deg.to_radians();
    let (s, c) = th0.sin_cos();
    sim::robot::kinematics::Pose2 {
        x_m: start.x_m + c * est.x - s * est.y,
        y_m: start.y_m + s * est.x + c * est.y,
        theta_rad: th0 + est.z,
    }
}

/// One frame's encoder windows of an Ackermann car as the SLAM reads them (cleared and
/// refilled): rear wheels and steering angle; empty for a differential drive.
pub fn ackermann_readings(
    tick: &sim::simulation::FrameTick,
    out: &mut Vec<slam::odometry::AckermannReading>,
) {
    out.clear();
    out.extend(tick.encoders.iter().filter_map(|e| {
        e.steer_deg
            .map(|steer_deg| slam::odometry::AckermannReading {
                wheels: WheelReading::new(e.dt_s, e.left_rpm, e.right_rpm),
                steer_deg,
            })
    }));
}

/// What the SLAM is told of a scenario's Ackermann car beyond the rear axle: the wheelbase and
/// the steering encoder's σ_δ (σ_δ² = σ² + q²/12 of its noise σ and quantization q), with yaw
/// weight `steer_weight` on the steering; `None` for a differential drive.
pub fn ackermann_config(
    s: &Scenario,
    steer_weight: f64,
) -> Option<slam::odometry::AckermannConfig> {
    let a = s.robot.kind.ackermann()?;
    Some(slam::odometry::AckermannConfig {
        wheelbase_m: a.wheelbase_m,
        steer_sigma_deg: (a.steer_sigma_deg.powi(2) + a.steer_resolution_deg.powi(2) / 12.0).sqrt(),
        steer_weight,
    })
}

/// The odometry model of a scenario's Ackermann car from its design values (rear wheel radius
/// and track, wheelbase, encoder σ; σ_δ² = σ² + q²/12), with yaw weight `steer_weight` on the
/// steering; `None` for a differential drive.
pub fn ackermann_model(
    s: &Scenario,
    steer_weight: f64,
) -> Result<Option<slam::odometry::AckermannModel>> {
    let Some(a) = ackermann_config(s, steer_weight) else {
        return Ok(None);
    };
    let geometry = slam::odometry::RobotGeometry {
        wheel_radius_m: s.robot.wheel_diameter_m / 2.0,
        track_m: s.robot.track_m,
    };
    Ok(Some(a.model(geometry, s.noise.encoder_sigma_rpm)?))
}
