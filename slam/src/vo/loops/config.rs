//! Loop-closure settings ([`LoopClosureConfig`]), the choice of graph odometry
//! ([`GraphOdometry`]), of its step covariance ([`StepCovariance`]) and of the loop edges'
//! information ([`LoopInformation`]); the defaults state where their values were measured.
//!
//! Units: edge translations in metres, headings in radians (x–y–θ order, the frame of the
//! edge's first node), so a covariance is in m², m·rad and rad².

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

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

impl LoopClosureConfig {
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
