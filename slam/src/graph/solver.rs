//! Gauss–Newton and Levenberg–Marquardt on the sparse normal equations (Eq 3.34–3.42, 5.10–5.11).
//!
//! Linearizing every edge error (Eq 5.2) with its Jacobians `A_ij`, `B_ij` (Eq 5.8–5.9) gives the
//! normal equations `H Δx = −b` with `H = Σ J_ijᵀ Ω_ij J_ij` and `b = Σ J_ijᵀ Ω_ij e_ij`
//! (Eq 3.38–3.41 weighted by Ω as in Eq 5.11). H is block-sparse with 3×3 blocks: the diagonal
//! blocks of every pose and one off-diagonal block per connected pose pair. Node 0 is the gauge:
//! its rows/columns are dropped, so the state is the `3(n−1)` increments of poses 1..n, applied
//! additively (`x ← x + Δx`, θ re-normalized).
//!
//! The upper triangle of H is stored in compressed-column form with a sparsity pattern and
//! per-edge scatter indices computed once; faer's sparse Cholesky (AMD ordering, simplicial or
//! supernodal) is analysed symbolically once and refactorized numerically every iteration into
//! reused buffers. No dense inverse is ever formed.
//!
//! - Gauss–Newton (the thesis's method): `Δx = −H⁻¹ b`, every step accepted.
//! - Levenberg–Marquardt: `(H + λ D) Δx = −b` with `D = clamp(diag H, 1e−6, 1e32)`; a step is
//!   accepted only if it lowers the cost (gain ratio ρ = actual / predicted decrease > 0), with
//!   Marquardt's schedule `λ ← λ/10` on success, `λ ← 10λ` on a rejected step. `λ₀ = 1e-9`: the
//!   soft (long-wavelength) modes of a pose graph have eigenvalues far below `diag H`, so a
//!   larger relative damping slows the first iterations badly.
//!
//! Robust kernels ([`RobustKernel`]) are applied by IRLS: the weight `w = ρ'(eᵀΩe)` scales each
//! edge's Ω at every linearization, and the cost minimized is `Σ ρ(eᵀΩe)`. With
//! `robust_continuation` (default) the kernel starts widened so that every edge is an inlier and
//! is narrowed stage by stage to the requested width (graduated non-convexity), so that correct
//! loops with large errors under the odometry initial guess are not switched off.
//! Convergence: relative cost decrease below `relative_tolerance`, a step with
//! `‖Δx‖∞ ≤ step_tolerance (‖x‖∞ + step_tolerance)`, or `max_iterations`.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, SymbolicCholesky, SymmetricOrdering,
};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};
use nalgebra::{Matrix3, Vector3};

use super::checks::check_connected;
use super::edge::EdgeKind;
use super::graph::PoseGraph;
use super::node::NodeId;
use super::options::check_options;
pub use super::options::{Method, SolveReport, SolverOptions};
use super::robust::RobustKernel;
use super::GraphError;
use crate::se2::Se2;

/// Problems with at least this many unknowns use the supernodal Cholesky kernel.
const SUPERNODAL_MIN_DIM: usize = 3000;

/// Graduated robustness: the kernel width is halved once an accepted step lowers the cost by
/// less than this fraction (the current stage has nearly converged).
const STAGE_TOLERANCE: f64 = 1e-2;

/// Factor by which λ shrinks after a successful step (and 1/factor after a rejected one).
const LAMBDA_SHRINK: f64 = 0.1;

/// Scatter indices of one edge into the CSC value array of H and into b.
#[derive(Debug, Clone, Copy)]
struct EdgeSlots {
    /// Free block index of `from` (pose index − 1), `None` for the gauge.
    bi: Option<usize>,
    /// Free block index of `to`.
    bj: Option<usize>,
    /// Value positions of the upper off-diagonal block (row-major 3×3) and whether that block is
    /// `H_ji` (from > to) rather than `H_ij`.
    off: Option<([usize; 9], bool)>,
}

/// A reusable solver for graphs with one fixed topology: sparsity pattern, scatter indices,
/// symbolic factorization and all work buffers are built once in [`Solver::new`].
pub struct Solver {
    n_poses: usize,
    pairs: Vec<(NodeId, NodeId)>,
    pub(super) dim: usize,
    pub(super) col_ptr: Vec<usize>,
    pub(super) row_idx: Vec<usize>,
    /// Positions of (a, b), a ≤ b, of each diagonal block (row-major, lower entries unused).
    diag_pos: Vec<[usize; 9]>,
    /// Position of each scalar diagonal entry.
    diag_entries: Vec<usize>,
    slots: Vec<EdgeSlots>,
    pub(super) symbolic: Option<SymbolicCholesky<usize>>,
    pub(super) h: Vec<f64>,
    h_damped: Vec<f64>,
    pub(super) l_values: Vec<f64>,
    b: Vec<f64>,
    dx: Vec<f64>,
    mem: MemBuffer,
    candidate: Vec<Se2>,
}

impl Solver {
    /// Analyses the graph's structure (validating it first) and computes the symbolic
    /// factorization of its normal equations.
    pub fn new(graph: &PoseGraph) -> Result<Self, GraphError> {
        graph.validate()?;
        check_connected(graph)?;
        let n = graph.poses.len();
        let nb = n - 1;
        let dim = 3 * nb;
        let free = |k: usize| if k == 0 { None } else { Some(k - 1) };
        // Off-diagonal block rows per column block (upper triangle: row < col).
        let mut cols: Vec<Vec<usize>> = vec![Vec::new(); nb];
        for e in &graph.edges {
            if let (Some(a), Some(b)) = (free(e.from.index()), free(e.to.index())) {
                let (r, c) = (a.min(b), a.max(b));
                cols[c].push(r);
            }
        }
        for c in &mut cols {
            c.sort_unstable();
            c.dedup();
        }
        let mut col_ptr = Vec::with_capacity(dim + 1);
        let mut row_idx = Vec::new();
        col_ptr.push(0);
        for (c, rows) in cols.iter().enumerate() {
            for b in 0..3 {
                for &r in rows {
                    row_idx.extend_from_slice(&[3 * r, 3 * r + 1, 3 * r + 2]);
                }
                row_idx.extend((0..=b).map(|a| 3 * c + a));
                col_ptr.push(row_idx.len());
            }
        }
        let diag_pos: Vec<[usize; 9]> = (0..nb)
            .map(|c| {
                let mut p = [0usize; 9];
                for b in 0..3 {
                    for a in 0..=b {
                        p[a * 3 + b] = col_ptr[3 * c + b] + 3 * cols[c].len() + a;
                    }
                }
                p
            })
            .collect();
        let diag_entries: Vec<usize> = (0..dim).map(|j| col_ptr[j + 1] - 1).collect();
        let slots = graph
            .edges
            .iter()
            .map(|e| {
                let (bi, bj) = (free(e.from.index()), free(e.to.index()));
                let off = match (bi, bj) {
                    (Some(a), Some(b)) => {
                        let (r, c) = (a.min(b), a.max(b));
                        let k = cols[c].binary_search(&r).unwrap_or(0);
                        let mut p = [0usize; 9];
                        for ra in 0..3 {
                            for cb in 0..3 {
                                p[ra * 3 + cb] = col_ptr[3 * c + cb] + 3 * k + ra;
                            }
                        }
                        Some((p, a > b))
                    }
                    _ => None,
                };
                EdgeSlots { bi, bj, off }
            })
            .collect();
        let nnz = row_idx.len();
        let (symbolic, mem) = if dim > 0 {
            let pattern = SymbolicSparseColMatRef::new_checked(dim, dim, &col_ptr, None, &row_idx);
            let symbolic = factorize_symbolic_cholesky(
                pattern,
                Side::Upper,
                SymmetricOrdering::Amd,
                CholeskySymbolicParams {
                    // faer's automatic choice picks the simplicial kernel for all four public
                    // graphs; the supernodal one is ~20 % faster on the larger ones (manhattan).
                    supernodal_flop_ratio_threshold: if dim >= SUPERNODAL_MIN_DIM {
                        SupernodalThreshold::FORCE_SUPERNODAL
                    } else {
                        SupernodalThreshold::AUTO
                    },
                    ..Default::default()
                },
            )
            .map_err(|e| GraphError::Numerical(format!("symbolic factorization: {e:?}")))?;
            let req = symbolic
                .factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default())
                .or(symbolic.solve_in_place_scratch::<f64>(1, Par::Seq));
            let mem = MemBuffer::try_new(req)
                .map_err(|_| GraphError::Numerical("out of memory for the factorization".into()))?;
            (Some(symbolic), mem)
        } else {
            (None, MemBuffer::new(faer::dyn_stack::StackReq::empty()))
        };
        let len_val = symbolic.as_ref().map_or(0, |s| s.len_val());
        Ok(Self {
            n_poses: n,
            pairs: graph.edges.iter().map(|e| (e.from, e.to)).collect(),
            dim,
            col_ptr,
            row_idx,
            diag_pos,
            diag_entries,
            slots,
            symbolic,
            h: vec![0.0; nnz],
            h_damped: vec![0.0; nnz],
            l_values: vec![0.0; len_val],
            b: vec![0.0; dim],
            dx: vec![0.0; dim],
            mem,
            candidate: graph.poses.clone(),
        })
    }

    /// Optimizes `graph.poses` in place. The graph must have the topology this solver was built
    /// for (same pose count and edge endpoints); measurements and information may differ.
    pub fn solve(
        &mut self,
        graph: &mut PoseGraph,
        opts: &SolverOptions,
    ) -> Result<SolveReport, GraphError> {
        self.check_topology(graph)?;
        graph.validate()?;
        check_options(opts)?;
        let robust_mask: Vec<bool> = graph
            .edges
            .iter()
            .map(|e| !(opts.robust_loops_only && e.kind == EdgeKind::Odometry))
            .collect();
        let chi2_initial = graph.chi2();
        let cost_initial = cost(graph, &graph.poses, opts.robust, &robust_mask);
        if !cost_initial.is_finite() {
            return Err(GraphError::Numerical("initial cost is not finite".into()));
        }
        let mut report = SolveReport {
            iterations: 0,
            chi2_initial,
            chi2_final: chi2_initial,
            cost_initial,
            cost_final: cost_initial,
            converged: false,
        };
        if self.dim == 0 || cost_initial == 0.0 {
            report.converged = true;
            return Ok(report);
        }
        // Graduated robustness: widen the kernel so that every edge starts as an inlier.
        let mut scale = 1.0f64;
        if opts.robust_continuation && opts.robust != RobustKernel::None {
            let max_s = graph
                .edges
                .iter()
                .zip(&robust_mask)
                .skip(opts.solved_edges)
                .filter(|(_, &m)| m)
                .map(|(e, _)| e.chi2(&graph.poses[e.from.index()], &graph.poses[e.to.index()]))
                .fold(0.0f64, f64::max);
            let k2 = match opts.robust {
                RobustKernel::Huber(k) | RobustKernel::Cauchy(k) => k * k,
                RobustKernel::Dcs(phi) => phi,
                RobustKernel::None => 1.0,
            };
            scale = (max_s / k2).sqrt().max(1.0);
        }
        let mut kernel = opts.robust.widened(scale);
        let mut cost_now = cost(graph, &graph.poses, kernel, &robust_mask);
        let mut lambda = opts.initial_lambda;
        self.assemble(graph, kernel, &robust_mask);
        'outer: while report.iterations < opts.max_iterations {
            report.iterations += 1;
            loop {
                let damping = match opts.method {
                    Method::GaussNewton => 0.0,
                    Method::LevenbergMarquardt => lambda,
                };
                if !self.factor_and_solve(damping) {
                    match opts.method {
                        Method::GaussNewton => {
                            return Err(GraphError::Numerical(format!(
                                "Gauss–Newton: normal equations are not positive definite \
                                 (indeterminate system) at iteration {}",
                                report.iterations
                            )))
                        }
                        Method::LevenbergMarquardt => {
                            lambda /= LAMBDA_SHRINK;
                            if lambda > 1e32 {
                                break 'outer;
                            }
                            continue;
                        }
                    }
                }
                let step_inf = self.dx.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                let x_inf = graph.poses.iter().fold(0.0f64, |m, p| {
                    m.max(p.x.abs()).max(p.y.abs()).max(p.theta.abs())
                });
                let tiny_step = step_inf <= opts.step_tolerance * (x_inf + opts.step_tolerance);
                for (k, c) in self.candidate.iter_mut().enumerate() {
                    let p = &graph.poses[k];
                    *c = if k == 0 {
                        *p
                    } else {
                        let d = &self.dx[3 * (k - 1)..3 * k];
                        Se2::new(p.x + d[0], p.y + d[1], p.theta + d[2])
                    };
                }
                let cost_new = cost(graph, &self.candidate, kernel, &robust_mask);
                match opts.method {
                    Method::GaussNewton => {
                        if !cost_new.is_finite() {
                            return Err(GraphError::Numerical(
                                "Gauss–Newton step produced a non-finite cost".into(),
                            ));
                        }
                        graph.poses.copy_from_slice(&self.candidate);
                        let decrease = (cost_now - cost_new) / cost_now;
                        cost_now = cost_new;
                        if scale > 1.0 && decrease.abs() < STAGE_TOLERANCE {
                            scale = (scale / 2.0).max(1.0);
                            kernel = opts.robust.widened(scale);
                            cost_now = cost(graph, &graph.poses, kernel, &robust_mask);
                            self.assemble(graph, kernel, &robust_mask);
                            break;
                        }
                        if scale <= 1.0 && (tiny_step || decrease.abs() < opts.relative_tolerance) {
                            report.converged = true;
                            break 'outer;
                        }
                        self.assemble(graph, kernel, &robust_mask);
                        break;
                    }
                    Method::LevenbergMarquardt => {
                        if tiny_step {
                            if scale > 1.0 {
                                scale = (scale / 2.0).max(1.0);
                                kernel = opts.robust.widened(scale);
                                cost_now = cost(graph, &graph.poses, kernel, &robust_mask);
                                self.assemble(graph, kernel, &robust_mask);
                                break;
                            }
                            report.converged = true;
                            break 'outer;
                        }
                        // Predicted decrease of the quadratic model: −bᵀΔ + λ ΔᵀDΔ.
                        let mut predicted = 0.0;
                        for (j, d) in self.dx.iter().enumerate() {
                            let dj = self.h[self.diag_entries[j]].clamp(1e-6, 1e32);
                            predicted += -self.b[j] * d + lambda * dj * d * d;
                        }
                        let rho = (cost_now - cost_new) / predicted;
                        let change = (cost_now - cost_new) / cost_now;
                        if cost_new.is_finite() && change.abs() < opts.relative_tolerance {
                            // At the minimum to within the tolerance (even a rejected step
                            // would not change the cost meaningfully).
                            if cost_new < cost_now {
                                graph.poses.copy_from_slice(&self.candidate);
                                cost_now = cost_new;
                            }
                            if scale > 1.0 {
                                scale = (scale / 2.0).max(1.0);
                                kernel = opts.robust.widened(scale);
                                cost_now = cost(graph, &graph.poses, kernel, &robust_mask);
                                self.assemble(graph, kernel, &robust_mask);
                                break;
                            }
                            report.converged = true;
                            break 'outer;
                        }
                        if cost_new.is_finite() && cost_new < cost_now && rho > 0.0 {
                            graph.poses.copy_from_slice(&self.candidate);
                            let decrease = (cost_now - cost_new) / cost_now;
                            cost_now = cost_new;
                            lambda = (lambda * LAMBDA_SHRINK).max(1e-15);
                            if scale > 1.0 && decrease < STAGE_TOLERANCE {
                                scale = (scale / 2.0).max(1.0);
                                kernel = opts.robust.widened(scale);
                                cost_now = cost(graph, &graph.poses, kernel, &robust_mask);
                                self.assemble(graph, kernel, &robust_mask);
                                break;
                            }
                            if scale <= 1.0 && decrease < opts.relative_tolerance {
                                report.converged = true;
                                break 'outer;
                            }
                            self.assemble(graph, kernel, &robust_mask);
                            break;
                        }
                        lambda /= LAMBDA_SHRINK;
                        if lambda > 1e32 {
                            // No descent possible: at a (numerical) minimum.
                            lambda = opts.initial_lambda;
                            if scale > 1.0 {
                                scale = (scale / 2.0).max(1.0);
                                kernel = opts.robust.widened(scale);
                                cost_now = cost(graph, &graph.poses, kernel, &robust_mask);
                                self.assemble(graph, kernel, &robust_mask);
                                break;
                            }
                            report.converged = true;
                            break 'outer;
                        }
                    }
                }
            }
        }
        report.chi2_final = graph.chi2();
        report.cost_final = if scale > 1.0 {
            cost(graph, &graph.poses, opts.robust, &robust_mask)
        } else {
            cost_now
        };
        Ok(report)
    }

    pub(super) fn check_topology(&self, graph: &PoseGraph) -> Result<(), GraphError> {
        let same = graph.poses.len() == self.n_poses
            && graph.edges.len() == self.pairs.len()
            && graph
                .edges
                .iter()
                .zip(&self.pairs)
                .all(|(e, p)| (e.from, e.to) == *p);
        if same {
            Ok(())
        } else {
            Err(GraphError::Invalid(
                "graph topology differs from the one the solver was built for".into(),
            ))
        }
    }

    /// Fills `h` (upper triangle) and `b` at the current poses with IRLS weights.
    pub(super) fn assemble(&mut self, graph: &PoseGraph, kernel: RobustKernel, mask: &[bool]) {
        self.h.iter_mut().for_each(|v| *v = 0.0);
        self.b.iter_mut().for_each(|v| *v = 0.0);
        for ((edge, slot), &robust) in graph.edges.iter().zip(&self.slots).zip(mask) {
            let pi = &graph.poses[edge.from.index()];
            let pj = &graph.poses[edge.to.index()];
            let (e, a, bj) = edge.linearize(pi, pj);
            let omega_e = edge.information * e;
            let w = if robust {
                kernel.weight(e.dot(&omega_e))
            } else {
                1.0
            };
            let omega = edge.information * w;
            let we = omega_e * w;
            if let Some(i) = slot.bi {
                let oa = omega * a;
                add_diag(&mut self.h, &self.diag_pos[i], &(a.transpose() * oa));
                add_vec(&mut self.b, i, &(a.transpose() * we));
                if let Some((pos, swapped)) = slot.off {
                    let hij = a.transpose() * omega * bj;
                    let blk = if swapped { hij.transpose() } else { hij };
                    for (k, p) in pos.iter().enumerate() {
                        self.h[*p] += blk[(k / 3, k % 3)];
                    }
                }
            }
            if let Some(j) = slot.bj {
                add_diag(
                    &mut self.h,
                    &self.diag_pos[j],
                    &(bj.transpose() * omega * bj),
                );
                add_vec(&mut self.b, j, &(bj.transpose() * we));
            }
        }
    }

    /// Factorizes `H + λ D` and solves for `dx = −(H + λD)⁻¹ b`. False if not positive definite.
    fn factor_and_solve(&mut self, lambda: f64) -> bool {
        let Some(symbolic) = self.symbolic.as_ref() else {
            return false;
        };
        self.h_damped.copy_from_slice(&self.h);
        if lambda > 0.0 {
            for &p in &self.diag_entries {
                self.h_damped[p] += lambda * self.h[p].clamp(1e-6, 1e32);
            }
        }
        let pattern = SymbolicSparseColMatRef::new_checked(
            self.dim,
            self.dim,
            &self.col_ptr,
            None,
            &self.row_idx,
        );
        let mat = SparseColMatRef::new(pattern, &self.h_damped);
        let llt = match symbolic.factorize_numeric_llt(
            &mut self.l_values,
            mat,
            Side::Upper,
            LltRegularization::default(),
            Par::Seq,
            MemStack::new(&mut self.mem),
            Default::default(),
        ) {
            Ok(l) => l,
            Err(_) => return false,
        };
        for (d, b) in self.dx.iter_mut().zip(&self.b) {
            *d = -b;
        }
        let rhs = MatMut::from_column_major_slice_mut(&mut self.dx, self.dim, 1);
        llt.solve_in_place_with_conj(Conj::No, rhs, Par::Seq, MemStack::new(&mut self.mem));
        self.dx.iter().all(|v| v.is_finite())
    }
}

/// Optimizes `graph.poses` in place (pose 0 fixed). Builds a [`Solver`] and runs it once.
pub fn optimize(graph: &mut PoseGraph, opts: &SolverOptions) -> Result<SolveReport, GraphError> {
    let mut solver = Solver::new(graph)?;
    solver.solve(graph, opts)
}

#[inline]
fn add_diag(h: &mut [f64], pos: &[usize; 9], m: &Matrix3<f64>) {
    for b in 0..3 {
        for a in 0..=b {
            h[pos[a * 3 + b]] += m[(a, b)];
        }
    }
}

#[inline]
fn add_vec(b: &mut [f64], block: usize, v: &Vector3<f64>) {
    b[3 * block] += v[0];
    b[3 * block + 1] += v[1];
    b[3 * block + 2] += v[2];
}

/// Robust cost `Σ ρ(eᵀΩe)` of the graph's edges evaluated at `poses`.
fn cost(graph: &PoseGraph, poses: &[Se2], kernel: RobustKernel, mask: &[bool]) -> f64 {
    graph
        .edges
        .iter()
        .zip(mask)
        .map(|(e, &robust)| {
            let s = e.chi2(&poses[e.from.index()], &poses[e.to.index()]);
            if robust {
                kernel.rho(s)
            } else {
                s
            }
        })
        .sum()
}
