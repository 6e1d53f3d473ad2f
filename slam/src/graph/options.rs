//! Settings and report of the pose-graph solver ([`super::solver`]).

use super::robust::RobustKernel;
use super::GraphError;

/// The nonlinear least-squares method.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Undamped Gauss–Newton (Eq 3.41); fails on indeterminate systems.
    GaussNewton,
    /// Levenberg–Marquardt (damping `λ diag H`, Marquardt ×10 / ÷10 schedule).
    LevenbergMarquardt,
}

/// Solver settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverOptions {
    /// GN or LM.
    pub method: Method,
    /// Maximum number of (outer) iterations.
    pub max_iterations: usize,
    /// Stop when an accepted step lowers the cost by less than this fraction.
    pub relative_tolerance: f64,
    /// Stop when `‖Δx‖∞ ≤ step_tolerance (‖x‖∞ + step_tolerance)`.
    pub step_tolerance: f64,
    /// Robust kernel (IRLS).
    pub robust: RobustKernel,
    /// Apply the kernel to loop edges only (odometry edges stay quadratic).
    pub robust_loops_only: bool,
    /// Initial LM damping λ (relative to `diag H`).
    pub initial_lambda: f64,
    /// Graduated robustness: start with the kernel widened until every edge is an inlier
    /// (plain least squares) and halve the width each time a stage has nearly converged
    /// (accepted step lowering the cost by < 1 %) until it reaches the requested one. Without it a redescending kernel (Cauchy, DCS) started from a poor
    /// odometry guess also switches off the *correct* loops, whose initial errors are huge.
    pub robust_continuation: bool,
    /// Warm start: the first `solved_edges` edges were all in a previous solve with these
    /// options, and the poses are that solve's optimum (plus whatever the newer edges add). Graduated
    /// robustness then widens the kernel only as far as the newer edges need: the older loops
    /// were already weighed at the final width, and widening for an old outlier loop would
    /// redo the whole continuation on every solve. 0 (default): every edge counts.
    pub solved_edges: usize,
}

impl Default for SolverOptions {
    /// LM, ≤ 100 iterations, relative tolerance 1e-9, step tolerance 1e-12, no kernel, λ₀ = 1e-9.
    fn default() -> Self {
        Self {
            method: Method::LevenbergMarquardt,
            max_iterations: 100,
            relative_tolerance: 1e-9,
            step_tolerance: 1e-12,
            robust: RobustKernel::None,
            robust_loops_only: true,
            initial_lambda: 1e-9,
            robust_continuation: true,
            solved_edges: 0,
        }
    }
}

/// Outcome of an optimization.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveReport {
    /// Outer iterations performed (linearizations at which a step was computed).
    pub iterations: usize,
    /// `Σ eᵀΩe` at the initial poses.
    pub chi2_initial: f64,
    /// `Σ eᵀΩe` at the final poses.
    pub chi2_final: f64,
    /// Robust cost `Σ ρ(eᵀΩe)` at the initial poses (equals `chi2_initial` without a kernel).
    pub cost_initial: f64,
    /// Robust cost at the final poses.
    pub cost_final: f64,
    /// A convergence criterion was met (false: iteration limit or LM damping blew up).
    pub converged: bool,
}

/// Checks that every option is usable.
pub(crate) fn check_options(opts: &SolverOptions) -> Result<(), GraphError> {
    let bad = |name: &str, why: &str| Err(GraphError::Invalid(format!("option {name}: {why}")));
    if !opts.robust.is_valid() {
        return bad("robust", "kernel width must be finite and > 0");
    }
    if !(opts.relative_tolerance.is_finite() && opts.relative_tolerance >= 0.0) {
        return bad("relative_tolerance", "must be finite and >= 0");
    }
    if !(opts.step_tolerance.is_finite() && opts.step_tolerance >= 0.0) {
        return bad("step_tolerance", "must be finite and >= 0");
    }
    if !(opts.initial_lambda.is_finite() && opts.initial_lambda > 0.0) {
        return bad("initial_lambda", "must be finite and > 0");
    }
    Ok(())
}
