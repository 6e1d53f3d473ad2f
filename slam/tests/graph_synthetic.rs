//! Synthetic Manhattan-world pose graphs: the optimizer recovers the truth within the noise,
//! GN and LM agree, the normal equations match finite differences, and robust kernels survive
//! wrong loop closures.

use std::f64::consts::FRAC_PI_2;

use nalgebra::{Matrix3, SVector, Vector1, Vector3, Vector6};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use slam::filter::numerical_jacobian;
use slam::graph::{
    dense_normal_equations, optimize, Edge, EdgeKind, Method, NodeId, PoseGraph, RobustKernel, Se2,
    Solver, SolverOptions,
};

/// Lower Cholesky factor L of the measurement covariance Σ = L Lᵀ (x, y, θ; m, m, rad).
fn noise_factor() -> Matrix3<f64> {
    Matrix3::new(0.05, 0.0, 0.0, 0.01, 0.04, 0.0, 0.002, -0.003, 0.02)
}

struct Synthetic {
    truth: Vec<Se2>,
    /// Initial values = odometry chain composed from the true pose 0.
    graph: PoseGraph,
}

/// A measurement of `truth_ij` whose Eq 5.2 error at the truth is exactly `n = L ξ`, ξ ~ N(0, I).
fn noisy(truth_ij: &Se2, l: &Matrix3<f64>, rng: &mut ChaCha8Rng, noise: bool) -> Se2 {
    let n = if noise {
        let xi = Vector3::from_fn(|_, _| StandardNormal.sample(rng));
        l * xi
    } else {
        Vector3::zeros()
    };
    let theta = truth_ij.theta - n[2];
    let (c, s) = (theta.cos(), theta.sin());
    Se2::new(
        truth_ij.x - (c * n[0] - s * n[1]),
        truth_ij.y - (s * n[0] + c * n[1]),
        theta,
    )
}

/// Random walk on a 1 m grid inside a 9 × 9 box, with loop edges whenever a cell is revisited
/// (at most one per pose, to a pose at least 10 steps older).
fn manhattan(seed: u64, n: usize, noise: bool) -> Synthetic {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let l = noise_factor();
    let cov = l * l.transpose();
    let info = cov.try_inverse().expect("covariance is invertible");
    let (mut cx, mut cy, mut dir) = (0i32, 0i32, 0i32);
    let mut cells = vec![(0i32, 0i32)];
    let mut truth = vec![Se2::identity()];
    for _ in 1..n {
        if rng.random_bool(0.3) {
            dir += if rng.random_bool(0.5) { 1 } else { -1 };
        }
        loop {
            let (dx, dy) = [(1, 0), (0, 1), (-1, 0), (0, -1)][dir.rem_euclid(4) as usize];
            if (cx + dx).abs() <= 4 && (cy + dy).abs() <= 4 {
                cx += dx;
                cy += dy;
                break;
            }
            dir += 1;
        }
        cells.push((cx, cy));
        truth.push(Se2::new(cx as f64, cy as f64, dir as f64 * FRAC_PI_2));
    }
    let mut edges = Vec::new();
    for i in 0..n - 1 {
        let z = noisy(&truth[i].between(&truth[i + 1]), &l, &mut rng, noise);
        edges.push(Edge::new(NodeId(i), NodeId(i + 1), z, info));
    }
    for j in 11..n {
        let candidates: Vec<usize> = (0..j - 10).filter(|&i| cells[i] == cells[j]).collect();
        if candidates.is_empty() || !rng.random_bool(0.7) {
            continue;
        }
        let i = candidates[rng.random_range(0..candidates.len())];
        let z = noisy(&truth[i].between(&truth[j]), &l, &mut rng, noise);
        edges.push(Edge::new(NodeId(i), NodeId(j), z, info));
    }
    let mut poses = vec![truth[0]];
    for e in edges.iter().take(n - 1) {
        let last = poses[poses.len() - 1];
        poses.push(last.compose(&e.measurement));
    }
    Synthetic {
        truth,
        graph: PoseGraph::new(poses, edges),
    }
}

/// Absolute trajectory error (RMS position error, m); no alignment needed since pose 0 is
/// the true pose and fixed.
fn ate(est: &[Se2], truth: &[Se2]) -> f64 {
    let s: f64 = est
        .iter()
        .zip(truth)
        .map(|(a, b)| (a.x - b.x).powi(2) + (a.y - b.y).powi(2))
        .sum();
    (s / est.len() as f64).sqrt()
}

/// Largest coordinate difference (x, y in m, wrapped θ in rad) between two pose sets.
fn worst_pose_difference(a: &[Se2], b: &[Se2]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(a, b)| {
            (a.x - b.x)
                .abs()
                .max((a.y - b.y).abs())
                .max(slam::se2::wrap_angle(a.theta - b.theta).abs())
        })
        .fold(0.0, f64::max)
}

/// Default solver options with the robust kernel `robust`.
fn robust_opts(robust: RobustKernel) -> SolverOptions {
    SolverOptions {
        robust,
        ..SolverOptions::default()
    }
}

fn opts(method: Method) -> SolverOptions {
    SolverOptions {
        method,
        relative_tolerance: 1e-13,
        step_tolerance: 1e-13,
        ..SolverOptions::default()
    }
}

#[test]
fn exact_data_is_recovered_to_machine_precision() {
    let syn = manhattan(3, 300, false);
    for method in [Method::GaussNewton, Method::LevenbergMarquardt] {
        let mut g = syn.graph.clone();
        // Perturb the (already exact) odometry initialization.
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for p in g.poses.iter_mut().skip(1) {
            *p = Se2::new(
                p.x + rng.random_range(-0.2..0.2),
                p.y + rng.random_range(-0.2..0.2),
                p.theta + rng.random_range(-0.1..0.1),
            );
        }
        let r = optimize(&mut g, &opts(method)).expect("solves");
        let worst = worst_pose_difference(&g.poses, &syn.truth);
        println!(
            "{method:?}: exact data, worst pose error {worst:.2e}, chi2 {:.2e}, {} iterations",
            r.chi2_final, r.iterations
        );
        assert!(r.converged);
        assert!(worst < 1e-9, "worst pose error {worst:e}");
        assert!(r.chi2_final < 1e-14);
    }
}

#[test]
fn noisy_manhattan_recovers_truth_within_noise() {
    let syn = manhattan(42, 400, true);
    let g0 = &syn.graph;
    let counts = g0.edge_counts();
    assert!(counts.loops > 100, "only {} loops", counts.loops);
    let ate_odo = ate(&g0.poses, &syn.truth);
    let mut lm = g0.clone();
    let r_lm = optimize(&mut lm, &opts(Method::LevenbergMarquardt)).expect("LM solves");
    let mut gn = g0.clone();
    let r_gn = optimize(&mut gn, &opts(Method::GaussNewton)).expect("GN solves");
    let ate_lm = ate(&lm.poses, &syn.truth);
    let dof = 3 * g0.edges.len() - 3 * (g0.poses.len() - 1);
    let ratio = r_lm.chi2_final / dof as f64;
    let gn_lm = worst_pose_difference(&gn.poses, &lm.poses);
    println!(
        "poses {} edges {} (loops {}): ATE odometry {ate_odo:.4} m -> optimized {ate_lm:.4} m; \
         chi2 {:.1} -> {:.2}, chi2/dof {ratio:.3} (dof {dof}); LM {} it, GN {} it; |GN-LM| {gn_lm:.2e}",
        g0.poses.len(),
        g0.edges.len(),
        counts.loops,
        r_lm.chi2_initial,
        r_lm.chi2_final,
        r_lm.iterations,
        r_gn.iterations
    );
    assert!(r_lm.converged && r_gn.converged);
    assert!(ate_lm < 0.2 * ate_odo, "ATE {ate_lm} vs odometry {ate_odo}");
    // Per-pose position noise is a few × σ = 0.05 m at most.
    assert!(ate_lm < 0.15, "ATE {ate_lm} m inconsistent with 5 cm noise");
    // χ² of a correct model at its optimum ~ χ²(dof): ratio 1 ± 4·sqrt(2/dof) (≈ ±0.2).
    let tol = 4.0 * (2.0 / dof as f64).sqrt();
    assert!(
        (ratio - 1.0).abs() < tol,
        "chi2/dof = {ratio}, tolerance {tol}"
    );
    assert!(gn_lm < 1e-6, "GN and LM differ by {gn_lm:e}");
    assert!((r_gn.chi2_final - r_lm.chi2_final).abs() < 1e-8 * r_lm.chi2_final);
}

/// Unknowns of the 60-pose graph of `normal_equations_match_finite_differences_…`.
const N_STATE: usize = 180;

/// Gradient of χ² by central differences over every pose coordinate.
fn numeric_gradient(g: &PoseGraph) -> Vec<f64> {
    assert_eq!(3 * g.poses.len(), N_STATE);
    let x0 = SVector::<f64, N_STATE>::from_fn(|i, _| {
        let p = g.poses[i / 3];
        [p.x, p.y, p.theta][i % 3]
    });
    let chi2 = |x: &SVector<f64, N_STATE>| {
        let mut q = g.clone();
        for (k, p) in q.poses.iter_mut().enumerate() {
            *p = Se2::from(Vector3::new(x[3 * k], x[3 * k + 1], x[3 * k + 2]));
        }
        Vector1::new(q.chi2())
    };
    numerical_jacobian(chi2, &x0, 1e-6)
        .iter()
        .copied()
        .collect()
}

#[test]
fn normal_equations_match_finite_differences_and_sparse_step_matches_dense() {
    let syn = manhattan(5, 60, true);
    let g = syn.graph.clone();
    let (h, b) = dense_normal_equations(&g).expect("valid");
    // 2b is the gradient of χ².
    let num = numeric_gradient(&g);
    let scale = b.amax().max(1.0);
    let worst_b = (0..num.len())
        .map(|k| (num[k] - 2.0 * b[k]).abs())
        .fold(0.0, f64::max);
    // H = Σ JᵀΩJ with J from central differences of the edge errors.
    let n = 3 * g.poses.len();
    let mut h_num = nalgebra::DMatrix::<f64>::zeros(n, n);
    for e in &g.edges {
        let (pi, pj) = (g.poses[e.from.index()], g.poses[e.to.index()]);
        let x0 = Vector6::new(pi.x, pi.y, pi.theta, pj.x, pj.y, pj.theta);
        let error = |x: &Vector6<f64>| {
            let pi = Se2::from(Vector3::new(x[0], x[1], x[2]));
            e.error(&pi, &Se2::from(Vector3::new(x[3], x[4], x[5])))
        };
        let j_ij = numerical_jacobian(error, &x0, 1e-6);
        let mut j = nalgebra::DMatrix::<f64>::zeros(3, n);
        for (side, off) in [(0, 3 * e.from.index()), (3, 3 * e.to.index())] {
            for c in 0..3 {
                for r in 0..3 {
                    j[(r, off + c)] = j_ij[(r, side + c)];
                }
            }
        }
        let omega = nalgebra::DMatrix::from_fn(3, 3, |r, c| e.information[(r, c)]);
        h_num += j.transpose() * omega * &j;
    }
    let worst_h = (&h - &h_num).amax() / h.amax();
    println!("normal equations: |2b - grad| = {worst_b:.2e} (|b| {scale:.1e}), |H - H_fd|/|H| = {worst_h:.2e}");
    assert!(worst_b < 1e-6 * scale, "gradient mismatch {worst_b}");
    assert!(worst_h < 1e-7, "H mismatch {worst_h}");

    // One sparse Gauss–Newton step equals the dense solve with pose 0's rows/columns dropped.
    let m = n - 3;
    let h_free = h.view((3, 3), (m, m)).into_owned();
    let b_free = b.rows(3, m).into_owned();
    let dx = h_free
        .cholesky()
        .expect("positive definite")
        .solve(&(-b_free));
    let mut stepped = g.clone();
    let mut solver = Solver::new(&stepped).expect("valid");
    let o = SolverOptions {
        method: Method::GaussNewton,
        max_iterations: 1,
        ..SolverOptions::default()
    };
    solver.solve(&mut stepped, &o).expect("step");
    let mut worst = 0.0f64;
    for k in 1..g.poses.len() {
        let p0 = &g.poses[k];
        let p1 = &stepped.poses[k];
        let base = 3 * (k - 1);
        worst = worst
            .max((p1.x - p0.x - dx[base]).abs())
            .max((p1.y - p0.y - dx[base + 1]).abs())
            .max(slam::se2::wrap_angle(p1.theta - p0.theta - dx[base + 2]).abs());
    }
    println!("sparse vs dense GN step: {worst:.2e}");
    assert!(worst < 1e-9, "sparse step differs from dense by {worst:e}");
    assert_eq!(stepped.poses[0], g.poses[0], "gauge moved");
}

/// Replaces `fraction` of the loop edges by wrong loops between random non-adjacent poses that
/// claim "same place" (the measurement of some correct loop).
fn corrupt(g: &PoseGraph, fraction: f64, seed: u64) -> (PoseGraph, Vec<usize>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = g.clone();
    let n = g.poses.len();
    let loops: Vec<usize> = (0..g.edges.len())
        .filter(|&k| g.edges[k].kind == EdgeKind::Loop)
        .collect();
    let count = (fraction * loops.len() as f64).round() as usize;
    let mut chosen = loops.clone();
    for k in 0..count {
        let r = rng.random_range(k..chosen.len());
        chosen.swap(k, r);
    }
    for &k in &chosen[..count] {
        let (a, b) = loop {
            let a = rng.random_range(0..n);
            let b = rng.random_range(0..n);
            if a.abs_diff(b) > 10 {
                break (a.min(b), a.max(b));
            }
        };
        let template = g.edges[loops[rng.random_range(0..loops.len())]];
        out.edges[k] = Edge::new(
            NodeId(a),
            NodeId(b),
            template.measurement,
            template.information,
        );
    }
    (out, chosen[..count].to_vec())
}

#[test]
fn robust_kernels_survive_wrong_loops() {
    let syn = manhattan(42, 400, true);
    let mut truth_graph = syn.graph.clone();
    truth_graph.poses = syn.truth.clone();
    let per_edge = truth_graph.chi2() / (3 * truth_graph.edges.len()) as f64;
    println!("chi2 at the truth / (3 edges) = {per_edge:.3}");
    assert!(
        (per_edge - 1.0).abs() < 0.15,
        "noise generation inconsistent with Omega"
    );
    let mut clean = syn.graph.clone();
    optimize(&mut clean, &SolverOptions::default()).expect("clean solve");
    let ate_clean = ate(&clean.poses, &syn.truth);
    let (bad, wrong) = corrupt(&syn.graph, 0.10, 9);
    let n_wrong = wrong.len();
    let mut plain = bad.clone();
    optimize(&mut plain, &SolverOptions::default()).expect("plain solve");
    let ate_plain = ate(&plain.poses, &syn.truth);
    println!(
        "{n_wrong} wrong loops: ATE clean {ate_clean:.4} m, plain LS on corrupted {ate_plain:.4} m"
    );
    assert!(
        ate_plain > 3.0 * ate_clean,
        "plain solver not visibly wrecked: {ate_plain}"
    );
    for kernel in [
        RobustKernel::Dcs(RobustKernel::DEFAULT_DCS),
        RobustKernel::Cauchy(RobustKernel::DEFAULT_CAUCHY),
    ] {
        let mut g = bad.clone();
        let r = optimize(&mut g, &robust_opts(kernel)).expect("robust solve");
        let ate_robust = ate(&g.poses, &syn.truth);
        // Every wrong loop ends up (almost) switched off.
        let max_weight = wrong
            .iter()
            .map(|&k| {
                let e = &g.edges[k];
                kernel.weight(e.chi2(&g.poses[e.from.index()], &g.poses[e.to.index()]))
            })
            .fold(0.0, f64::max);
        println!(
            "{kernel:?}: ATE {ate_robust:.4} m ({:+.1} % vs clean), {} iterations, converged {}, \
             largest weight of a wrong loop {max_weight:.1e}",
            100.0 * (ate_robust / ate_clean - 1.0),
            r.iterations,
            r.converged
        );
        assert!(
            max_weight < 0.01,
            "{kernel:?}: a wrong loop kept weight {max_weight}"
        );
        assert!(
            (ate_robust - ate_clean).abs() <= 0.10 * ate_clean,
            "{kernel:?}: ATE {ate_robust} vs clean {ate_clean}"
        );
        // On the clean graph the kernel costs (almost) nothing.
        let mut g = syn.graph.clone();
        optimize(&mut g, &robust_opts(kernel)).expect("robust solve on clean graph");
        let ate_robust_clean = ate(&g.poses, &syn.truth);
        println!("{kernel:?} on the clean graph: ATE {ate_robust_clean:.4} m");
        assert!((ate_robust_clean - ate_clean).abs() <= 0.10 * ate_clean);
    }
}

/// A warm start (`solved_edges`): after the graph is solved with a Cauchy kernel, one more
/// correct loop that agrees with it is added. Graduated robustness widened for every loop (the
/// cold start) redoes the whole continuation, because the wrong loops, switched off at the
/// optimum, have huge χ²; widened only for the new loop, the solve stays at the optimum (within a
/// millimetre) in one iteration, with the wrong loops still switched off.
#[test]
fn a_warm_start_skips_the_continuation_the_solved_loops_do_not_need() {
    let syn = manhattan(42, 400, true);
    let (bad, wrong) = corrupt(&syn.graph, 0.10, 9);
    let kernel = RobustKernel::Cauchy(RobustKernel::DEFAULT_CAUCHY);
    let gn = SolverOptions {
        method: Method::GaussNewton,
        robust: kernel,
        // The loop closer's settings (`LoopClosureConfig::solver_options`).
        max_iterations: 50,
        relative_tolerance: 1e-6,
        ..SolverOptions::default()
    };
    // The newest correct loop is held back, then added to the solved graph.
    let last = (0..bad.edges.len())
        .rev()
        .find(|k| bad.edges[*k].kind == EdgeKind::Loop && !wrong.contains(k))
        .expect("a correct loop");
    let mut before = bad.clone();
    let held = before.edges.remove(last);
    optimize(&mut before, &gn).expect("solve without the held loop");
    let solved = before.edges.len();
    // The new loop agrees with the solved graph, as most loops of a many-lap run do: it
    // measures the relative pose the optimum already has.
    let (pi, pj) = (
        before.poses[held.from.index()],
        before.poses[held.to.index()],
    );
    let mut agreeing = held;
    agreeing.measurement = pi.between(&pj);
    before.edges.push(agreeing);
    let wrong_now: Vec<usize> = wrong
        .iter()
        .map(|&k| if k > last { k - 1 } else { k })
        .collect();
    let mut cold = before.clone();
    let rc = optimize(&mut cold, &gn).expect("cold");
    let mut warm = before.clone();
    let warm_opts = SolverOptions {
        solved_edges: solved,
        ..gn
    };
    let rw = optimize(&mut warm, &warm_opts).expect("warm");
    let stayed = worst_pose_difference(&before.poses, &warm.poses);
    let (ate_cold, ate_warm) = (ate(&cold.poses, &syn.truth), ate(&warm.poses, &syn.truth));
    println!(
        "cold {} iterations, warm {}; the warm start moved the optimum by {stayed:.1e}; \
         ATE cold {ate_cold:.5} m, warm {ate_warm:.5} m",
        rc.iterations, rw.iterations
    );
    assert!(rc.converged && rw.converged);
    assert!(rw.iterations <= 2, "warm: {} iterations", rw.iterations);
    assert!(
        rc.iterations >= 10 * rw.iterations,
        "cold: {}",
        rc.iterations
    );
    // One GN step from where the 1e-6 tolerance stopped the first solve (IRLS converges
    // linearly): it moves the poses by a fraction of a millimetre, against 5 cm of noise.
    assert!(
        stayed < 1e-3,
        "an agreeing loop moved the optimum by {stayed:e}"
    );
    // The continuation redone from scratch ends elsewhere (its stages stop at 1e-6), no better.
    assert!(
        (ate_warm - ate_cold).abs() <= 0.01 * ate_cold,
        "ATE warm {ate_warm} vs cold {ate_cold}"
    );
    for &k in &wrong_now {
        let e = &warm.edges[k];
        let w = kernel.weight(e.chi2(&warm.poses[e.from.index()], &warm.poses[e.to.index()]));
        assert!(w < 0.01, "wrong loop {k} kept weight {w}");
    }
}
