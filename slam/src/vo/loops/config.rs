//! Loop-closure settings ([`LoopClosureConfig`]), the choice of graph odometry
//! ([`GraphOdometry`]), of its step covariance ([`StepCovariance`]) and of the loop edges'
//! information ([`LoopInformation`]); the defaults state where their values were measured.
//!
//! Units: edge translations in metres, headings in radians (x–y–θ order, the frame of the
//! edge's first node), so a covariance is in m², m·rad and rad².

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::SlamError;
use crate::graph::{Method, RobustKernel, SolverOptions};

/// Which covariance the consistency gate gives the graph's predicted loop motion.
///
/// Measured on `umbmark` (10 laps, seeds 1–3, some 580 loops each), with the certainty gate of
/// the revisit test in both:
/// - `Chain`: lap-10 end errors 1.79 / 1.01 / 1.12 cm, final ATE 1.06 / 0.66 / 0.83 cm,
///   16 / 18 / 24 loops off by more than 5 cm / 2° (the worst 21.9 cm, 7.4°);
/// - `Graph`: 13 / 13 / 16 such loops (the worst 13.5 cm, 3.7°), but the last revisits of the
///   start refused: lap-10 end errors 3.42 / 6.89 / 0.95 cm, ATE 1.08 / 0.90 / 0.78 cm.
///
/// The solved graph's marginal would be the right covariance if the loop edges were
/// independent. Consecutive loops re-observe the same landmarks from neighbouring keyframes, so
/// hundreds of them overstate what the graph knows and true revisits fail the gate. The
/// default stays `Chain`, which ignores the loops already closed and so errs the other way.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum GateCovariance {
    /// Compounded along the odometry chain between the two keyframes (Eq 5.6).
    Chain,
    /// The solved graph's marginal covariance of the relative pose once a loop is closed
    /// ([`crate::graph::marginals`]); the chain before.
    Graph,
}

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
    /// The covariance of that prediction (see [`GateCovariance`]).
    pub gate_covariance: GateCovariance,
    /// Landmark-scale σ of a loop translation as a fraction of its length.
    pub sigma_scale_rel: f64,
    /// Minimum triangulation parallax of a landmark, degrees.
    pub min_parallax_deg: f64,
    /// Landmarks are re-triangulated against the keyframe this many keyframes later (a longer
    /// baseline than the consecutive pair, so better depth); 0 disables it.
    pub landmark_span: usize,
    /// … when the baseline to it is at least this long, metres.
    pub min_landmark_baseline_m: f64,
    /// Cauchy kernel width on loop edges (Mahalanobis units); 0 disables it (plain
    /// Gauss–Newton, the thesis's Eq 5.11).
    pub cauchy_width: f64,
    /// Which odometry the keyframe graph is built on.
    pub odometry: GraphOdometry,
    /// The covariance of the graph's odometry edges.
    pub step_covariance: StepCovariance,
    /// The information matrix of a loop edge.
    pub information: LoopInformation,
    /// σ of smooth image-space error fields ([`super::ba::systematic_fields`], pixels at
    /// the image edge) that a loop measurement's covariance carries besides keypoint noise,
    /// standing in for errors the noise model misses. On the thesis square those come from the
    /// landmark structure, not the images: with rendered depth the same loops are exact to
    /// 0.3 mm. 2 px makes the covariance consistent there: mean NEES 2.8 over the 26 revisit
    /// candidates that reached the window refinement, against 3 expected (noise alone: 9 to
    /// 817).
    pub model_error_px: f64,
    /// A loop is closed only when it is this certain: 1σ of its position along its least
    /// certain direction at most this long, metres (`None`: no bound). Closing only loops whose
    /// 2σ extent fits a tolerance (e.g. #10's true loop, within 5 cm and 2°: `Some(0.025)` and
    /// `Some(1.0)`) trades recall for precision; it is only as good as the loop covariance.
    pub max_sigma_m: Option<f64>,
    /// … and 1σ of its heading at most this large, degrees (`None`: no bound).
    pub max_sigma_deg: Option<f64>,
    /// Bound on a new loop edge's χ² (3 DOF) in the graph solved with it; a loop above it is
    /// taken out again (`None`: no such check; e.g. `Some(16.27)`, 99.9 %).
    pub residual_chi2: Option<f64>,
    /// Deferred solves (#15 item 4): a new loop edge whose χ² (3 DOF) at the current estimate
    /// is at most this is added to the graph without solving it, since the estimate already
    /// agrees with it; the graph is solved, with every edge added since, at the next loop above
    /// the bound, at a relocalization and at the end of the sequence (`None`: solve at every
    /// loop). Drift since the last solve raises the next loop's χ², so solves follow the drift,
    /// not the loop count: on a many-lap run most revisits agree and the cost of re-solving a
    /// growing graph at each of them goes. E.g. `Some(2.37)`, the χ²(3) median.
    pub defer_chi2: Option<f64>,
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

/// The covariance of a keyframe-to-keyframe odometry edge.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum StepCovariance {
    /// The graph odometry's own model: the fusion's relative covariance
    /// ([`GraphOdometry::Fused`]), or the encoder covariance with the visual heading's variance and
    /// the VO direction error ([`GraphOdometry::Vo`]).
    #[default]
    Model,
    /// The dead-reckoning covariance of the step, whatever the path: Eq 5.4–5.6 propagated over
    /// the step's encoder windows from zero at the previous keyframe (the thesis's §5.6 weights,
    /// "the inverse of covariance matrix in Eq. (5.6) was used as the weighting factor").
    DeadReckoning,
}

/// The information matrix Ω of a verified loop edge.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub enum LoopInformation {
    /// The inverse of the loop measurement's covariance (window refinement, systematic image
    /// errors and landmark scale; see the parent module).
    #[default]
    Estimated,
    /// The thesis's §5.6 camera covariance: the identity "since camera noise model is unknown",
    /// with translations measured in `unit_m` metres and headings in radians, i.e.
    /// Ω = diag(1/unit_m², 1/unit_m², 1) in the graph's SI units. The thesis measured in
    /// centimetres (ground truth, wheel perimeter 25.1327 cm, RMSE), so its identity is
    /// `unit_m: 0.01`; with `unit_m: 1.0` Ω is the identity in metres.
    Identity {
        /// The length unit of the identity covariance, metres (> 0).
        unit_m: f64,
    },
}

impl LoopInformation {
    /// Ω of a loop edge whose measurement has covariance `cov` (`None` when that covariance is
    /// not invertible and the estimate is asked for).
    pub fn information(&self, cov: &Matrix3<f64>) -> Option<Matrix3<f64>> {
        match *self {
            LoopInformation::Estimated => match cov.try_inverse() {
                Some(m) if m.iter().all(|v| v.is_finite()) => Some((m + m.transpose()) * 0.5),
                _ => None,
            },
            LoopInformation::Identity { unit_m } => {
                let w = 1.0 / (unit_m * unit_m);
                Some(Matrix3::from_diagonal(&Vector3::new(w, w, 1.0)))
            }
        }
    }
}

/// The smallest `min_pnp_inliers` ([`LoopClosureConfig::validate`]): the window refinement of a
/// loop needs 3 landmarks, and a smaller bound would let the longer-baseline re-triangulation
/// replace a keyframe's landmarks by fewer than that (by none at 0).
const MIN_PNP_INLIERS: usize = 3;

/// A real setting's check: its name, its value (`None`: an optional bound not set, or a variant
/// without the field), whether a value is in range, and the range in words.
type RealCheck = (&'static str, Option<f64>, fn(f64) -> bool, &'static str);

/// A value for an error message: plain, or in exponent form when plain would be very long
/// (1e-320 or 1e300).
fn shown(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e9).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

impl LoopClosureConfig {
    /// Checks every numeric setting against its range, whether loop closure is enabled or not,
    /// and names the first it finds out of range (`loop_closure.<field>`, the range and the
    /// value, as [`SlamError::InvalidParameter`]). NaN fails every range. The ranges:
    /// - probabilities and fractions: `min_score` (a bag-of-words similarity, Eq 3.47, is in
    ///   [0, 1]), `min_inlier_ratio` and `sigma_scale_rel` within [0, 1];
    /// - χ² bounds, finite and > 0: `pnp_chi2`, `gate_chi2`, `residual_chi2`, `defer_chi2`
    ///   (when `Some`);
    /// - bounds on lengths and σ, finite and > 0: `max_distance_m`, `max_sigma_m` and
    ///   `max_sigma_deg` (when `Some`);
    /// - σ whose square weights or inflates a covariance, bounded both ways so that it neither
    ///   over- nor underflows: `keypoint_sigma_px` within [0.001, 100] px, `model_error_px`
    ///   within [0, 100] px (0: keypoint noise alone), the identity information's `unit_m`
    ///   within [1e-6, 1000] m (a micrometre to a kilometre; the thesis's is 0.01);
    /// - angles: `max_angle_deg` within (0, 180] (a heading change is at most 180°),
    ///   `min_parallax_deg` within [0, 180);
    /// - finite and ≥ 0, where 0 means "none": `min_landmark_baseline_m` (any baseline),
    ///   `cauchy_width` (no kernel);
    /// - counts: `min_inliers` ≥ 1, `min_pnp_inliers` ≥ 3 (the window refinement's minimum);
    ///   `exclude_recent` and `landmark_span` (0: off) take any value.
    pub fn validate(&self) -> Result<(), SlamError> {
        let positive = |v: f64| v.is_finite() && v > 0.0;
        let non_negative = |v: f64| v.is_finite() && v >= 0.0;
        let unit = |v: f64| (0.0..=1.0).contains(&v);
        const POSITIVE: &str = "finite and > 0";
        const NON_NEGATIVE: &str = "finite and ≥ 0";
        const UNIT: &str = "within [0, 1]";
        let unit_m = match self.information {
            LoopInformation::Identity { unit_m } => Some(unit_m),
            LoopInformation::Estimated => None,
        };
        let reals: &[RealCheck] = &[
            ("loop_closure.min_score", Some(self.min_score), unit, UNIT),
            (
                "loop_closure.min_inlier_ratio",
                Some(self.min_inlier_ratio),
                unit,
                UNIT,
            ),
            (
                "loop_closure.keypoint_sigma_px",
                Some(self.keypoint_sigma_px),
                |v| (1e-3..=100.0).contains(&v),
                "within [0.001, 100] px",
            ),
            (
                "loop_closure.pnp_chi2",
                Some(self.pnp_chi2),
                positive,
                POSITIVE,
            ),
            (
                "loop_closure.max_distance_m",
                Some(self.max_distance_m),
                positive,
                POSITIVE,
            ),
            (
                "loop_closure.max_angle_deg",
                Some(self.max_angle_deg),
                |v| v > 0.0 && v <= 180.0,
                "within (0, 180] degrees",
            ),
            (
                "loop_closure.gate_chi2",
                Some(self.gate_chi2),
                positive,
                POSITIVE,
            ),
            (
                "loop_closure.sigma_scale_rel",
                Some(self.sigma_scale_rel),
                unit,
                UNIT,
            ),
            (
                "loop_closure.min_parallax_deg",
                Some(self.min_parallax_deg),
                |v| (0.0..180.0).contains(&v),
                "within [0, 180) degrees",
            ),
            (
                "loop_closure.min_landmark_baseline_m",
                Some(self.min_landmark_baseline_m),
                non_negative,
                NON_NEGATIVE,
            ),
            (
                "loop_closure.cauchy_width",
                Some(self.cauchy_width),
                non_negative,
                "finite and ≥ 0 (0: no kernel)",
            ),
            (
                "loop_closure.information.unit_m",
                unit_m,
                |v| (1e-6..=1e3).contains(&v),
                "within [1e-6, 1000] metres",
            ),
            (
                "loop_closure.model_error_px",
                Some(self.model_error_px),
                |v| (0.0..=100.0).contains(&v),
                "within [0, 100] px",
            ),
            (
                "loop_closure.max_sigma_m",
                self.max_sigma_m,
                positive,
                POSITIVE,
            ),
            (
                "loop_closure.max_sigma_deg",
                self.max_sigma_deg,
                positive,
                POSITIVE,
            ),
            (
                "loop_closure.residual_chi2",
                self.residual_chi2,
                positive,
                POSITIVE,
            ),
            (
                "loop_closure.defer_chi2",
                self.defer_chi2,
                positive,
                POSITIVE,
            ),
        ];
        for &(name, v, ok, range) in reals {
            if let Some(v) = v.filter(|&v| !ok(v)) {
                return Err(SlamError::InvalidParameter {
                    name,
                    reason: format!("must be {range}, got {}", shown(v)),
                });
            }
        }
        for (name, v, min) in [
            ("loop_closure.min_inliers", self.min_inliers, 1),
            (
                "loop_closure.min_pnp_inliers",
                self.min_pnp_inliers,
                MIN_PNP_INLIERS,
            ),
        ] {
            if v < min {
                return Err(SlamError::InvalidParameter {
                    name,
                    reason: format!("must be at least {min}, got {v}"),
                });
            }
        }
        Ok(())
    }

    /// How the graph is solved after each loop: Gauss–Newton (Eq 3.41, 5.11), with a Cauchy
    /// kernel of `cauchy_width` on loop edges, or none when it is 0. It stops when an iteration
    /// lowers the cost by less than 1e-6 of itself (on a graph of a thousand edges, a χ² change
    /// of a thousandth). On `long_corridor` (10 laps, 993 loops) that moves no pose by more than
    /// 1.4 µm against solving to 1e-9, with a third of the iterations.
    pub fn solver_options(&self) -> SolverOptions {
        let robust = if self.cauchy_width > 0.0 {
            RobustKernel::Cauchy(self.cauchy_width)
        } else {
            RobustKernel::None
        };
        SolverOptions {
            method: Method::GaussNewton,
            robust,
            max_iterations: 50,
            relative_tolerance: 1e-6,
            ..SolverOptions::default()
        }
    }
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
            gate_covariance: GateCovariance::Chain,
            sigma_scale_rel: 0.03,
            min_parallax_deg: 0.3,
            landmark_span: 4,
            min_landmark_baseline_m: 0.15,
            cauchy_width: 2.0,
            odometry: GraphOdometry::Fused,
            step_covariance: StepCovariance::Model,
            information: LoopInformation::Estimated,
            model_error_px: 2.0,
            max_sigma_m: None,
            max_sigma_deg: None,
            residual_chi2: None,
            defer_chi2: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::{optimize, Edge, NodeId, PoseGraph, Se2};

    #[test]
    fn the_identity_loop_information_is_the_identity_in_its_units() {
        let cov = Matrix3::new(4e-4, 1e-5, 0.0, 1e-5, 9e-4, 2e-5, 0.0, 2e-5, 1e-4);
        // Metres: exactly I₃, whatever the measurement's own covariance.
        let si = LoopInformation::Identity { unit_m: 1.0 };
        assert_eq!(si.information(&cov), Some(Matrix3::identity()));
        // The thesis's centimetres: Ω = diag(1e4, 1e4, 1) in m⁻² and rad⁻², i.e. Sᵀ Ω S = I with
        // S = diag(0.01 m/cm, 0.01 m/cm, 1) mapping (cm, cm, rad) to (m, m, rad).
        let cm = LoopInformation::Identity { unit_m: 0.01 }
            .information(&cov)
            .expect("identity");
        let s = Matrix3::from_diagonal(&Vector3::new(0.01, 0.01, 1.0));
        let i_cm = s.transpose() * cm * s;
        assert!((i_cm - Matrix3::identity()).abs().max() < 1e-12, "{i_cm}");
        assert_eq!(cm.determinant() / 1e8, 1.0);
        // The default is the measurement's inverse covariance.
        let est = LoopInformation::Estimated
            .information(&cov)
            .expect("invertible");
        assert!((est * cov - Matrix3::identity()).abs().max() < 1e-9);
        assert_eq!(
            LoopInformation::Estimated.information(&Matrix3::zeros()),
            None
        );
    }

    /// The error of `cfg.validate()`, which must fail.
    fn refused(cfg: LoopClosureConfig) -> String {
        match cfg.validate() {
            Err(e @ SlamError::InvalidParameter { .. }) => e.to_string(),
            other => panic!("{cfg:?} should be refused, got {other:?}"),
        }
    }

    #[test]
    fn the_defaults_and_the_thesis_preset_are_in_range() {
        let d = LoopClosureConfig::default();
        assert_eq!(d.validate(), Ok(()));
        assert_eq!(
            crate::vo::VslamConfig::thesis().loop_closure.validate(),
            Ok(())
        );
        // The boundary values each range admits (0 meaning "none", probabilities at both ends,
        // a half turn) and the bounds umbmark.ron closes loops with.
        let edge = LoopClosureConfig {
            min_score: 1.0,
            exclude_recent: 0,
            min_inliers: 1,
            min_pnp_inliers: 3,
            min_inlier_ratio: 0.0,
            max_angle_deg: 180.0,
            sigma_scale_rel: 0.0,
            min_parallax_deg: 0.0,
            landmark_span: 0,
            min_landmark_baseline_m: 0.0,
            cauchy_width: 0.0,
            model_error_px: 0.0,
            information: LoopInformation::Identity { unit_m: 1.0 },
            max_sigma_m: Some(0.025),
            max_sigma_deg: Some(1.0),
            residual_chi2: Some(16.27),
            ..d.clone()
        };
        assert_eq!(edge.validate(), Ok(()));
        assert_eq!(
            LoopClosureConfig {
                min_score: 0.0,
                min_inlier_ratio: 1.0,
                sigma_scale_rel: 1.0,
                ..d
            }
            .validate(),
            Ok(())
        );
    }

    #[test]
    fn each_setting_out_of_range_is_refused_by_name_with_its_range() {
        type Set = fn(&mut LoopClosureConfig);
        // (field, one bad value, the range the message states, the value it shows); enabled or
        // not, the check is the same.
        let cases: &[(&str, Set, &str, &str)] = &[
            // Probabilities and fractions: [0, 1].
            ("min_score", |c| c.min_score = 1.5, "within [0, 1]", "1.5"),
            (
                "min_score",
                |c| c.min_score = f64::NAN,
                "within [0, 1]",
                "NaN",
            ),
            (
                "min_inlier_ratio",
                |c| c.min_inlier_ratio = -0.1,
                "within [0, 1]",
                "-0.1",
            ),
            (
                "sigma_scale_rel",
                |c| c.sigma_scale_rel = 2.0,
                "within [0, 1]",
                "2",
            ),
            // χ² bounds: finite and > 0.
            ("pnp_chi2", |c| c.pnp_chi2 = 0.0, "finite and > 0", "0"),
            (
                "gate_chi2",
                |c| c.gate_chi2 = f64::INFINITY,
                "finite and > 0",
                "inf",
            ),
            (
                "residual_chi2",
                |c| c.residual_chi2 = Some(f64::NAN),
                "finite and > 0",
                "NaN",
            ),
            (
                "residual_chi2",
                |c| c.residual_chi2 = Some(-1.0),
                "finite and > 0",
                "-1",
            ),
            (
                "defer_chi2",
                |c| c.defer_chi2 = Some(f64::NAN),
                "finite and > 0",
                "NaN",
            ),
            // σ and lengths: finite and > 0.
            (
                "keypoint_sigma_px",
                |c| c.keypoint_sigma_px = 0.0,
                "within [0.001, 100] px",
                "0",
            ),
            (
                "keypoint_sigma_px",
                |c| c.keypoint_sigma_px = 1e200,
                "within [0.001, 100] px",
                "1e200",
            ),
            (
                "max_distance_m",
                |c| c.max_distance_m = -0.8,
                "finite and > 0",
                "-0.8",
            ),
            (
                "max_sigma_m",
                |c| c.max_sigma_m = Some(0.0),
                "finite and > 0",
                "0",
            ),
            (
                "max_sigma_deg",
                |c| c.max_sigma_deg = Some(-1.0),
                "finite and > 0",
                "-1",
            ),
            (
                "information.unit_m",
                |c| c.information = LoopInformation::Identity { unit_m: 1e-320 },
                "within [1e-6, 1000] metres",
                "1e-320",
            ),
            (
                "information.unit_m",
                |c| c.information = LoopInformation::Identity { unit_m: -0.01 },
                "within [1e-6, 1000] metres",
                "-0.01",
            ),
            // Angles.
            (
                "max_angle_deg",
                |c| c.max_angle_deg = 0.0,
                "within (0, 180] degrees",
                "0",
            ),
            (
                "max_angle_deg",
                |c| c.max_angle_deg = 360.0,
                "within (0, 180] degrees",
                "360",
            ),
            (
                "min_parallax_deg",
                |c| c.min_parallax_deg = 180.0,
                "within [0, 180) degrees",
                "180",
            ),
            // Finite and ≥ 0, 0 meaning none.
            (
                "min_landmark_baseline_m",
                |c| c.min_landmark_baseline_m = -0.15,
                "finite and ≥ 0",
                "-0.15",
            ),
            (
                "cauchy_width",
                |c| c.cauchy_width = -2.0,
                "finite and ≥ 0 (0: no kernel)",
                "-2",
            ),
            (
                "model_error_px",
                |c| c.model_error_px = 1e300,
                "within [0, 100] px",
                "1e300",
            ),
            (
                "model_error_px",
                |c| c.model_error_px = -0.5,
                "within [0, 100] px",
                "-0.5",
            ),
            // Counts.
            ("min_inliers", |c| c.min_inliers = 0, "at least 1", "0"),
            (
                "min_pnp_inliers",
                |c| c.min_pnp_inliers = 2,
                "at least 3",
                "2",
            ),
        ];
        for &(field, set, range, shown) in cases {
            for enabled in [false, true] {
                let mut c = LoopClosureConfig {
                    enabled,
                    ..LoopClosureConfig::default()
                };
                set(&mut c);
                let e = refused(c);
                assert_eq!(
                    e,
                    format!("invalid parameter loop_closure.{field}: must be {range}, got {shown}"),
                    "{field}"
                );
            }
        }
        // Every numeric field has a case.
        let fields: std::collections::BTreeSet<&str> = cases.iter().map(|c| c.0).collect();
        assert_eq!(fields.len(), 19, "{fields:?}");
        // The VSLAM refuses such a configuration up front, loop closure on or off.
        for enabled in [false, true] {
            let mut cfg = crate::vo::VslamConfig::default();
            cfg.loop_closure.enabled = enabled;
            cfg.loop_closure.residual_chi2 = Some(f64::NAN);
            let e = crate::vo::Vslam::new(cfg, crate::Calibration::thesis())
                .err()
                .expect("refused");
            assert_eq!(
                e.to_string(),
                "invalid parameter loop_closure.residual_chi2: must be finite and > 0, got NaN"
            );
        }
        // A finite χ² bound, however loose, is a gate that passes everything: left alone.
        let loose = LoopClosureConfig {
            gate_chi2: 1e300,
            ..LoopClosureConfig::default()
        };
        assert_eq!(loose.validate(), Ok(()));
    }

    #[test]
    fn the_loop_closer_refuses_settings_out_of_range_by_name() {
        use crate::place::{VocabConfig, Vocabulary};
        use crate::vo::loops::LoopCloser;
        let images: Vec<Vec<crate::descriptor::Descriptor>> = vec![(0..8u64)
            .map(|k| [k * 0x9e37_79b9_7f4a_7c15, k, !k, k << 7])
            .collect()];
        let vocabulary =
            || Vocabulary::train(&images, &VocabConfig::new(2, 1)).expect("vocabulary");
        let bad = LoopClosureConfig {
            defer_chi2: Some(-1.0),
            ..LoopClosureConfig::default()
        };
        let e = LoopCloser::new(bad, vocabulary())
            .err()
            .map(|e| e.to_string());
        assert_eq!(
            e.as_deref(),
            Some("invalid parameter loop_closure.defer_chi2: must be finite and > 0, got -1")
        );
        assert!(LoopCloser::new(LoopClosureConfig::default(), vocabulary()).is_ok());
    }

    #[test]
    fn no_kernel_means_plain_gauss_newton() {
        let thesis = LoopClosureConfig {
            cauchy_width: 0.0,
            ..LoopClosureConfig::default()
        };
        let o = thesis.solver_options();
        assert_eq!(o.method, Method::GaussNewton);
        assert_eq!(o.robust, RobustKernel::None);
        let d = LoopClosureConfig::default().solver_options();
        assert_eq!(d.robust, RobustKernel::Cauchy(2.0));
        // Gauss–Newton to a 1e-6 relative decrease, at most 50 iterations (the solver's
        // defaults are LM, 1e-9 and 100; see `solver_options`).
        assert_eq!((d.max_iterations, d.relative_tolerance), (50, 1e-6));
        // A chain 0 → 1 → 2 of 1 m steps along x (information a on x, headings held) and a loop
        // 0 → 2 measuring 1.8 m with information w: plain least squares minimises
        // a(x1 − 1)² + a(x2 − x1 − 1)² + w(x2 − 1.8)², which has a closed form; a kernel
        // discounts the loop (χ² 44 at that optimum).
        let (a, w) = (1e4, 1e4);
        let odo = Matrix3::from_diagonal(&Vector3::new(a, a, 1e6));
        let lp = Matrix3::from_diagonal(&Vector3::new(w, w, 1e6));
        let edges = vec![
            Edge::new(NodeId(0), NodeId(1), Se2::new(1.0, 0.0, 0.0), odo),
            Edge::new(NodeId(1), NodeId(2), Se2::new(1.0, 0.0, 0.0), odo),
            Edge::new(NodeId(0), NodeId(2), Se2::new(1.8, 0.0, 0.0), lp),
        ];
        let poses = vec![
            Se2::new(0.0, 0.0, 0.0),
            Se2::new(1.0, 0.0, 0.0),
            Se2::new(2.0, 0.0, 0.0),
        ];
        // ∂/∂x1: a(x1 − 1) − a(x2 − x1 − 1) = 0 ⇒ x1 = x2 / 2;
        // ∂/∂x2: a(x2 − x1 − 1) + w(x2 − 1.8) = 0 ⇒ x2 = (a + 1.8 w) / (a/2 + w).
        let x2 = (a + 1.8 * w) / (a / 2.0 + w);
        let mut g = PoseGraph::new(poses.clone(), edges.clone());
        optimize(&mut g, &o).expect("solves");
        assert!((g.poses[2].x - x2).abs() < 1e-9, "{} vs {x2}", g.poses[2].x);
        assert!((g.poses[1].x - x2 / 2.0).abs() < 1e-9);
        assert!(g
            .poses
            .iter()
            .all(|p| p.y.abs() < 1e-12 && p.theta.abs() < 1e-12));
        let mut robust = PoseGraph::new(poses, edges);
        optimize(&mut robust, &d).expect("solves");
        assert!(
            robust.poses[2].x - x2 > 0.01,
            "the Cauchy kernel discounts the loop: {}",
            robust.poses[2].x
        );
    }
}
