//! The `robot:` section: the differential-drive robot of thesis §5.1 (80 mm wheels, DC motors
//! with encoders, wheel-speed PID) or an Ackermann car (§2.2), its start pose and body model.
//!
//! Frames and units: world x forward, y left, z up; metres, RPM, degrees in the file. The
//! kinematics that use these values are in [`crate::robot`].

use serde::{Deserialize, Serialize};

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
    STEER_RESOLUTION_DEG
}

fn steer_sigma0() -> f64 {
    STEER_SIGMA_DEG
}

impl VehicleKind {
    /// The Ackermann geometry, `None` for a differential drive.
    pub fn ackermann(&self) -> Option<AckermannSpec> {
        match *self {
            VehicleKind::DiffDrive => None,
            VehicleKind::Ackermann {
                wheelbase_m,
                max_steer_deg,
                steer_rate_deg_s,
                steer_resolution_deg,
                steer_sigma_deg,
            } => Some(AckermannSpec {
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

/// Default steering-encoder resolution, degrees: a 12-bit absolute magnetic encoder on the
/// steering shaft (4096 counts per turn, e.g. the AS5600 class of sensors): 360/4096.
pub const STEER_RESOLUTION_DEG: f64 = 360.0 / 4096.0;

/// Default steering-encoder noise σ, degrees: an assumption (no thesis value): about one count
/// of the 12-bit encoder, standing for sensor noise and linkage play between servo and wheels.
pub const STEER_SIGMA_DEG: f64 = 0.1;

fn resolution0() -> f64 {
    STEER_RESOLUTION_DEG
}

fn sigma0() -> f64 {
    STEER_SIGMA_DEG
}

/// The geometry and steering of an Ackermann vehicle (`robot.kind: Ackermann(...)`).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct AckermannSpec {
    /// Distance from the rear axle to the front axle L, metres (> 0).
    pub wheelbase_m: f64,
    /// Largest steering angle |δ|, degrees (0 < δ_max < 90).
    pub max_steer_deg: f64,
    /// Steering rate limit ρ, degrees per second (> 0).
    pub steer_rate_deg_s: f64,
    /// Steering-encoder quantization step, degrees (≥ 0; default 360/4096).
    #[serde(default = "resolution0")]
    pub steer_resolution_deg: f64,
    /// Steering-encoder noise σ, degrees (≥ 0; default 0.1).
    #[serde(default = "sigma0")]
    pub steer_sigma_deg: f64,
}
