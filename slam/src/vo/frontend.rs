//! The visual front-end of the VO (thesis §5.5): FAST + BRIEF on a keyframe, Hamming matching
//! against the previous keyframe, two-view geometry (F, E or H chosen by GRIC) with RANSAC, and the
//! relative camera motion (R, unit t). Tracking loss is a value, never a panic or a NaN.

use nalgebra::{Matrix3, Vector2, Vector3};
use serde::{Deserialize, Serialize};

use crate::camera::Calibration;
use crate::descriptor::Descriptor;
use crate::features::matching::{match_descriptors, MatchConfig};
use crate::features::{detect_and_describe, FeatureConfig};
use crate::geometry::two_view::{estimate_two_view, ModelKind, TwoViewConfig};
use crate::image::GrayImage;

/// What a keyframe keeps for matching: keypoint pixel positions and their descriptors.
#[derive(Debug, Clone, Default)]
pub struct KeyframeFeatures {
    /// Keypoint positions, pixels (distorted image coordinates).
    pub points_px: Vec<Vector2<f64>>,
    /// One descriptor per keypoint.
    pub descriptors: Vec<Descriptor>,
}

/// Why the visual estimate of a keyframe pair was not used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum LostReason {
    /// Too few keypoints in the image (blank or textureless view).
    FewFeatures,
    /// Too few descriptor matches.
    FewMatches,
    /// RANSAC found too few inliers or the geometry was degenerate.
    FewInliers,
    /// Rotation only: the translation direction is unobservable.
    PureRotation,
    /// The estimate is not a plausible ground-robot motion (out-of-plane rotation).
    Implausible,
}

/// Configuration of the front-end.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FrontendConfig {
    /// Keypoints and descriptors.
    pub features: FeatureConfig,
    /// Descriptor matching.
    pub matching: MatchConfig,
    /// Two-view geometry (solver, RANSAC threshold, confidence).
    pub two_view: TwoViewConfig,
    /// Minimum keypoints for a usable view.
    pub min_features: usize,
    /// Minimum matches before geometry is attempted.
    pub min_matches: usize,
}

impl Default for FrontendConfig {
    fn default() -> Self {
        FrontendConfig {
            features: FeatureConfig::default(),
            matching: MatchConfig::default(),
            two_view: TwoViewConfig::default(),
            min_features: 30,
            min_matches: 20,
        }
    }
}

/// A relative camera motion between two keyframes: X_2 = R X_1 + s·t̂ for an unknown scale s.
#[derive(Debug, Clone)]
pub struct CameraMotion {
    /// Rotation from camera 1 to camera 2 coordinates.
    pub r: Matrix3<f64>,
    /// Unit translation (zero if pure rotation).
    pub t_unit: Vector3<f64>,
    /// The model GRIC (or the configured solver) used.
    pub model: ModelKind,
    /// Inlier count.
    pub inliers: usize,
    /// Translation direction unobservable.
    pub pure_rotation: bool,
    /// Inlier correspondences in ideal normalized coordinates (view 1, view 2).
    pub inliers_normalized: (Vec<Vector2<f64>>, Vec<Vector2<f64>>),
    /// The same inliers as feature indices (into view 1's and view 2's keypoints).
    pub inlier_pairs: Vec<(usize, usize)>,
}

/// Detects and describes the keyframe's features.
pub fn extract(image: &GrayImage, cfg: &FrontendConfig) -> Result<KeyframeFeatures, LostReason> {
    let (kps, descriptors) =
        detect_and_describe(image, &cfg.features).map_err(|_| LostReason::FewFeatures)?;
    if kps.len() < cfg.min_features {
        return Err(LostReason::FewFeatures);
    }
    let points_px = kps.iter().map(|k| Vector2::new(k.x, k.y)).collect();
    Ok(KeyframeFeatures {
        points_px,
        descriptors,
    })
}

/// Matches two keyframes and estimates their relative camera motion.
pub fn relative_motion(
    a: &KeyframeFeatures,
    b: &KeyframeFeatures,
    cal: &Calibration,
    cfg: &FrontendConfig,
) -> Result<CameraMotion, LostReason> {
    let matches = match_descriptors(&a.descriptors, &b.descriptors, &cfg.matching);
    if matches.len() < cfg.min_matches {
        return Err(LostReason::FewMatches);
    }
    let p1: Vec<Vector2<f64>> = matches.iter().map(|m| a.points_px[m.query]).collect();
    let p2: Vec<Vector2<f64>> = matches.iter().map(|m| b.points_px[m.train]).collect();
    let tv =
        estimate_two_view(&p1, &p2, cal, cal, &cfg.two_view).map_err(|_| LostReason::FewInliers)?;
    if !tv.r.iter().all(|v| v.is_finite()) || !tv.t_unit.iter().all(|v| v.is_finite()) {
        return Err(LostReason::FewInliers);
    }
    let (n1, n2) = p1
        .iter()
        .zip(&p2)
        .zip(&tv.inliers)
        .filter(|(_, &ok)| ok)
        .map(|((a, b), _)| (cal.pixel_to_normalized(*a), cal.pixel_to_normalized(*b)))
        .unzip();
    let inlier_pairs = matches
        .iter()
        .zip(&tv.inliers)
        .filter(|(_, &ok)| ok)
        .map(|(m, _)| (m.query, m.train))
        .collect();
    Ok(CameraMotion {
        r: tv.r,
        t_unit: tv.t_unit,
        model: tv.model,
        inliers: tv.n_inliers,
        pure_rotation: tv.pure_rotation,
        inliers_normalized: (n1, n2),
        inlier_pairs,
    })
}
