//! Marginal covariances of a solved pose graph (the Laplace approximation of §3.3).
//!
//! At the solution the posterior of the free poses is approximated by `N(x*, H⁻¹)`, with
//! `H = Σ J_ijᵀ w_ij Ω_ij J_ij` the Gauss–Newton normal matrix of Eq 3.38–3.41 (Jacobians
//! Eq 5.8–5.9) and `w_ij` the IRLS weight of the final robust kernel, so that a loop the kernel
//! switched off adds no certainty. Node 0 is the gauge: its covariance is zero, and every other
//! pose's covariance is relative to it.
//!
//! The blocks of `H⁻¹` that are asked for are found by solving `H X = E` with the sparse
//! Cholesky factor, `E` holding the unit columns of the requested poses; no dense inverse is
//! formed. The covariance of the relative pose `z = x_i⁻¹ ⊕ x_j` (body frame of i, metres and
//! radians) follows from the Jacobians `A = ∂z/∂x_i`, `B = ∂z/∂x_j` (Eq 5.8–5.9 with `z_ij` the
//! identity):
//!
//! `Σ_z = A Σ_ii Aᵀ + A Σ_ij Bᵀ + B Σ_ji Aᵀ + B Σ_jj Bᵀ`.
//!
//! On a chain (no loop edges) this equals compounding the step covariances along the chain; with
//! loop edges it is smaller, as the loops make the poses between them better known.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};
use nalgebra::Matrix3;

use super::edge::{Edge, EdgeKind};
use super::graph::PoseGraph;
use super::node::NodeId;
use super::solver::{Solver, SolverOptions};
use super::GraphError;
use crate::se2::Se2;

/// Largest number of poses whose joint covariance one call returns.
pub const MAX_MARGINAL_POSES: usize = 64;

impl Solver {
    /// The joint marginal covariance of the poses `nodes` at `graph.poses` (normally the
    /// solution), as `m × m` blocks in row-major order: block `(a, b)` is `Cov(x_a, x_b)`.
    /// `opts` gives the robust kernel whose final-width weights are applied.
    pub fn marginal_covariances(
        &mut self,
        graph: &PoseGraph,
        opts: &SolverOptions,
        nodes: &[NodeId],
    ) -> Result<Vec<Matrix3<f64>>, GraphError> {
        self.check_topology(graph)?;
        graph.validate()?;
        if nodes.len() > MAX_MARGINAL_POSES {
            return Err(GraphError::Invalid(format!(
                "marginal covariances: {} poses requested, at most {MAX_MARGINAL_POSES}",
                nodes.len()
            )));
        }
        if let Some(&k) = nodes.iter().find(|k| k.index() >= graph.poses.len()) {
            return Err(GraphError::Invalid(format!(
                "marginal covariances: pose {k} is not in the graph ({} poses)",
                graph.poses.len()
            )));
        }
        let m = nodes.len();
        let mut blocks = vec![Matrix3::zeros(); m * m];
        let free: Vec<(usize, usize)> = nodes
            .iter()
            .enumerate()
            .filter(|(_, k)| k.index() > 0)
            .map(|(a, k)| (a, k.index() - 1))
            .collect();
        if free.is_empty() || self.symbolic.is_none() {
            return Ok(blocks);
        }
        let mask: Vec<bool> = graph
            .edges
            .iter()
            .map(|e| !(opts.robust_loops_only && e.kind == EdgeKind::Odometry))
            .collect();
        self.assemble(graph, opts.robust, &mask);
        let Some(symbolic) = self.symbolic.as_ref() else {
            return Ok(blocks);
        };
        let cols = 3 * free.len();
        let req = symbolic
            .factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default())
            .or(symbolic.solve_in_place_scratch::<f64>(cols, Par::Seq));
        let mut mem = MemBuffer::try_new(req)
            .map_err(|_| GraphError::Numerical("out of memory for the marginals".into()))?;
        let pattern = SymbolicSparseColMatRef::new_checked(
            self.dim,
            self.dim,
            &self.col_ptr,
            None,
            &self.row_idx,
        );
        let mat = SparseColMatRef::new(pattern, &self.h);
        let llt = symbolic
            .factorize_numeric_llt(
                &mut self.l_values,
                mat,
                Side::Upper,
                LltRegularization::default(),
                Par::Seq,
                MemStack::new(&mut mem),
                Default::default(),
            )
            .map_err(|_| {
                GraphError::Numerical(
                    "marginals: the normal matrix is not positive definite".into(),
                )
            })?;
        let dim = self.dim;
        let mut x = vec![0.0; dim * cols];
        for (c, &(_, b)) in free.iter().enumerate() {
            for r in 0..3 {
                x[(3 * c + r) * dim + 3 * b + r] = 1.0;
            }
        }
        let rhs = MatMut::from_column_major_slice_mut(&mut x, dim, cols);
        llt.solve_in_place_with_conj(Conj::No, rhs, Par::Seq, MemStack::new(&mut mem));
        if !x.iter().all(|v| v.is_finite()) {
            return Err(GraphError::Numerical("marginals are not finite".into()));
        }
        for (ca, &(a, _)) in free.iter().enumerate() {
            for &(b, bb) in &free {
                let blk = &mut blocks[a * m + b];
                for r in 0..3 {
                    for c in 0..3 {
                        // Row r of pose b's block in column c of pose a's solve.
                        blk[(c, r)] = x[(3 * ca + c) * dim + 3 * bb + r];
                    }
                }
            }
        }
        Ok(blocks)
    }

    /// The covariance of the relative pose `x_i⁻¹ ⊕ x_j` at `graph.poses` (module docs).
    pub fn relative_covariance(
        &mut self,
        graph: &PoseGraph,
        opts: &SolverOptions,
        i: NodeId,
        j: NodeId,
    ) -> Result<Matrix3<f64>, GraphError> {
        let s = self.marginal_covariances(graph, opts, &[i, j])?;
        let (_, a, b) = Edge::new(i, j, Se2::identity(), Matrix3::identity())
            .linearize(&graph.poses[i.index()], &graph.poses[j.index()]);
        let cov = a * s[0] * a.transpose()
            + a * s[1] * b.transpose()
            + b * s[2] * a.transpose()
            + b * s[3] * b.transpose();
        Ok((cov + cov.transpose()) * 0.5)
    }
}

#[cfg(test)]
#[path = "marginals_tests.rs"]
mod tests;
