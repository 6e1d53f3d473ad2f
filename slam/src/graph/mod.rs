//! # 2D pose-graph SLAM (§3.3, §5.6)
//!
//! Nodes are robot poses `w_T_i ∈ SE(2)` ([`Se2`], world x forward, y left, θ counter-clockwise,
//! metres / radians), known by their [`NodeId`]; edges are relative-pose measurements `z_ij`
//! with information Ω ([`Edge`], error Eq 5.2, Jacobians Eq 5.8–5.9). [`optimize`] minimizes
//! `χ² = Σ eᵀΩe` by Gauss–Newton (Eq 3.34–3.42, 5.11) or Levenberg–Marquardt on the sparse
//! normal equations, with pose 0 fixed as the gauge and optional robust kernels
//! ([`RobustKernel`], IRLS) so that wrong loop closures cannot wreck the map. [`io`] reads
//! g2o / TORO files and writes g2o.
//!
//! ```
//! use slam::graph::{optimize, Edge, NodeId, PoseGraph, Se2, SolverOptions};
//! use nalgebra::Matrix3;
//! let truth = [Se2::new(0.0, 0.0, 0.0), Se2::new(1.0, 0.0, 0.5), Se2::new(1.5, 1.0, 1.2)];
//! let info = Matrix3::identity();
//! let edges = vec![
//!     Edge::new(NodeId(0), NodeId(1), truth[0].between(&truth[1]), info),
//!     Edge::new(NodeId(1), NodeId(2), truth[1].between(&truth[2]), info),
//!     Edge::new(NodeId(0), NodeId(2), truth[0].between(&truth[2]), info),
//! ];
//! let start = vec![truth[0], Se2::new(0.8, 0.2, 0.3), Se2::new(1.0, 1.4, 1.0)];
//! let mut graph = PoseGraph::new(start, edges);
//! let report = optimize(&mut graph, &SolverOptions::default()).unwrap();
//! assert!(report.chi2_final < 1e-12);
//! assert!((graph.poses[2].x - 1.5).abs() < 1e-6);
//! ```

/// Structural checks and a dense reference assembly of the normal equations (§3.3, Eq 3.38–3.41).
pub mod checks;
/// Edges: the error of Eq 5.2 and its Jacobians Eq 5.8–5.9 (§5.6).
pub mod edge;
/// The pose graph and its total χ² (§3.3, §5.6).
#[allow(clippy::module_inception)]
pub mod graph;
/// g2o and TORO files (not in the thesis).
pub mod io;
/// Marginal covariances of a solved graph, the Laplace approximation (§3.3).
pub mod marginals;
/// Node ids (§3.3, §5.6).
pub mod node;
/// Settings and report of the solver (§3.3, §5.6).
pub mod options;
/// Robust kernels for IRLS (beyond the thesis, whose graph has none).
pub mod robust;
/// Gauss–Newton and Levenberg–Marquardt on the sparse normal equations (Eq 3.34–3.42, 5.10–5.11).
pub mod solver;

/// The graph's node type, re-exported so that graph users need one import path.
pub use crate::se2::Se2;
pub use checks::dense_normal_equations;
pub use edge::{Edge, EdgeKind};
pub use graph::{EdgeCounts, PoseGraph};
pub use io::{parse_graph, read_graph_file, write_g2o, write_toro, Format, ParsedGraph};
pub use marginals::MAX_MARGINAL_POSES;
pub use node::NodeId;
pub use options::{Method, SolveReport, SolverOptions};
pub use robust::RobustKernel;
pub use solver::{optimize, Solver};

/// Errors of the pose-graph module.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GraphError {
    /// Malformed graph file.
    #[error("parse error at line {line}: {msg}")]
    Parse {
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        msg: String,
    },
    /// The file could not be read.
    #[error("i/o error: {0}")]
    Io(String),
    /// The graph or the options are unusable (bad indices, not connected, bad information …).
    #[error("invalid graph: {0}")]
    Invalid(String),
    /// The solver failed (singular / indeterminate normal equations, non-finite cost).
    #[error("numerical failure: {0}")]
    Numerical(String),
}

impl From<GraphError> for crate::SlamError {
    fn from(e: GraphError) -> Self {
        match e {
            GraphError::Parse { line, msg } => crate::SlamError::Parse { line, msg },
            GraphError::Io(m) => crate::SlamError::Numerical(format!("i/o: {m}")),
            GraphError::Invalid(m) => crate::SlamError::InvalidParameter {
                name: "graph",
                reason: m,
            },
            GraphError::Numerical(m) => crate::SlamError::Numerical(m),
        }
    }
}
