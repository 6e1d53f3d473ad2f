//! Configuration of the VSLAM ([`super::vslam::Vslam`]): keyframe selection, the robot's
//! design values, the front-end, the fusion's noise model (VO heading σ measured on the thesis
//! square), the translation scale source and loop closure; and the thesis's own pipeline as a
//! preset ([`VslamConfig::thesis`]).

use serde::{Deserialize, Serialize};

use super::extrinsics::CameraMount;
use super::frontend::FrontendConfig;
use super::loops::{GraphOdometry, LoopClosureConfig, LoopInformation, StepCovariance};
use super::lost::RelocConfig;
use super::stereo_scale::ScaleSource;
use crate::geometry::two_view::{Solver, TwoViewConfig};
use crate::odometry::AckermannConfig;

/// Plausible nominal wheel radii, metres: 5 mm to 1 m (the thesis robot's is 40 mm). Outside
/// this range the odometry's metres per tick under- or overflow the pose arithmetic.
pub const WHEEL_RADIUS_RANGE_M: (f64, f64) = (0.005, 1.0);

/// Plausible tracks (distance between the wheel contact points), metres: 2 cm to 5 m. A track of
/// 1e-320 m makes every heading change infinite.
pub const TRACK_RANGE_M: (f64, f64) = (0.02, 5.0);

/// Configuration of the VSLAM.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VslamConfig {
    /// Every `stride`-th frame is a keyframe (thesis: 10 at 10 Hz → 1 Hz).
    pub stride: usize,
    /// An extra keyframe is taken as soon as the encoders say the robot turned this much since
    /// the last one, degrees (0 disables): at the thesis's 1 Hz an in-place turn sweeps half the
    /// field of view between keyframes and the views stop overlapping.
    pub max_keyframe_rotation_deg: f64,
    /// Nominal wheel radius, metres (thesis: 0.040).
    pub wheel_radius_m: f64,
    /// Track width, metres.
    pub track_m: f64,
    /// Encoder noise σ per wheel and window, RPM (thesis: 1.144).
    pub encoder_sigma_rpm: f64,
    /// A car-like vehicle (thesis §2.2): wheelbase and steering encoder σ. With it, each wheel
    /// window that carries a steering angle is predicted by the Ackermann odometry
    /// ([`crate::odometry::AckermannModel`], the rear axle of `wheel_radius_m` and `track_m`);
    /// windows without one, and every window when this is `None` (a differential drive), by the
    /// differential-drive model.
    pub ackermann: Option<AckermannConfig>,
    /// Camera mount on the body (design values).
    pub mount: CameraMount,
    /// Visual front-end.
    pub frontend: FrontendConfig,
    /// Fuse the visual heading changes (false: the fused estimate is the odometry).
    pub fuse: bool,
    /// σ of a visual heading change, degrees (σ₀ below).
    pub vo_heading_sigma_deg: f64,
    /// … plus this fraction of the heading change itself (a turn's VO heading error grows with
    /// the rotation): σ² = σ₀² + (k·|Δθ|)². Defaults σ₀ 0.03°, k 0.01 from the thesis square's
    /// 380 keyframe steps over 5 seeds: the VO heading error had σ 0.022° between keyframes
    /// while driving and 0.12° over the 12° steps of a turn.
    pub vo_heading_sigma_rel: f64,
    /// σ of the VO translation direction, degrees: the lateral error of a VO step is its length
    /// times this (thesis square, 252 driving keyframe steps: 4.9 mm lateral per 79 mm step,
    /// 3.6°). Used for the VO graph's step covariance ([`super::loops::GraphOdometry::Vo`]).
    pub vo_direction_sigma_deg: f64,
    /// χ² gate of the visual update (1 DOF).
    pub gate_chi2: f64,
    /// A visual rotation tilted more than this out of the floor plane is rejected, degrees.
    pub max_tilt_deg: f64,
    /// Scale the VO translation by the encoder distance (false reproduces the thesis's first
    /// attempt with unit scale per keyframe — a deliberately broken configuration).
    pub encoder_scale: bool,
    /// With `encoder_scale`, re-estimate the visual heading change given the encoder
    /// translation ([`super::planar::refine_heading`]); false keeps the two-view rotation's
    /// heading, as the thesis did.
    pub refine_heading: bool,
    /// Where the translation length comes from when `encoder_scale` is on (stereo needs a rig,
    /// see [`Vslam::with_stereo`]; without one the encoders are used).
    pub scale: ScaleSource,
    /// Loop closure (active when a vocabulary is given, see [`Vslam::with_vocabulary`]).
    pub loop_closure: LoopClosureConfig,
    /// Tracking-loss detection and relocalization ([`super::lost`]; off by default).
    pub relocalization: RelocConfig,
}

impl Default for VslamConfig {
    fn default() -> Self {
        VslamConfig {
            stride: 10,
            max_keyframe_rotation_deg: 12.0,
            wheel_radius_m: 0.04,
            track_m: 0.20,
            encoder_sigma_rpm: 1.144,
            ackermann: None,
            mount: CameraMount::default(),
            frontend: FrontendConfig::default(),
            fuse: true,
            vo_heading_sigma_deg: 0.03,
            vo_heading_sigma_rel: 0.01,
            vo_direction_sigma_deg: 3.6,
            gate_chi2: 10.83,
            max_tilt_deg: 5.0,
            encoder_scale: true,
            refine_heading: true,
            scale: ScaleSource::Encoders,
            loop_closure: LoopClosureConfig::default(),
            relocalization: RelocConfig::default(),
        }
    }
}

impl VslamConfig {
    /// The thesis's own pipeline (§5.5–5.6 and its Appendix C code), every other field at its
    /// default (the robot's design values, the features the default vocabulary was trained with):
    /// - a keyframe every 10th frame of the 10 Hz camera and no other (§5.6: "frames were
    ///   processed every 1 second");
    /// - FAST + BRIEF matched by Hamming distance with cross-check (App. C lines 12–15, 44–48;
    ///   already the defaults);
    /// - the 8-point F (§5.5: "the 8-point fundamental matrix algorithm was used") in RANSAC
    ///   with a 0.5 px threshold and confidence 0.999 (App. C line 58,
    ///   `findFundamentalMat(p1, p2, FM_RANSAC, 0.5, 0.999)`), E = KᵀFK (Eq 5.1) and the pose
    ///   from E (App. C lines 87–89) with no nonlinear refinement;
    /// - the translation direction scaled by the encoder distance (§5.6, Figure 36), the
    ///   heading from the two-view rotation (no heading refinement) and no fusion: the estimate
    ///   is the VO path;
    /// - loop closure by bag-of-words similarity ≥ 0.85 (§5.5) on a pose graph over the VO path
    ///   whose odometry edges carry the dead-reckoning covariance (Eq 5.4–5.6), whose loop edges
    ///   carry the identity camera covariance (§5.6, in the thesis's centimetres and radians)
    ///   and which is solved by plain Gauss–Newton (Eq 5.11, no robust kernel).
    ///
    /// Not reproduced: the thesis's OpenCV FAST threshold 10 and unsteered BRIEF (the default
    /// vocabulary was trained on this project's features), and OpenCV's RANSAC error (the larger
    /// of the two point-to-epipolar-line distances, where this project thresholds the Sampson
    /// distance, ≈ 1/√2 of it).
    pub fn thesis() -> Self {
        let d = VslamConfig::default();
        VslamConfig {
            stride: 10,
            max_keyframe_rotation_deg: 0.0,
            frontend: FrontendConfig {
                two_view: TwoViewConfig {
                    solver: Solver::EightPointF,
                    threshold_px: 0.5,
                    confidence: 0.999,
                    refine: false,
                    ..d.frontend.two_view
                },
                ..d.frontend
            },
            fuse: false,
            encoder_scale: true,
            refine_heading: false,
            scale: ScaleSource::Encoders,
            loop_closure: LoopClosureConfig {
                enabled: true,
                min_score: 0.85,
                cauchy_width: 0.0,
                odometry: GraphOdometry::Vo,
                step_covariance: StepCovariance::DeadReckoning,
                information: LoopInformation::Identity { unit_m: 0.01 },
                ..d.loop_closure
            },
            ..d
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::features::matching::MatchConfig;
    use crate::features::FeatureConfig;

    #[test]
    fn the_thesis_preset_has_the_thesis_values() {
        let t = VslamConfig::thesis();
        // §5.6: every 10th frame of the 10 Hz camera, and no turn keyframes.
        assert_eq!(t.stride, 10);
        assert_eq!(t.max_keyframe_rotation_deg, 0.0);
        // §5.5 and App. C line 58: 8-point F, RANSAC 0.5 px, p = 0.999, E = KᵀFK, no refinement.
        let tv = &t.frontend.two_view;
        assert_eq!(tv.solver, Solver::EightPointF);
        assert_eq!(tv.threshold_px, 0.5);
        assert_eq!(tv.confidence, 0.999);
        assert!(!tv.refine);
        // FAST + BRIEF, Hamming cross-check below 40 bits (App. C lines 12–15, 44–48).
        assert_eq!(t.frontend.features, FeatureConfig::default());
        assert_eq!(t.frontend.matching, MatchConfig::default());
        assert!(t.frontend.matching.cross_check);
        assert_eq!(t.frontend.matching.max_distance, 40);
        // §5.6, Figure 36: encoder scale, the two-view heading as it is, no fusion.
        assert!(t.encoder_scale && !t.refine_heading && !t.fuse);
        assert_eq!(t.scale, ScaleSource::Encoders);
        // §5.5–5.6: BoW ≥ 0.85, the graph on the VO path weighted by Eq 5.6, identity camera
        // covariance on loop edges (centimetres, radians), Gauss–Newton without a kernel.
        let lc = &t.loop_closure;
        assert!(lc.enabled);
        assert_eq!(lc.min_score, 0.85);
        assert_eq!(lc.odometry, GraphOdometry::Vo);
        assert_eq!(lc.step_covariance, StepCovariance::DeadReckoning);
        assert_eq!(lc.information, LoopInformation::Identity { unit_m: 0.01 });
        assert_eq!(lc.cauchy_width, 0.0);
        // The robot's design values are the defaults (the harness fills in the scenario's).
        let d = VslamConfig::default();
        assert_eq!(t.wheel_radius_m, d.wheel_radius_m);
        assert_eq!(t.track_m, d.track_m);
        assert_eq!(t.encoder_sigma_rpm, d.encoder_sigma_rpm);
        assert_eq!(t.mount, d.mount);
    }

    #[test]
    fn the_default_keeps_the_project_pipeline() {
        let d = VslamConfig::default();
        assert!(d.refine_heading && d.fuse && !d.loop_closure.enabled);
        assert_eq!(d.loop_closure.step_covariance, StepCovariance::Model);
        assert_eq!(d.loop_closure.information, LoopInformation::Estimated);
        assert_eq!(d.max_keyframe_rotation_deg, 12.0);
        assert_eq!(d.frontend.two_view.solver, Solver::Gric);
        assert!(d.frontend.two_view.refine);
    }
}
