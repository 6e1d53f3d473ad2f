//! The serializable scenario: one RON file describing world, robot, camera, motion and noise.
//!
//! Frames and units: world x forward, y left, z up, metres; angles in degrees in the file
//! (`theta_deg`, `degrees`), radians inside the simulator. Every struct rejects unknown fields.

use std::collections::BTreeMap;
use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::camera::CameraSpec;
use crate::motion::MotionStep;
use crate::world::WorldSpec;

/// A complete scenario (one RON file).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Human-readable scenario name.
    pub name: String,
    /// Master seed; every noise source derives its own stream from it ([`crate::rng`]).
    pub seed: u64,
    /// The static world (walls, boxes, quads, floor, ceiling).
    pub world: WorldSpec,
    /// The differential-drive robot.
    #[serde(default)]
    pub robot: RobotSpec,
    /// The camera (write `camera: ()` for all defaults).
    pub camera: CameraSpec,
    /// The motion script, executed in order.
    pub motion: Vec<MotionStep>,
    /// Sensor noise and calibration errors.
    #[serde(default)]
    pub noise: NoiseSpec,
    /// Physics rate, Hz (≥ 100; default 200).
    #[serde(default = "default_physics_hz")]
    pub physics_hz: f64,
    /// Accuracy gates checked by the harness (`twin run --check`): metric name → bound.
    #[serde(default)]
    pub gates: BTreeMap<String, GateBound>,
    /// Configuration of the SLAM under test. Opaque to the simulator (which knows nothing of
    /// the SLAM); the harness reads it.
    /// `()` (the default) means the harness's defaults.
    #[serde(default = "unit_value")]
    pub slam: ron::Value,
    /// Directory against which relative paths (PNG textures) resolve: the scenario file's
    /// directory (set by the loader, not read from the file).
    #[serde(skip)]
    pub base_dir: PathBuf,
    /// Where the scenario came from (file path or a caller-given name), for error messages.
    #[serde(skip)]
    pub origin: String,
    /// The scenario's source text (set by the loader), so that the harness can parse its own
    /// sections with positions.
    #[serde(skip)]
    pub source: String,
    /// The limits the scenario is validated and simulated against (not read from the file; the
    /// harness's `--max-sim-seconds` sets [`super::Limits::max_sim_seconds`]).
    #[serde(skip)]
    pub limits: super::Limits,
}

/// A gate's bound on a metric.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
pub enum GateBound {
    /// The metric must not exceed this.
    Max(f64),
    /// The metric must be at least this.
    Min(f64),
    /// The metric must lie in [lo, hi].
    Range(f64, f64),
}

impl GateBound {
    /// Lower bound, if any.
    pub fn min(&self) -> Option<f64> {
        match *self {
            GateBound::Min(v) | GateBound::Range(v, _) => Some(v),
            GateBound::Max(_) => None,
        }
    }

    /// Upper bound, if any.
    pub fn max(&self) -> Option<f64> {
        match *self {
            GateBound::Max(v) | GateBound::Range(_, v) => Some(v),
            GateBound::Min(_) => None,
        }
    }
}

fn unit_value() -> ron::Value {
    ron::Value::Unit
}

fn default_physics_hz() -> f64 {
    200.0
}

/// The kind of vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize, Default)]
pub enum VehicleKind {
    /// Two driven wheels and a caster (thesis §2.3).
    #[default]
    DiffDrive,
    /// A car-like vehicle: bicycle kinematics about the rear axle ([`crate::robot::ackermann`]);
    /// `Kinematic` mode only.
    Ackermann {
        /// Rear-to-front axle distance L, metres (> 0).
        wheelbase_m: f64,
        /// Largest steering angle, degrees (in (0, 60]).
        max_steer_deg: f64,
        /// Steering rate limit, degrees per second (> 0).
        steer_rate_deg_s: f64,
        /// Steering-encoder quantization, degrees (default 360/4096).
        #[serde(default = "steer_res0")]
        steer_resolution_deg: f64,
        /// Steering-encoder noise σ, degrees (default 0.1).
        #[serde(default = "steer_sigma0")]
        steer_sigma_deg: f64,
    },
}

fn steer_res0() -> f64 {
    crate::robot::ackermann::STEER_RESOLUTION_DEG
}
fn steer_sigma0() -> f64 {
    crate::robot::ackermann::STEER_SIGMA_DEG
}

impl VehicleKind {
    /// The Ackermann geometry, `None` for a differential drive.
    pub fn ackermann(&self) -> Option<crate::robot::ackermann::AckermannSpec> {
        match *self {
            VehicleKind::DiffDrive => None,
            VehicleKind::Ackermann {
                wheelbase_m,
                max_steer_deg,
                steer_rate_deg_s,
                steer_resolution_deg,
                steer_sigma_deg,
            } => Some(crate::robot::ackermann::AckermannSpec {
                wheelbase_m,
                max_steer_deg,
                steer_rate_deg_s,
                steer_resolution_deg,
                steer_sigma_deg,
            }),
        }
    }
}

/// How the robot body moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, Default)]
pub enum RobotMode {
    /// Rapier rigid body driven by bounded wheel traction/grip impulses: wheels can slip and
    /// the robot stops at walls.
    #[default]
    Dynamic,
    /// Exact ideal differential drive (Eq 2.25–2.30): no slip, no collisions.
    Kinematic,
}

/// Start pose of the robot (axle midpoint on the floor).
#[derive(Debug, Clone, Copy, Deserialize, Serialize, Default)]
#[serde(deny_unknown_fields)]
pub struct StartPose {
    /// World x, metres.
    #[serde(default)]
    pub x_m: f64,
    /// World y, metres.
    #[serde(default)]
    pub y_m: f64,
    /// Heading (angle of body x from world x, counter-clockwise), degrees.
    #[serde(default)]
    pub theta_deg: f64,
}

/// Wheel-speed PID gains (thesis Appendix: kp 0.85, ki 0.01, kd 0.11 at 10 Hz).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PidSpec {
    /// Proportional gain, % duty per RPM.
    #[serde(default = "kp0")]
    pub kp: f64,
    /// Integral gain, % duty per (RPM·s).
    #[serde(default = "ki0")]
    pub ki: f64,
    /// Derivative gain, % duty per (RPM/s).
    #[serde(default = "kd0")]
    pub kd: f64,
    /// Minimum duty magnitude while driving, % (thesis 10).
    #[serde(default = "dmin0")]
    pub min_duty_pct: f64,
    /// Maximum duty magnitude, % (thesis 100).
    #[serde(default = "dmax0")]
    pub max_duty_pct: f64,
}

impl Default for PidSpec {
    fn default() -> Self {
        PidSpec {
            kp: kp0(),
            ki: ki0(),
            kd: kd0(),
            min_duty_pct: dmin0(),
            max_duty_pct: dmax0(),
        }
    }
}

/// The differential-drive robot (thesis §5.1: 80 mm wheels, DC motors with encoders).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    /// Nominal wheel diameter, metres (thesis 0.080).
    #[serde(default = "wheel_d0")]
    pub wheel_diameter_m: f64,
    /// Distance between the wheel contact points l_r, metres.
    #[serde(default = "track0")]
    pub track_m: f64,
    /// Wheel speed at 100 % duty, RPM.
    #[serde(default = "max_rpm0")]
    pub max_rpm: f64,
    /// Motor time constant (first-order response of wheel speed to duty), seconds (> 0).
    #[serde(default = "tau0")]
    pub motor_tau_s: f64,
    /// Encoder ticks per wheel revolution (thesis 1788).
    #[serde(default = "tpr0")]
    pub ticks_per_rev: u32,
    /// Body model.
    #[serde(default)]
    pub mode: RobotMode,
    /// Vehicle: the thesis's differential drive (default) or an Ackermann car whose rear axle
    /// (track `track_m`, wheels `wheel_diameter_m`) carries the encoders.
    #[serde(default)]
    pub kind: VehicleKind,
    /// Start pose.
    #[serde(default)]
    pub start: StartPose,
    /// Wheel–floor friction coefficient μ.
    #[serde(default = "mu0")]
    pub friction_mu: f64,
    /// Robot mass, kg.
    #[serde(default = "mass0")]
    pub mass_kg: f64,
    /// Fraction of the weight carried by the two drive wheels (rest on the caster), (0, 1].
    #[serde(default = "load0")]
    pub wheel_load_fraction: f64,
    /// Radius of the circular collision footprint centred on the axle midpoint, metres.
    #[serde(default = "radius0")]
    pub footprint_radius_m: f64,
    /// Wheel-speed controller.
    #[serde(default)]
    pub pid: PidSpec,
}

impl Default for RobotSpec {
    fn default() -> Self {
        RobotSpec {
            wheel_diameter_m: wheel_d0(),
            track_m: track0(),
            max_rpm: max_rpm0(),
            motor_tau_s: tau0(),
            ticks_per_rev: tpr0(),
            mode: RobotMode::default(),
            kind: VehicleKind::default(),
            start: StartPose::default(),
            friction_mu: mu0(),
            mass_kg: mass0(),
            wheel_load_fraction: load0(),
            footprint_radius_m: radius0(),
            pid: PidSpec::default(),
        }
    }
}

/// Sensor noise and calibration errors (the `noise:` section).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseSpec {
    /// σ of the Gaussian noise added to each measured wheel RPM (thesis 1.1440 RPM).
    #[serde(default = "sigma0")]
    pub encoder_sigma_rpm: f64,
    /// True wheel radius / nominal radius, (left, right): a calibration error the robot's
    /// odometry does not know about. (1.0, 1.0) = perfect.
    #[serde(default = "scale0")]
    pub wheel_radius_scale: (f64, f64),
    /// E_b of UMBmark (Borenstein & Feng 1996): the effective track (wheel contact distance) /
    /// the nominal `robot.track_m` the odometry assumes. 1.0 = perfect.
    #[serde(default = "one")]
    pub track_scale: f64,
    /// Floor roughness under the wheels and the caster: shakes the camera in pitch and roll
    /// (render side only; the physics stays planar). `None` = a perfectly flat floor.
    #[serde(default)]
    pub floor_bumps: Option<crate::floor::FloorBumpSpec>,
}

fn one() -> f64 {
    1.0
}

impl Default for NoiseSpec {
    fn default() -> Self {
        NoiseSpec {
            encoder_sigma_rpm: sigma0(),
            wheel_radius_scale: scale0(),
            track_scale: 1.0,
            floor_bumps: None,
        }
    }
}

fn kp0() -> f64 {
    0.85
}
fn ki0() -> f64 {
    0.01
}
fn kd0() -> f64 {
    0.11
}
fn dmin0() -> f64 {
    10.0
}
fn dmax0() -> f64 {
    100.0
}
fn wheel_d0() -> f64 {
    0.080
}
fn track0() -> f64 {
    0.20
}
fn max_rpm0() -> f64 {
    100.0
}
fn tau0() -> f64 {
    0.05
}
fn tpr0() -> u32 {
    1788
}
fn mu0() -> f64 {
    0.8
}
fn mass0() -> f64 {
    1.5
}
fn load0() -> f64 {
    0.8
}
fn radius0() -> f64 {
    0.12
}
fn sigma0() -> f64 {
    1.1440
}
fn scale0() -> (f64, f64) {
    (1.0, 1.0)
}
