//! Relocalization in the keyframe graph ([`crate::vo::lost`]): the odometry edge across a lost
//! gap carries the inflation `Q_lost` on top of its own covariance, and verified loops from a
//! keyframe after the gap to one mapped before it (bag of words, two-view RANSAC, PnP, window
//! refinement, the revisit bounds of [`RelocLimits`]; no consistency gate, which the gap makes
//! meaningless) re-anchor the graph once two of them agree.
//!
//! Confirmation. A periodic poster aliases: a view one tile period along a wall verifies as
//! well as the true one. A verified relocalization of keyframe j against old keyframe i is a
//! hypothesis `P_j = T_i ⊕ z`. A later one, j′ against i′, confirms it when the pose it gives,
//! `T_i′ ⊕ z′`, agrees with `P_j ⊕ (T_j⁻¹ T_j′)` (the hypothesis moved on by the post-loss
//! odometry, which the gap does not touch): the error `e = between(predicted, measured)` passes
//! the χ²(3) gate `eᵀ S⁻¹ e ≤ gate_chi2` with S the two loop covariances (rotated into the
//! predicted frame) plus the odometry chain's from j to j′.
//!
//! Re-anchoring: with `T_i` the old keyframe's pose, `z` the confirming loop and `T_j` the
//! current node, the relocalized pose is `T_j' = T_i ⊕ z`; every node of the lost stretch
//! `k ≥ lost_since` moves rigidly by `C = T_j' ⊕ T_j⁻¹`, `T_k' = C ⊕ T_k`, so the loop edge
//! starts at zero error and the inflated gap edge takes the jump; both loop edges go into the
//! graph, which is then solved. The consistency gate of later loops compounds the odometry
//! chain; across the gap it takes the relocalization's covariance instead of `Q_lost`.

use nalgebra::{Matrix3, Vector3};

use super::{se2, KeyframeId, LoopCloser};
use crate::graph::{Edge, EdgeKind};
use crate::se2::{between, compose, invert_with_jacobian, wrap_angle};

/// Bounds of a relocalization loop and its confirmation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RelocLimits {
    /// Largest translation of a relocalization loop, metres (the loop closer's own bound
    /// applies when tighter).
    pub max_distance_m: f64,
    /// Largest heading change of it, degrees.
    pub max_angle_deg: f64,
}

impl Default for RelocLimits {
    fn default() -> Self {
        RelocLimits {
            max_distance_m: 0.3,
            max_angle_deg: 12.0,
        }
    }
}

/// A verified, not yet confirmed relocalization.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Hypothesis {
    /// The lost keyframe.
    pub node: KeyframeId,
    /// The mapped keyframe it matched.
    pub match_id: KeyframeId,
    /// The loop measurement and its covariance (frame of `match_id`).
    pub z: Vector3<f64>,
    pub cov: Matrix3<f64>,
    /// `T_match ⊕ z`.
    pub pose: Vector3<f64>,
}

/// Hypotheses kept at most.
const MAX_HYPOTHESES: usize = 8;

/// `R cov Rᵀ` with R the rotation by `angle` in the x–y block.
fn rotate(cov: &Matrix3<f64>, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    let r = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
    r * cov * r.transpose()
}

impl LoopCloser {
    /// The robot is lost: the next keyframe's odometry edge gets `inflation` added, and from
    /// that keyframe on, candidates mapped before it relocalize within `limits`.
    pub fn mark_lost(&mut self, inflation: Matrix3<f64>, limits: RelocLimits) {
        if self.lost_since.is_none() {
            self.pending_lost = Some(inflation);
            self.reloc_limits = limits;
        }
    }

    /// The robot found itself by tracking the view it had before the loss: no gap to bridge.
    pub fn cancel_lost(&mut self) {
        self.pending_lost = None;
        self.lost_since = None;
        self.hypotheses.clear();
    }

    /// True while a relocalization is awaited.
    pub fn is_lost(&self) -> bool {
        self.pending_lost.is_some() || self.lost_since.is_some()
    }

    /// A loop edge from node `i` to node `j` measuring `z` with covariance `cov`.
    pub(super) fn loop_edge(
        &self,
        i: KeyframeId,
        j: KeyframeId,
        z: &Vector3<f64>,
        cov: &Matrix3<f64>,
    ) -> Option<Edge> {
        let info = self.cfg.information.information(cov)?;
        let mut e = Edge::new(
            i.node(),
            j.node(),
            se2(z),
            Edge::information_from_frame_i(&se2(z), &info),
        );
        e.kind = EdgeKind::Loop;
        Some(e)
    }

    /// The hypothesis that the relocalization of node `j` against `i` confirms (module docs);
    /// otherwise it is kept as a hypothesis itself and `None` is returned.
    pub(super) fn confirm(
        &mut self,
        i: KeyframeId,
        j: KeyframeId,
        z: &Vector3<f64>,
        cov: &Matrix3<f64>,
    ) -> Option<Hypothesis> {
        let node = |k: KeyframeId| &self.nodes[k.index()];
        let pose = compose(node(i), z);
        let found = self.hypotheses.iter().rev().copied().find(|h| {
            if h.node >= j {
                return false;
            }
            let pred = compose(&h.pose, &between(node(h.node), node(j)));
            let mut e = between(&pred, &pose);
            e.z = wrap_angle(e.z);
            let s = rotate(cov, node(i).z - pred.z)
                + rotate(&h.cov, node(h.match_id).z - pred.z)
                + rotate(
                    &self.chain_covariance(h.node, j),
                    node(h.node).z - node(j).z,
                );
            s.try_inverse()
                .map(|si| (e.transpose() * si * e)[0])
                .is_some_and(|d2| d2 <= self.cfg.gate_chi2)
        });
        if found.is_none() {
            if self.hypotheses.len() == MAX_HYPOTHESES {
                self.hypotheses.remove(0);
            }
            self.hypotheses.push(Hypothesis {
                node: j,
                match_id: i,
                z: *z,
                cov: *cov,
                pose,
            });
        }
        found
    }

    /// Moves the lost stretch rigidly so that node `j` sits at `nodes[i] ⊕ z` (module docs) and
    /// ends the lost state. The gap's step in the odometry chain (which the consistency gate of
    /// later loops compounds) takes the relocalization's covariance `cov` plus the chain's from
    /// the gap to j: the gap is known now, and `Q_lost` there would let any later loop across
    /// it through the gate.
    pub(super) fn reanchor(
        &mut self,
        i: KeyframeId,
        j: KeyframeId,
        z: &Vector3<f64>,
        cov: &Matrix3<f64>,
    ) {
        self.hypotheses.clear();
        let Some(from) = self.lost_since.take() else {
            return;
        };
        if from.index() > 0 && from <= j {
            let after = self.chain_covariance(from, j);
            if let Some(step) = self.steps.get_mut(from.index() - 1) {
                step.1 = cov + after;
            }
        }
        let target = compose(&self.nodes[i.index()], z);
        let (inv, _) = invert_with_jacobian(&self.nodes[j.index()]);
        let corr = compose(&target, &inv);
        for k in from.index()..=j.index().min(self.nodes.len() - 1) {
            self.nodes[k] = compose(&corr, &self.nodes[k]);
        }
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{Matrix3, Vector3};

    use super::rotate;
    use crate::se2::{between, compose, invert_with_jacobian};

    #[test]
    fn the_correction_puts_the_node_on_the_loop_and_keeps_the_stretch_rigid() {
        let ti = Vector3::new(1.0, 0.4, 1.5);
        let z = Vector3::new(0.05, -0.02, 0.1);
        let a = Vector3::new(-0.3, 0.2, 0.2);
        let b = Vector3::new(0.0, 0.1, 0.3);
        let target = compose(&ti, &z);
        let (inv, _) = invert_with_jacobian(&b);
        let corr = compose(&target, &inv);
        let (a2, b2) = (compose(&corr, &a), compose(&corr, &b));
        assert!((b2 - target).abs().max() < 1e-12);
        assert!((between(&a2, &b2) - between(&a, &b)).abs().max() < 1e-12);
    }

    #[test]
    fn a_quarter_turn_swaps_the_translation_variances() {
        let c = Matrix3::from_diagonal(&Vector3::new(4.0, 1.0, 0.5));
        let r = rotate(&c, std::f64::consts::FRAC_PI_2);
        assert!((r[(0, 0)] - 1.0).abs() < 1e-12 && (r[(1, 1)] - 4.0).abs() < 1e-12);
        assert_eq!(r[(2, 2)], 0.5);
    }
}
