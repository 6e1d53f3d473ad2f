//! Loop-closure settings ([`LoopClosureConfig`]) and the choice of graph odometry
//! ([`GraphOdometry`]); the defaults state where their values were measured.

use serde::{Deserialize, Serialize};

/// Loop-closure settings.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LoopClosureConfig {
    /// Close loops (needs a vocabulary). Off by default: on the thesis square the revisit (one
    /// planar wall in view, see the loop tests) barely improves the fused estimate; on the
    /// corridor loop every closed loop is a true revisit.
    pub enabled: bool,
    /// Bag-of-words similarity threshold (thesis: 0.85).
    pub min_score: f64,
    /// Keyframes this recent are never loop candidates.
    pub exclude_recent: usize,
    /// Minimum epipolar inliers of a loop candidate.
    pub min_inliers: usize,
    /// Minimum PnP inliers of a verified loop.
    pub min_pnp_inliers: usize,
    /// Minimum fraction of the landmark matches that are PnP inliers.
    pub min_inlier_ratio: f64,
    /// σ of a keypoint position, pixels (landmark depth σ and PnP weights).
    pub keypoint_sigma_px: f64,
    /// PnP inlier bound on the Mahalanobis residual (2 DOF; 99 %: 9.21).
    pub pnp_chi2: f64,
    /// A loop is a revisit: its translation is at most this long, metres.
    pub max_distance_m: f64,
    /// … and its heading change at most this large, degrees. On the thesis square, loops
    /// between views 16–20° apart (half the image shared, one planar wall) were measured 2–8 cm
    /// off along the lateral/rotation direction; views within 12° were within 1.3 cm.
    pub max_angle_deg: f64,
    /// χ²(3) gate of the loop pose against the graph's prediction (99.9 %: 16.27).
    pub gate_chi2: f64,
    /// Landmark-scale σ of a loop translation as a fraction of its length.
    pub sigma_scale_rel: f64,
    /// Minimum triangulation parallax of a landmark, degrees.
    pub min_parallax_deg: f64,
    /// Landmarks are re-triangulated against the keyframe this many keyframes later (a longer
    /// baseline than the consecutive pair, so better depth); 0 disables it.
    pub landmark_span: usize,
    /// … when the baseline to it is at least this long, metres.
    pub min_landmark_baseline_m: f64,
    /// Cauchy kernel width on loop edges (Mahalanobis units); 0 disables it.
    pub cauchy_width: f64,
    /// Which odometry the keyframe graph is built on.
    pub odometry: GraphOdometry,
    /// σ of smooth image-space error fields ([`super::loop_ba::systematic_fields`], pixels at
    /// the image edge) that a loop measurement's covariance carries besides keypoint noise,
    /// standing in for errors the noise model misses. On the thesis square those come from the
    /// landmark structure, not the images: with rendered depth the same loops are exact to
    /// 0.3 mm. 2 px makes the covariance consistent there: mean NEES 2.8 over the 26 revisit
    /// candidates that reached the window refinement, against 3 expected (noise alone: 9 to
    /// 817).
    pub model_error_px: f64,
}

/// The odometry whose keyframe poses and steps make the pose graph's nodes and edges.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum GraphOdometry {
    /// The fused estimate (visual heading + encoders), with the fusion's relative covariance.
    #[default]
    Fused,
    /// The thesis's §5.6 graph: the encoder-scaled VO path (visual heading, encoder
    /// translation), its steps weighted by the encoder covariance of Eq 5.6 with the visual
    /// heading's variance.
    Vo,
}

impl Default for LoopClosureConfig {
    fn default() -> Self {
        LoopClosureConfig {
            enabled: false,
            min_score: 0.85,
            exclude_recent: 10,
            min_inliers: 30,
            min_pnp_inliers: 12,
            min_inlier_ratio: 0.5,
            keypoint_sigma_px: 0.7,
            pnp_chi2: 9.21,
            max_distance_m: 0.8,
            max_angle_deg: 12.0,
            gate_chi2: 16.27,
            sigma_scale_rel: 0.03,
            min_parallax_deg: 0.3,
            landmark_span: 4,
            min_landmark_baseline_m: 0.15,
            cauchy_width: 2.0,
            odometry: GraphOdometry::Fused,
            model_error_px: 2.0,
        }
    }
}
