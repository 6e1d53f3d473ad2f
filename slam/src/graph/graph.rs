//! The pose graph: poses (nodes), relative-pose edges and the total χ² (§3.3, §5.6).
//!
//! `χ² = Σ_ij e_ijᵀ Ω_ij e_ij` (the full sum, not half of it as GTSAM prints). Node 0 is the
//! gauge: the solver holds it fixed.

use nalgebra::Matrix3;

use super::edge::{Edge, EdgeKind};
use super::GraphError;
use crate::se2::Se2;

/// A 2D pose graph.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PoseGraph {
    /// Node poses `w_T_i` (current estimate); index 0 is the fixed gauge.
    pub poses: Vec<Se2>,
    /// Relative-pose constraints between nodes.
    pub edges: Vec<Edge>,
    /// External vertex id of each pose (as in the file it was read from); same length as
    /// `poses`. [`PoseGraph::new`] numbers them `0..n`.
    pub ids: Vec<u64>,
}

/// Edge counts per kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct EdgeCounts {
    /// Odometry edges (`to == from + 1`).
    pub odometry: usize,
    /// Loop-closure edges.
    pub loops: usize,
}

impl PoseGraph {
    /// A graph whose vertex ids are the pose indices `0..n`.
    pub fn new(poses: Vec<Se2>, edges: Vec<Edge>) -> Self {
        let ids = (0..poses.len() as u64).collect();
        Self { poses, edges, ids }
    }

    /// Total `χ² = Σ eᵀ Ω e` over all edges at the current poses. Assumes a valid graph
    /// (see [`PoseGraph::validate`]); edges with out-of-range indices are skipped.
    pub fn chi2(&self) -> f64 {
        self.edges
            .iter()
            .filter_map(|e| {
                let pi = self.poses.get(e.from.index())?;
                let pj = self.poses.get(e.to.index())?;
                Some(e.chi2(pi, pj))
            })
            .sum()
    }

    /// Number of odometry and loop edges.
    pub fn edge_counts(&self) -> EdgeCounts {
        let mut c = EdgeCounts::default();
        for e in &self.edges {
            match e.kind {
                EdgeKind::Odometry => c.odometry += 1,
                EdgeKind::Loop => c.loops += 1,
            }
        }
        c
    }

    /// Checks that the graph can be optimized: at least one pose, finite poses, `ids` of the
    /// right length, edges between distinct existing poses with finite measurements and
    /// symmetric positive-definite information.
    pub fn validate(&self) -> Result<(), GraphError> {
        if self.poses.is_empty() {
            return Err(GraphError::Invalid("graph has no poses".into()));
        }
        if self.ids.len() != self.poses.len() {
            return Err(GraphError::Invalid(format!(
                "{} ids for {} poses",
                self.ids.len(),
                self.poses.len()
            )));
        }
        if let Some(k) = self.poses.iter().position(|p| !p.is_finite()) {
            return Err(GraphError::Invalid(format!("pose {k} is not finite")));
        }
        let n = self.poses.len();
        for (k, e) in self.edges.iter().enumerate() {
            if e.from.index() >= n || e.to.index() >= n {
                return Err(GraphError::Invalid(format!(
                    "edge {k} ({} -> {}) references a pose outside 0..{n}",
                    e.from, e.to
                )));
            }
            if e.from == e.to {
                return Err(GraphError::Invalid(format!(
                    "edge {k} connects pose {} to itself",
                    e.from
                )));
            }
            if !e.measurement.is_finite() {
                return Err(GraphError::Invalid(format!(
                    "edge {k} has a non-finite measurement"
                )));
            }
            check_information(&e.information)
                .map_err(|m| GraphError::Invalid(format!("edge {k}: {m}")))?;
        }
        Ok(())
    }
}

/// Checks that an information matrix is finite, symmetric and positive definite.
pub(crate) fn check_information(info: &Matrix3<f64>) -> Result<(), String> {
    if info.iter().any(|v| !v.is_finite()) {
        return Err("information matrix is not finite".into());
    }
    let scale = info.amax().max(f64::MIN_POSITIVE);
    if (info - info.transpose()).amax() > 1e-9 * scale {
        return Err("information matrix is not symmetric".into());
    }
    match info.cholesky() {
        Some(ch) if ch.l().diagonal().iter().all(|d| *d > 0.0) => Ok(()),
        _ => Err("information matrix is not positive definite".into()),
    }
}
