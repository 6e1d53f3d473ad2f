//! Loop closure for the VO (thesis §3.5, §5.4, §5.6): keyframes become pose-graph nodes, the
//! fused relative motions between consecutive keyframes become odometry edges (information from
//! the propagated covariance, Eq 5.6), and revisits found by bag-of-words similarity (Eq 3.47,
//! threshold 0.85) and verified by two-view RANSAC become loop edges. The graph is solved by
//! Gauss–Newton (the thesis's method, Eq 5.11) with a robust kernel, so one wrong loop cannot
//! wreck the map.
//!
//! Loop edge: rotation and translation direction from the verified two-view geometry; the
//! translation's length from the current estimate of the two nodes (monocular VO has no scale of
//! its own; the "scale from odometry"), with a correspondingly loose information.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use super::extrinsics::{body_motion_from_camera, CameraMount};
use super::frontend::{relative_motion, FrontendConfig, KeyframeFeatures};
use super::system::between;
use crate::camera::Calibration;
use crate::graph::{optimize, Edge, EdgeKind, Method, PoseGraph, RobustKernel, Se2, SolverOptions};
use crate::place::{LoopConfig, LoopDetector, Vocabulary};

/// Loop-closure settings.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LoopClosureConfig {
    /// Close loops (needs a vocabulary). Off by default: on the thesis square the verification
    /// still accepts false loops between look-alike poster walls (see the loop tests).
    pub enabled: bool,
    /// Bag-of-words similarity threshold (thesis: 0.85).
    pub min_score: f64,
    /// Keyframes this recent are never loop candidates.
    pub exclude_recent: usize,
    /// Minimum RANSAC inliers of a verified loop.
    pub min_inliers: usize,
    /// σ of a loop's heading, degrees.
    pub sigma_heading_deg: f64,
    /// σ of a loop's translation as a fraction of its length (plus `sigma_translation_floor_m`).
    pub sigma_translation_rel: f64,
    /// Floor of the loop translation σ, metres.
    pub sigma_translation_floor_m: f64,
    /// Cauchy kernel width on loop edges (Mahalanobis units); 0 disables it.
    pub cauchy_width: f64,
}

impl Default for LoopClosureConfig {
    fn default() -> Self {
        LoopClosureConfig {
            enabled: false,
            min_score: 0.85,
            exclude_recent: 10,
            min_inliers: 40,
            sigma_heading_deg: 0.5,
            sigma_translation_rel: 0.5,
            sigma_translation_floor_m: 0.01,
            cauchy_width: 2.0,
        }
    }
}

/// A verified loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopEvent {
    /// The current keyframe.
    pub query_kf: usize,
    /// The earlier keyframe it matched.
    pub match_kf: usize,
    /// Bag-of-words score.
    pub score: f64,
    /// RANSAC inliers.
    pub inliers: usize,
    /// χ² of the graph before and after optimization.
    pub chi2: (f64, f64),
}

fn se2(v: &Vector3<f64>) -> Se2 {
    Se2::new(v.x, v.y, v.z)
}

/// Keyframe graph + place recognition.
pub struct LoopCloser {
    cfg: LoopClosureConfig,
    detector: LoopDetector,
    nodes: Vec<Vector3<f64>>,
    features: Vec<KeyframeFeatures>,
    edges: Vec<Edge>,
    /// Verified loops so far.
    pub loops: Vec<LoopEvent>,
}

impl LoopCloser {
    /// A loop closer with its vocabulary.
    pub fn new(
        cfg: LoopClosureConfig,
        vocabulary: Vocabulary,
    ) -> Result<Self, crate::place::PlaceError> {
        let lc = LoopConfig {
            min_score: cfg.min_score,
            exclude_recent: cfg.exclude_recent,
            ..LoopConfig::default()
        };
        Ok(LoopCloser {
            detector: LoopDetector::new(vocabulary, lc)?,
            cfg,
            nodes: Vec::new(),
            features: Vec::new(),
            edges: Vec::new(),
            loops: Vec::new(),
        })
    }

    /// Keyframe poses (optimized after each loop).
    pub fn nodes(&self) -> &[Vector3<f64>] {
        &self.nodes
    }

    /// Adds a keyframe at `pose`; `rel_cov` is the covariance of the relative motion from the
    /// previous keyframe (ignored for the first). Returns the loop it closed, if any, after which
    /// [`Self::nodes`] holds the optimized poses.
    pub fn add_keyframe(
        &mut self,
        pose: Vector3<f64>,
        rel_cov: &Matrix3<f64>,
        features: KeyframeFeatures,
        cal: &Calibration,
        frontend: &FrontendConfig,
        mount: &CameraMount,
    ) -> Option<LoopEvent> {
        let id = self.nodes.len();
        if let Some(prev) = self.nodes.last() {
            let z = between(prev, &pose);
            let info = rel_cov
                .try_inverse()
                .filter(|m| m.iter().all(|v| v.is_finite()))
                .unwrap_or_else(|| Matrix3::identity() * 1e6);
            self.edges.push(Edge::new(
                id - 1,
                id,
                se2(&z),
                (info + info.transpose()) * 0.5,
            ));
        }
        self.nodes.push(pose);
        let candidates = self
            .detector
            .process(id, &features.descriptors)
            .unwrap_or_default();
        self.features.push(features);
        for c in candidates {
            let (old, cur) = (&self.features[c.match_id], &self.features[id]);
            let Ok(m) = relative_motion(old, cur, cal, frontend) else {
                continue;
            };
            if m.inliers < self.cfg.min_inliers {
                continue;
            }
            let est = between(&self.nodes[c.match_id], &self.nodes[id]);
            let d = (est.x * est.x + est.y * est.y).sqrt();
            let Some(pm) = body_motion_from_camera(mount, &m.r, &m.t_unit, d) else {
                continue;
            };
            let z = if m.pure_rotation {
                Vector3::new(est.x, est.y, pm.dtheta_rad)
            } else {
                Vector3::new(pm.dx_m, pm.dy_m, pm.dtheta_rad)
            };
            let st = self.cfg.sigma_translation_floor_m + self.cfg.sigma_translation_rel * d;
            let sh = self.cfg.sigma_heading_deg.to_radians();
            let info = Matrix3::from_diagonal(&Vector3::new(
                1.0 / (st * st),
                1.0 / (st * st),
                1.0 / (sh * sh),
            ));
            let mut e = Edge::new(c.match_id, id, se2(&z), info);
            e.kind = EdgeKind::Loop;
            self.edges.push(e);
            let chi2 = self.solve();
            let ev = LoopEvent {
                query_kf: id,
                match_kf: c.match_id,
                score: c.score,
                inliers: m.inliers,
                chi2,
            };
            self.loops.push(ev);
            return Some(ev);
        }
        None
    }

    fn solve(&mut self) -> (f64, f64) {
        let poses: Vec<Se2> = self.nodes.iter().map(se2).collect();
        let mut g = PoseGraph::new(poses, self.edges.clone());
        let robust = if self.cfg.cauchy_width > 0.0 {
            RobustKernel::Cauchy(self.cfg.cauchy_width)
        } else {
            RobustKernel::None
        };
        let opts = SolverOptions {
            method: Method::GaussNewton,
            robust,
            max_iterations: 50,
            ..SolverOptions::default()
        };
        match optimize(&mut g, &opts) {
            Ok(rep) if g.poses.iter().all(|p| p.is_finite()) => {
                self.nodes = g
                    .poses
                    .iter()
                    .map(|p| Vector3::new(p.x, p.y, p.theta))
                    .collect();
                (rep.chi2_initial, rep.chi2_final)
            }
            _ => (f64::NAN, f64::NAN),
        }
    }
}
