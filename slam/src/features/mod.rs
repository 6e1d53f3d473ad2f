//! Feature front-end (thesis §4.1): FAST-9 corners ranked by Harris response and spread over a
//! grid, steered BRIEF descriptors, and brute-force Hamming matching.
//!
//! Pixel coordinates: origin at the top-left pixel centre, x right, y down (image frame).
//!
//! * [`fast`] — FAST-9 with OpenCV semantics (§4.1.2); [`spread`] — bucketing and caps.
//! * [`harris`] — Sobel, structure tensor, Harris / Shi–Tomasi (Eq 4.9–4.17);
//!   [`subpixel`] — `cornerSubPix`-style refinement.
//! * [`blur`] — separable smoothing; [`orientation`] — intensity centroid (Eq 4.20–4.22);
//!   [`brief`] — BRIEF / steered BRIEF (Eq 4.18–4.19, 4.23–4.24).
//! * [`matching`] — exact cross-checked Hamming matcher; [`guided`] — the same restricted to
//!   an epipolar band.

/// Separable smoothing, BRIEF's pre-filter (§4.1.3).
pub mod blur;
/// BRIEF and steered BRIEF descriptors (§4.1.3–4.1.4, Eq 4.18–4.19, 4.23–4.24).
pub mod brief;
/// FAST-9 corners with OpenCV's semantics (§4.1.2).
pub mod fast;
/// Hamming matching restricted to an epipolar band of a predicted F (beyond the thesis).
pub mod guided;
/// Harris and Shi–Tomasi corner responses (§4.1.1, Eq 4.9–4.17).
pub mod harris;
/// Brute-force Hamming matching of binary descriptors (§4.1.3).
pub mod matching;
/// Keypoint orientation by the intensity centroid (§4.1.4, Eq 4.20–4.22).
pub mod orientation;
/// Spreading FAST corners over the image, ranked by Harris (§4.1.1–4.1.2).
pub mod spread;
/// Sub-pixel corner refinement as OpenCV's `cornerSubPix`, for checkerboard corners (§5.3).
pub mod subpixel;

pub use blur::{smooth, Smoothing};
pub use brief::{BriefConfig, BriefExtractor, Described};
pub use fast::{detect_fast, fast_score};
pub use guided::{band_neighbours, match_guided, BandNeighbours};
pub use harris::{
    detect_harris, harris_at, response_image, sobel, HarrisConfig, ResponseKind, Window,
};
pub use matching::{
    match_descriptors, match_descriptors_with, nearest_neighbours, Match, MatchBackend, MatchConfig,
};
pub use orientation::compute_orientations;
pub use spread::{detect_fast_spread, detect_fast_spread_within, FastConfig};
pub use subpixel::{refine_corner, refine_corners, Refined, SubPixConfig, SubPixMethod};

use crate::{Descriptor, GrayImage, SlamError};

/// A detected keypoint.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Keypoint {
    /// Column in pixels (image frame, x right).
    pub x: f64,
    /// Row in pixels (image frame, y down).
    pub y: f64,
    /// Detector score (FAST: largest threshold that still makes it a corner).
    pub score: f32,
    /// Orientation in radians (intensity centroid, image frame); 0 until computed.
    pub angle: f32,
    /// Harris response used for ranking; 0 until computed.
    pub response: f32,
}

impl Keypoint {
    /// A keypoint with zero angle and response.
    pub fn new(x: f64, y: f64, score: f32) -> Self {
        Keypoint {
            x,
            y,
            score,
            angle: 0.0,
            response: 0.0,
        }
    }
}

/// Detection plus description settings.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct FeatureConfig {
    /// FAST and spreading (defaults: t = 20, NMS, 1000 keypoints, 8×6 grid).
    pub fast: FastConfig,
    /// BRIEF (defaults: S = 31, Gaussian σ = 2 px 7×7, steered).
    pub brief: BriefConfig,
}

/// Detects FAST corners, drops those too close to the border for the BRIEF patch, spreads and
/// caps the rest, and describes them with (steered) BRIEF; both outputs have the same length.
///
/// Builds the extractor (pattern) on every call; keep a [`FeatureExtractor`] to avoid that.
/// Errors: image smaller than 7×7 or than the patch size ([`SlamError::ImageTooSmall`]).
pub fn detect_and_describe(
    img: &GrayImage,
    cfg: &FeatureConfig,
) -> Result<(Vec<Keypoint>, Vec<Descriptor>), SlamError> {
    FeatureExtractor::new(*cfg)?.extract(img)
}

/// A reusable detector + descriptor (the BRIEF pattern is drawn once).
#[derive(Debug, Clone)]
pub struct FeatureExtractor {
    cfg: FeatureConfig,
    brief: BriefExtractor,
}

impl FeatureExtractor {
    /// Validates the configuration and draws the BRIEF pattern.
    pub fn new(cfg: FeatureConfig) -> Result<Self, SlamError> {
        Ok(FeatureExtractor {
            brief: BriefExtractor::new(cfg.brief)?,
            cfg,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &FeatureConfig {
        &self.cfg
    }

    /// Keypoints and descriptors of one image (see [`detect_and_describe`]).
    pub fn extract(&self, img: &GrayImage) -> Result<(Vec<Keypoint>, Vec<Descriptor>), SlamError> {
        fast::check_size(img, self.cfg.brief.patch_size.max(fast::FAST_MIN_SIDE))?;
        let kps = detect_fast_spread_within(img, &self.cfg.fast, self.brief.border())?;
        let d = self.brief.describe(img, &kps)?;
        Ok((d.keypoints, d.descriptors))
    }
}

#[cfg(test)]
mod tests;
