//! Translation scale of the monocular VO from a stereo rig instead of the encoders (thesis §4.3.1
//! Eq 4.71, §4.3.3 Eq 4.108–4.119 applied to the VO of §5.6).
//!
//! Two-view geometry between keyframes k−1 and k gives `X_k = R X_{k−1} + s t̂` with an unknown
//! scale s. At every keyframe the stereo pair is rectified ([`crate::stereo::rectify_rig`]) and the
//! VO's inlier features are triangulated sparsely: the undistorted normalized point `n` of the left
//! camera maps to the rectified pixel `k_new · (r1_rect (n, 1))`, its S×S SAD block (Eq 4.117) is
//! searched along the same rectified row of the right image for d ∈ [1, max_disp), with the
//! uniqueness, left–right and sub-pixel checks of [`crate::stereo::block_match`], and
//! `Z = f b / d` (Eq 4.71) gives the point `P = r1_rectᵀ (Z (u − cx)/f, Z (v − cy)/f, Z)` in the
//! raw left camera frame.
//!
//! With a correspondence triangulated in both keyframes, `P_k − R P_{k−1} = s t̂` (3D–3D), so
//! each one votes `s_i = t̂ · (P_k − R P_{k−1})`; votes whose residual perpendicular to t̂ exceeds
//! `max_residual_m + max_residual_rel · Z` are outliers (wrong stereo matches). The scale is the
//! median vote, accepted when at least `min_points` votes remain and it is positive.
//!
//! The camera scale s is turned into the planar body distance the rest of the VO expects with the
//! mount, exactly as [`super::extrinsics::body_motion_from_camera`] relates them:
//! `t_b = −R_bc Rᵀ t̂ · s + (p_bc − R_b1b2 p_bc)`, distance `‖t_b,xy‖`.

//!
//! Files: `sparse` (the sparse stereo point of one feature), `vote` (the 3D–3D scale vote),
//! `body` (camera scale → planar body distance).

mod body;
mod sparse;
#[cfg(test)]
mod tests;
mod vote;

pub use body::{along, body_distance};

use nalgebra::{Matrix3, Rotation3, Vector2, Vector3};
use serde::{Deserialize, Serialize};

use super::extrinsics::CameraMount;
use crate::camera::Calibration;
use crate::error::SlamError;
use crate::image::GrayImage;
use crate::stereo::{rectify_rig, RectifiedRig};

/// Where the VO takes the length of its translation from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum ScaleSource {
    /// The encoder distance between keyframes (the thesis).
    #[default]
    Encoders,
    /// Stereo depth of the matched features (needs a rig, see [`StereoScale`]).
    Stereo,
}

/// Parameters of the sparse stereo triangulation and the scale vote.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StereoScaleConfig {
    /// Block side S (odd, 3–31).
    pub block: usize,
    /// Disparities searched: [1, max_disp).
    pub max_disp: i32,
    /// Minimum mean absolute horizontal gradient in the block, gray levels.
    pub min_texture: f64,
    /// Uniqueness margin: second-best cost (≥ 2 px away) must exceed (1 + u) × best.
    pub uniqueness: f64,
    /// Minimum consistent votes for a scale.
    pub min_points: usize,
    /// Absolute part of the outlier bound on the residual perpendicular to t̂, metres.
    pub max_residual_m: f64,
    /// Relative part (per metre of depth) of the outlier bound.
    pub max_residual_rel: f64,
}

impl Default for StereoScaleConfig {
    fn default() -> Self {
        StereoScaleConfig {
            block: 11,
            max_disp: 160,
            min_texture: 3.0,
            uniqueness: 0.1,
            min_points: 8,
            max_residual_m: 0.01,
            max_residual_rel: 0.02,
        }
    }
}

/// A rectified stereo pair of one keyframe.
#[derive(Debug, Clone)]
pub struct StereoView {
    left: GrayImage,
    right: GrayImage,
}

/// The stereo rig of the VO: rectification, sparse triangulation and the scale vote.
#[derive(Debug, Clone)]
pub struct StereoScale {
    rect: RectifiedRig,
    cfg: StereoScaleConfig,
    /// Keyframes whose scale came from stereo.
    pub scaled: usize,
    /// Keyframes where stereo gave no scale (too few consistent votes).
    pub failed: usize,
    /// The rectified pair of the current keyframe (the VO's last stored keyframe).
    prev: Option<StereoView>,
    /// The rectified pair of the keyframe being processed.
    pending: Option<StereoView>,
    /// The last planar distance obtained from stereo, the fallback when a vote fails.
    last_distance_m: Option<f64>,
}

impl StereoScale {
    /// A rig `X_r = R X_l + t` (metres) with both calibrations. Errors: invalid calibrations or
    /// configuration, or a rig that cannot be rectified.
    pub fn new(
        left: &Calibration,
        right: &Calibration,
        r: &Rotation3<f64>,
        t: &Vector3<f64>,
        cfg: StereoScaleConfig,
    ) -> Result<Self, SlamError> {
        if cfg.block.is_multiple_of(2) || !(3..=31).contains(&cfg.block) || cfg.max_disp < 4 {
            return Err(SlamError::InvalidParameter {
                name: "stereo_scale",
                reason: format!(
                    "block must be odd in [3, 31] and max_disp >= 4, got {} and {}",
                    cfg.block, cfg.max_disp
                ),
            });
        }
        let finite = [
            cfg.min_texture,
            cfg.uniqueness,
            cfg.max_residual_m,
            cfg.max_residual_rel,
        ];
        if !finite.iter().all(|v| v.is_finite() && *v >= 0.0) {
            return Err(SlamError::InvalidParameter {
                name: "stereo_scale",
                reason: "thresholds must be finite and non-negative".into(),
            });
        }
        Ok(StereoScale {
            rect: rectify_rig(left, right, r, t)?,
            cfg,
            scaled: 0,
            failed: 0,
            prev: None,
            pending: None,
            last_distance_m: None,
        })
    }

    /// The rectified rig.
    pub fn rig(&self) -> &RectifiedRig {
        &self.rect
    }

    /// Rectifies a raw (distorted) pair; errors when the sizes differ from the calibrations.
    pub fn view(&self, left: &GrayImage, right: &GrayImage) -> Result<StereoView, SlamError> {
        let (l, r) = self.rect.rectify_images(left, right)?;
        Ok(StereoView { left: l, right: r })
    }

    /// Rectifies the pair of the keyframe being processed (nothing when either image is missing
    /// or of the wrong size: that keyframe then gets no stereo scale).
    pub fn stage(&mut self, left: Option<&GrayImage>, right: Option<&GrayImage>) {
        self.pending = match (left, right) {
            (Some(l), Some(r)) => self.view(l, r).ok(),
            _ => None,
        };
    }

    /// The processed keyframe became the VO's reference keyframe: its pair is the next `prev`.
    pub fn commit(&mut self) {
        self.prev = self.pending.take();
    }

    /// The planar body distance between the stored keyframe and the one being processed, from
    /// the stereo scale of `motion`; when the vote fails, the last stereo distance, and before any
    /// stereo distance exists, `fallback_m`; zero when the two-view geometry found a pure rotation
    /// (a differential-drive robot turning in place).
    pub fn distance(
        &mut self,
        mount: &CameraMount,
        motion: &super::frontend::CameraMotion,
        fallback_m: f64,
    ) -> f64 {
        let s = match (self.prev.take(), self.pending.take()) {
            (Some(p), Some(c)) => {
                let (n1, n2) = &motion.inliers_normalized;
                let s = self.scale(&p, &c, &motion.r, &motion.t_unit, n1, n2);
                self.prev = Some(p);
                self.pending = Some(c);
                s
            }
            (p, c) => {
                self.prev = p;
                self.pending = c;
                self.failed += 1;
                None
            }
        };
        match s {
            Some(s) => {
                let d = body_distance(mount, &motion.r, &motion.t_unit, s);
                self.last_distance_m = Some(d);
                d
            }
            // Rotation only: the robot turned in place (differential drive), no translation.
            None if motion.pure_rotation => 0.0,
            None => self.last_distance_m.unwrap_or(fallback_m),
        }
    }

    /// The camera translation scale s of `X_2 = R X_1 + s t̂` from stereo points of the inlier
    /// correspondences `(n1, n2)` (undistorted normalized) in the views of both keyframes; `None`
    /// (and counted in `failed`) with fewer than `min_points` consistent votes or a non-positive
    /// median.
    pub fn scale(
        &mut self,
        prev: &StereoView,
        cur: &StereoView,
        r: &Matrix3<f64>,
        t_unit: &Vector3<f64>,
        n1: &[Vector2<f64>],
        n2: &[Vector2<f64>],
    ) -> Option<f64> {
        let pairs = n1
            .iter()
            .zip(n2)
            .filter_map(|(a, b)| Some((self.point(prev, a)?, self.point(cur, b)?)));
        let s = vote::median_scale(pairs, r, t_unit, &self.cfg);
        match s {
            Some(_) => self.scaled += 1,
            None => self.failed += 1,
        }
        s
    }
}
