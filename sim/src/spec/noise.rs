//! The `noise:` section: encoder noise, the wheel-radius and track calibration errors the
//! robot's odometry does not know about (UMBmark's E_d, E_b), and floor roughness.
//!
//! Units: RPM, ratios, metres. The floor model that uses [`crate::spec::noise::FloorBumpSpec`] is [`crate::floor`].

use serde::{Deserialize, Serialize};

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
    pub floor_bumps: Option<FloorBumpSpec>,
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

fn sigma0() -> f64 {
    1.1440
}

fn scale0() -> (f64, f64) {
    (1.0, 1.0)
}

/// The `noise: (floor_bumps: Some((...)))` section.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FloorBumpSpec {
    /// σ of the floor heights at the lattice nodes, metres.
    pub height_rms_m: f64,
    /// Lattice spacing (correlation length of the heights), metres.
    pub length_m: f64,
    /// Distance from the wheel axle back to the caster contact, metres.
    pub caster_m: f64,
}
