//! Loop closure for the VO (thesis §3.5, §5.4, §5.6): keyframes become pose-graph nodes, the
//! relative motions between consecutive keyframes become odometry edges (information from the
//! propagated covariance, Eq 5.6; fused or VO odometry, see [`GraphOdometry`]), and revisits found by bag-of-words similarity (Eq 3.47,
//! threshold 0.85) and verified geometrically become loop edges. The graph is solved by
//! Gauss–Newton (the thesis's method, Eq 5.11) with a Cauchy kernel on loop edges.
//!
//! Verification of a candidate (old keyframe i, current keyframe j), each step a gate:
//! 1. two-view RANSAC between the keyframes (epipolar inliers ≥ `min_inliers`), whose rotation
//!    gives the heading change;
//! 2. planar PnP ([`pnp`]) of keyframe i's landmarks — points triangulated with the
//!    encoder-scaled baseline to the next keyframe ([`super::landmarks`]) — against keyframe j's
//!    keypoints: a *metric* relative pose (dx, dy, dθ) with its covariance, accepted with at least
//!    `min_inliers` inliers that are at least `min_inlier_ratio` of the 2D–3D matches;
//! 3. window refinement ([`ba`]) of the loop motion with the inliers' distances and
//!    the motions of the keyframes they were triangulated with (under their odometry-chain
//!    prior): the measurement and its marginal covariance;
//! 4. it must be a revisit: |t| ≤ `max_distance_m` and |dθ| ≤ `max_angle_deg`, and the loop's
//!    own 3σ extent must fit in those bounds (a loop placed only to ±1 m, such as a periodic
//!    poster seen along one wall, shows no revisit);
//! 5. spatial consistency: the Mahalanobis distance between the PnP pose and the pose the graph
//!    predicts, with the covariance of that prediction (compounded along the odometry chain
//!    from i to j, or the solved graph's marginal, [`GateCovariance`]) plus the PnP
//!    covariance, must pass a χ²(3) gate (`gate_chi2`). Look-alike places (repeated poster
//!    patterns, similar walls) pass appearance and even epipolar tests; they fail here.
//! 6. optionally (`residual_chi2`), agreement with the graph solved with the loop: the loop
//!    edge's own χ² `eᵀ Ω e` (Eq 5.2) at the new optimum. Step 5 asks whether the loop fits
//!    the odometry chain; this asks whether it fits every loop closed before it, which is how
//!    a measurement with an error its covariance does not carry shows itself among hundreds of
//!    consistent loops. A loop that fails is taken out again and the graph restored.
//!
//! The loop edge's information ([`LoopInformation::Estimated`]) is the inverse of the window
//! covariance (keypoint noise plus smooth systematic image errors of `model_error_px`) plus a
//! landmark-scale term (`sigma_scale_rel` × |t|, the landmarks' depth carries the encoder scale
//! error of their baseline); the consistency gate always uses that covariance. The thesis's own
//! graph ([`crate::vo::VslamConfig::thesis`]) instead puts the identity camera covariance of §5.6
//! on its loop edges ([`LoopInformation::Identity`]), weights the odometry edges by the
//! dead-reckoning covariance of Eq 5.6 ([`StepCovariance::DeadReckoning`]) and solves without a
//! kernel (`cauchy_width: 0`).

/// Window refinement of a loop's motion and covariance (§5.6; the thesis uses the identity).
pub mod ba;
mod config;
mod map;
/// Metric loop verification by planar PnP on keyframe landmarks (§5.4, §5.6).
pub mod pnp;
mod reloc;
mod verify;

pub use config::{
    GateCovariance, GraphOdometry, LoopClosureConfig, LoopInformation, StepCovariance,
};
pub use map::MapPoint;
pub use reloc::RelocLimits;

use nalgebra::{Matrix3, Vector3};

use super::extrinsics::CameraMount;
use super::frontend::{FrontendConfig, KeyframeFeatures};
use super::landmarks::Landmark;
use crate::camera::Calibration;
use crate::error::SlamError;
use crate::graph::{optimize, Edge, EdgeKind, NodeId, PoseGraph, Solver, SolverOptions};
use crate::place::{LoopConfig, LoopDetector, PlaceId, Vocabulary};
use crate::se2::{between, compose_with_jacobians, invert_with_jacobian, Se2};

/// A keyframe of the loop closer: the index of its pose-graph node. A typed index (like rapier's
/// handles) so that it cannot be mixed up with frame indices, feature indices or counts; it
/// serializes as the bare index.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize)]
#[serde(transparent)]
pub struct KeyframeId(pub usize);

impl KeyframeId {
    /// The node's index into [`LoopCloser::nodes`] (and the graph's poses).
    pub fn index(self) -> usize {
        self.0
    }

    /// The keyframe's node in the pose graph (the same index).
    pub fn node(self) -> NodeId {
        NodeId(self.0)
    }
}

impl std::fmt::Display for KeyframeId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// A verified loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopEvent {
    /// The current keyframe.
    pub query_kf: KeyframeId,
    /// The earlier keyframe it matched.
    pub match_kf: KeyframeId,
    /// Frame index (0-based, as processed) of the current keyframe.
    pub query_frame: u64,
    /// Frame index of the earlier keyframe.
    pub match_frame: u64,
    /// The loop measurement: body motion (dx, dy, dθ) from the earlier to the current keyframe.
    pub motion: Vector3<f64>,
    /// Its covariance (m², m·rad, rad²; the coordinates of `motion`), the one its graph edge's
    /// information inverts under [`LoopInformation::Estimated`](config::LoopInformation).
    pub covariance: Matrix3<f64>,
    /// Bag-of-words score.
    pub score: f64,
    /// PnP inliers.
    pub inliers: usize,
    /// Mahalanobis distance² of the loop pose to the graph's prediction.
    pub consistency_chi2: f64,
    /// χ² of the graph before and after optimization; NaN when the solve failed or was
    /// deferred ([`LoopClosureConfig::defer_chi2`]).
    pub chi2: (f64, f64),
    /// A relocalization: the robot was lost, the consistency gate was skipped, and the graph
    /// was re-anchored on this loop ([`crate::vo::lost`]).
    pub relocalization: bool,
}

/// Why a loop candidate was refused (counted for diagnostics).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Rejections {
    /// Two-view RANSAC failed or had too few inliers.
    pub epipolar: usize,
    /// PnP failed, too few inliers, or too low an inlier ratio.
    pub pnp: usize,
    /// Too far or too much turned to be a revisit.
    pub not_revisit: usize,
    /// Inconsistent with the graph's prediction.
    pub inconsistent: usize,
    /// Less certain than `max_sigma_m` / `max_sigma_deg`.
    pub uncertain: usize,
    /// Disagreeing with the graph solved with it (`residual_chi2`).
    pub residual: usize,
}

fn se2(v: &Vector3<f64>) -> Se2 {
    Se2::new(v.x, v.y, v.z)
}

/// Keyframe graph + place recognition.
pub struct LoopCloser {
    cfg: LoopClosureConfig,
    detector: LoopDetector,
    nodes: Vec<Vector3<f64>>,
    /// Frame index of each node.
    frames: Vec<u64>,
    /// Odometry step from node k to k + 1 and its covariance.
    steps: Vec<(Vector3<f64>, Matrix3<f64>)>,
    features: Vec<KeyframeFeatures>,
    landmarks: Vec<Vec<Landmark>>,
    edges: Vec<Edge>,
    /// The edges of the last successful solve, whose optimum `nodes` holds (the newer edges
    /// are odometry steps and the loop being added): a warm start for graduated robustness
    /// ([`crate::graph::SolverOptions::solved_edges`]).
    solved_edges: usize,
    /// Graph solves so far (one per loop unless solves are deferred).
    solves: usize,
    /// Verified loops so far.
    pub loops: Vec<LoopEvent>,
    /// Refused candidates so far, by reason.
    pub rejections: Rejections,
    /// Lost: the inflation of the next odometry edge, not yet applied.
    pending_lost: Option<Matrix3<f64>>,
    /// Lost since this node: candidates older than it relocalize.
    lost_since: Option<KeyframeId>,
    /// Verified relocalizations awaiting a consistent second one.
    hypotheses: Vec<reloc::Hypothesis>,
    /// Bounds and confirmation of relocalization loops.
    reloc_limits: RelocLimits,
}

impl LoopCloser {
    /// A loop closer with its vocabulary; settings out of range are refused by name
    /// ([`LoopClosureConfig::validate`]).
    pub fn new(cfg: LoopClosureConfig, vocabulary: Vocabulary) -> Result<Self, SlamError> {
        cfg.validate()?;
        let lc = LoopConfig {
            min_score: cfg.min_score,
            exclude_recent: cfg.exclude_recent,
            ..LoopConfig::default()
        };
        Ok(LoopCloser {
            detector: LoopDetector::new(vocabulary, lc).map_err(|e| {
                SlamError::InvalidParameter {
                    name: "loop_closure",
                    reason: e.to_string(),
                }
            })?,
            cfg,
            nodes: Vec::new(),
            frames: Vec::new(),
            steps: Vec::new(),
            features: Vec::new(),
            landmarks: Vec::new(),
            edges: Vec::new(),
            solved_edges: 0,
            solves: 0,
            loops: Vec::new(),
            rejections: Rejections::default(),
            pending_lost: None,
            lost_since: None,
            hypotheses: Vec::new(),
            reloc_limits: RelocLimits::default(),
        })
    }

    /// Keyframe poses (optimized after each loop).
    pub fn nodes(&self) -> &[Vector3<f64>] {
        &self.nodes
    }

    /// The newest keyframe, if any.
    pub fn newest(&self) -> Option<KeyframeId> {
        self.nodes.len().checked_sub(1).map(KeyframeId)
    }

    /// The settings.
    pub fn config(&self) -> &LoopClosureConfig {
        &self.cfg
    }

    /// Adds landmarks (points in its optical frame) to keyframe `node`; a feature that already
    /// has a landmark keeps the first one.
    pub fn add_landmarks(
        &mut self,
        node: KeyframeId,
        landmarks: impl IntoIterator<Item = Landmark>,
    ) {
        if let Some(l) = self.landmarks.get_mut(node.index()) {
            for lm in landmarks {
                if !l.iter().any(|o| o.feature == lm.feature) {
                    l.push(lm);
                }
            }
        }
    }

    /// Covariance of the relative pose from node i to node j (i < j) compounded along the
    /// odometry chain, ignoring loops (conservative).
    pub fn chain_covariance(&self, i: KeyframeId, j: KeyframeId) -> Matrix3<f64> {
        let mut p = Vector3::zeros();
        let mut cov = Matrix3::zeros();
        for (u, q) in self.steps.iter().take(j.index()).skip(i.index()) {
            let (next, jp, ju) = compose_with_jacobians(&p, u);
            cov = jp * cov * jp.transpose() + ju * q * ju.transpose();
            p = next;
        }
        cov
    }

    /// Covariance of the graph's predicted motion from node i to node j (i < j), the one the
    /// consistency gate weighs the loop's error with ([`GateCovariance`]): the odometry chain
    /// compounded ([`Self::chain_covariance`]), or, once a loop is closed and with
    /// `GateCovariance::Graph`, the solved graph's marginal ([`Solver::relative_covariance`]),
    /// which the loops already closed make smaller.
    fn predicted_covariance(&self, i: KeyframeId, j: KeyframeId) -> Matrix3<f64> {
        if self.loops.is_empty() || self.cfg.gate_covariance == GateCovariance::Chain {
            return self.chain_covariance(i, j);
        }
        let poses: Vec<Se2> = self.nodes.iter().map(se2).collect();
        let g = PoseGraph::new(poses, self.edges.clone());
        Solver::new(&g)
            .and_then(|mut s| {
                s.relative_covariance(&g, &self.cfg.solver_options(), i.node(), j.node())
            })
            .unwrap_or_else(|_| self.chain_covariance(i, j))
    }

    /// Covariance of the odometry-chain motion from node i to node q (either order): for q < i,
    /// the chain covariance from q to i mapped through the SE(2) inverse.
    fn relative_covariance(&self, i: KeyframeId, q: KeyframeId) -> Matrix3<f64> {
        if q >= i {
            return self.chain_covariance(i, q);
        }
        let (_, j) = invert_with_jacobian(&between(&self.nodes[q.index()], &self.nodes[i.index()]));
        j * self.chain_covariance(q, i) * j.transpose()
    }

    /// Adds a keyframe at `pose`; `rel_cov` is the covariance of the relative motion from the
    /// previous keyframe (ignored for the first), `frame` the keyframe's frame index. Returns the loop it closed, if any, after which
    /// [`Self::nodes`] holds the optimized poses.
    #[allow(clippy::too_many_arguments)]
    pub fn add_keyframe(
        &mut self,
        frame: u64,
        pose: Vector3<f64>,
        rel_cov: &Matrix3<f64>,
        features: KeyframeFeatures,
        cal: &Calibration,
        frontend: &FrontendConfig,
        mount: &CameraMount,
    ) -> Option<LoopEvent> {
        let id = KeyframeId(self.nodes.len());
        let gap = self.pending_lost.take();
        if gap.is_some() {
            self.lost_since = Some(id);
        }
        if let Some(prev) = self.nodes.last() {
            let z = between(prev, &pose);
            // A floor (0.1 mm, 0.001°) keeps the information finite and positive definite for
            // steps the filter considers exact (the first keyframe, a step without motion).
            let cov = (rel_cov + rel_cov.transpose()) * 0.5
                + Matrix3::from_diagonal(&Vector3::new(1e-8, 1e-8, 3e-10))
                + gap.unwrap_or_else(Matrix3::zeros);
            let info = cov
                .try_inverse()
                .filter(|m| m.iter().all(|v| v.is_finite()))
                .unwrap_or_else(|| Matrix3::identity() * 1e6);
            self.edges.push(Edge::new(
                NodeId(id.index() - 1),
                id.node(),
                se2(&z),
                Edge::information_from_frame_i(&se2(&z), &info),
            ));
            self.steps.push((z, cov));
        }
        self.nodes.push(pose);
        self.frames.push(frame);
        let candidates = self
            .detector
            .process(PlaceId(id.index()), &features.descriptors)
            .unwrap_or_default();
        self.features.push(features);
        self.landmarks.push(Vec::new());
        self.retriangulate(id, cal, frontend, mount);
        for c in candidates {
            // The detector numbers its images as the keyframes are numbered.
            let m = KeyframeId(c.match_id.index());
            // Lost: a keyframe mapped before the loss relocalizes without the consistency gate.
            let reloc = self.lost_since.is_some_and(|ls| m < ls);
            let bounds = reloc.then_some(self.reloc_limits);
            let Some((z, cov_z, inliers, d2)) = self.verify(m, id, cal, frontend, mount, bounds)
            else {
                continue;
            };
            let Some(info) = self.cfg.information.information(&cov_z) else {
                continue;
            };
            let mut e = Edge::new(
                m.node(),
                id.node(),
                se2(&z),
                Edge::information_from_frame_i(&se2(&z), &info),
            );
            e.kind = EdgeKind::Loop;
            if reloc {
                // A relocalization needs a second, consistent one at another keyframe.
                let Some(h) = self.confirm(m, id, &z, &cov_z) else {
                    continue;
                };
                self.reanchor(m, id, &z, &cov_z);
                // The graph moved without a solve: the next one starts from scratch.
                self.solved_edges = 0;
                if let Some(first) = self.loop_edge(h.match_id, h.node, &h.z, &h.cov) {
                    self.edges.push(first);
                }
            }
            // Deferred: the estimate already agrees with the loop (see `defer_chi2`).
            let agrees = !reloc
                && self.cfg.defer_chi2.is_some_and(|bound| {
                    let (pi, pj) = (se2(&self.nodes[m.index()]), se2(&self.nodes[id.index()]));
                    e.chi2(&pi, &pj) <= bound
                });
            if agrees {
                self.edges.push(e);
                let ev = self.event(
                    id,
                    m,
                    frame,
                    &z,
                    &cov_z,
                    &c,
                    inliers,
                    d2,
                    (f64::NAN, f64::NAN),
                );
                self.loops.push(ev);
                return Some(ev);
            }
            let before = (!reloc && self.cfg.residual_chi2.is_some())
                .then(|| (self.nodes.clone(), self.solved_edges));
            self.edges.push(e);
            let chi2 = self.solve();
            if let (Some(before), Some(bound)) = (before, self.cfg.residual_chi2) {
                // Step 6: the solved graph must agree with the loop (see the module docs).
                let (pi, pj) = (se2(&self.nodes[m.index()]), se2(&self.nodes[id.index()]));
                let residual = self
                    .edges
                    .last()
                    .map_or(f64::INFINITY, |e| e.chi2(&pi, &pj));
                if !(residual <= bound) {
                    self.edges.pop();
                    (self.nodes, self.solved_edges) = before;
                    self.rejections.residual += 1;
                    continue;
                }
            }
            let mut ev = self.event(id, m, frame, &z, &cov_z, &c, inliers, d2, chi2);
            ev.relocalization = reloc;
            self.loops.push(ev);
            return Some(ev);
        }
        None
    }

    #[allow(clippy::too_many_arguments)]
    fn event(
        &self,
        id: KeyframeId,
        m: KeyframeId,
        frame: u64,
        z: &Vector3<f64>,
        cov_z: &Matrix3<f64>,
        c: &crate::place::LoopCandidate,
        inliers: usize,
        d2: f64,
        chi2: (f64, f64),
    ) -> LoopEvent {
        LoopEvent {
            query_kf: id,
            match_kf: m,
            query_frame: frame,
            match_frame: self.frames[m.index()],
            motion: *z,
            covariance: *cov_z,
            score: c.score,
            inliers,
            consistency_chi2: d2,
            chi2,
            relocalization: false,
        }
    }

    /// Solves the graph if loops were added since the last solve without one (deferred
    /// solves, [`LoopClosureConfig::defer_chi2`]); true when it did and the poses moved.
    pub fn flush(&mut self) -> bool {
        let pending = self.edges[self.solved_edges.min(self.edges.len())..]
            .iter()
            .any(|e| e.kind == EdgeKind::Loop);
        if !pending {
            return false;
        }
        let before = self.solves;
        self.solve();
        self.solves > before
    }

    /// Graph solves so far: one per loop, unless solves are deferred.
    pub fn solves(&self) -> usize {
        self.solves
    }

    /// The frame index of each node (keyframe).
    pub fn frames(&self) -> &[u64] {
        &self.frames
    }

    /// The graph's edges so far: odometry edges between consecutive keyframes, then each loop
    /// edge after the odometry edge of its keyframe.
    pub fn edges(&self) -> &[Edge] {
        &self.edges
    }

    fn solve(&mut self) -> (f64, f64) {
        let poses: Vec<Se2> = self.nodes.iter().map(se2).collect();
        let mut g = PoseGraph::new(poses, self.edges.clone());
        let opts = SolverOptions {
            solved_edges: self.solved_edges,
            ..self.cfg.solver_options()
        };
        match optimize(&mut g, &opts) {
            Ok(rep) if g.poses.iter().all(|p| p.is_finite()) => {
                self.solved_edges = self.edges.len();
                self.solves += 1;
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
