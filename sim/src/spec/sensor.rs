//! The `camera: (sensor: (...))` section: exposure and auto exposure, cos⁴ vignetting, photon
//! and read noise, thin-lens defocus and MJPEG quality. Every effect is an `Option`, off by
//! default. The models (and the range checks) are in [`crate::sensor`] and its submodules.
//!
//! Units: seconds, grey levels 0–255, electrons, metres, µm.

use serde::{Deserialize, Serialize};

/// The `camera: (sensor: (...))` section. Every field defaults to "off"; with the default the
/// sensor is the identity (capture() returns radiance rounded and clamped to u8).
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SensorSpec {
    /// Exposure time and gain, fixed or automatic (`None` = brightness as rendered, exposure 0).
    #[serde(default)]
    pub exposure: Option<ExposureSpec>,
    /// cos⁴ vignetting (`None` = off).
    #[serde(default)]
    pub vignetting: Option<VignettingSpec>,
    /// Poisson shot noise and Gaussian read noise in electrons (`None` = noise-free).
    #[serde(default)]
    pub noise: Option<NoiseSpec>,
    /// Thin-lens defocus of the fixed-focus lens from the depth map (`None` = pinhole, sharp).
    #[serde(default)]
    pub defocus: Option<DefocusSpec>,
    /// MJPEG quality 1–100 of a JPEG encode + decode round trip (`None` = raw frames).
    #[serde(default)]
    pub jpeg_quality: Option<u32>,
}

/// The `exposure:` section.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ExposureSpec {
    /// Exposure time at which the renderer's grey levels are the output at gain 1, seconds
    /// (> 0). A modelling choice that sets the absolute scene brightness (module docs).
    pub nominal_exposure_s: f64,
    /// Fixed or automatic exposure.
    pub control: ExposureControl,
}

/// How exposure time and gain are set.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub enum ExposureControl {
    /// A fixed exposure time and gain (the camera's manual mode).
    Fixed {
        /// Exposure time, seconds (0 < t ≤ frame period).
        exposure_s: f64,
        /// Analog gain (≥ 1; default 1).
        #[serde(default = "one")]
        gain: f64,
    },
    /// Auto exposure: exposure time first, then gain, towards a target frame mean.
    Auto {
        /// Target mean grey level of the frame (0 < T < 255).
        target_mean: f64,
        /// Longest exposure time, seconds (≤ the frame period).
        max_exposure_s: f64,
        /// Shortest exposure time, seconds (default 100 µs, UVC's exposure step).
        #[serde(default = "min_exposure")]
        min_exposure_s: f64,
        /// Highest analog gain (≥ 1; default 1 = exposure only).
        #[serde(default = "one")]
        max_gain: f64,
        /// Time constant of the lag.
        time_constant: TimeConstant,
        /// Exposure of the first frame, seconds (default `nominal_exposure_s`, clamped to the
        /// bounds), at gain 1.
        #[serde(default)]
        initial_exposure_s: Option<f64>,
    },
}

/// The time constant τ of the auto-exposure lag.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
pub enum TimeConstant {
    /// τ in frames (≥ 0; 0 = no lag).
    Frames(f64),
    /// τ in seconds (≥ 0; 0 = no lag).
    Seconds(f64),
}

fn one() -> f64 {
    1.0
}

fn min_exposure() -> f64 {
    1e-4
}

/// The `vignetting:` section.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct VignettingSpec {
    /// k in V = 1 − k·(1 − cos⁴θ) (≥ 0; 1 = natural cos⁴; the gain must stay ≥ 0 at the
    /// corners).
    pub strength: f64,
}

/// The `noise:` section: electrons per full well and read noise.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseSpec {
    /// Full-well capacity in electrons, mapped to grey 255 at gain 1 (≥ 1; suggested 13 700,
    /// module docs).
    pub full_well_e: f64,
    /// Read noise σ in electrons (≥ 0; suggested 3, module docs).
    pub read_noise_e: f64,
}

/// The `defocus:` section.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct DefocusSpec {
    /// Distance the lens is focused at, metres (> the focal length).
    pub focus_distance_m: f64,
    /// f-number N = f / aperture diameter (> 0).
    pub f_number: f64,
    /// Pitch of one output pixel, µm (> 0; the focal length is fx·pitch).
    pub pixel_pitch_um: f64,
}
