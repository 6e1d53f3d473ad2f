use nalgebra::{Matrix3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::*;
use crate::filter::mean_nees_bounds;
use crate::graph::{dense_normal_equations, optimize, NodeId, RobustKernel};
use crate::se2::wrap_angle;

/// The measurement whose error (Eq 5.2, `e = R_zᵀ (t − t_z)` and `θ − θ_z`) at the true
/// relative pose `z` is `−n`: the graph's information is the inverse covariance of `e`, not of
/// the translation in frame i.
fn perturb(z: &Se2, n: &Vector3<f64>) -> Se2 {
    let t = z.rotate([n.x, n.y]);
    Se2::new(z.x + t[0], z.y + t[1], z.theta + n.z)
}

/// A 2 m square in 16 poses (0.5 m steps, 90° turns at every fourth), with an extra edge from each
/// pose of the second half to the pose 8 before it; measurements are the truth plus noise drawn
/// from the edges' covariance (or exact when `noisy` is false).
fn square_graph(rng: &mut ChaCha8Rng, noisy: bool) -> (Vec<Se2>, PoseGraph) {
    let mut truth = vec![Se2::identity()];
    for k in 1..16 {
        let step = if k % 4 == 0 {
            Se2::new(0.5, 0.0, std::f64::consts::FRAC_PI_2)
        } else {
            Se2::new(0.5, 0.0, 0.0)
        };
        truth.push(truth[k - 1].compose(&step));
    }
    let sd_odo = Vector3::new(0.02, 0.01, 0.01);
    let sd_loop = Vector3::new(0.01, 0.01, 0.005);
    let mut edges = Vec::new();
    let mut noise = |sd: &Vector3<f64>| {
        if noisy {
            Vector3::from_fn(|r, _| Normal::new(0.0, sd[r]).map_or(0.0, |d| d.sample(rng)))
        } else {
            Vector3::zeros()
        }
    };
    let info = |sd: &Vector3<f64>| Matrix3::from_diagonal(&sd.map(|s| 1.0 / (s * s)));
    for k in 1..truth.len() {
        let z = truth[k - 1].between(&truth[k]);
        edges.push(Edge::new(
            NodeId(k - 1),
            NodeId(k),
            perturb(&z, &noise(&sd_odo)),
            info(&sd_odo),
        ));
    }
    for k in 8..truth.len() {
        let z = truth[k - 8].between(&truth[k]);
        edges.push(Edge::new(
            NodeId(k - 8),
            NodeId(k),
            perturb(&z, &noise(&sd_loop)),
            info(&sd_loop),
        ));
    }
    let start = truth.clone();
    (truth, PoseGraph::new(start, edges))
}

#[test]
fn blocks_equal_the_dense_inverse_of_the_normal_matrix() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let (_, mut g) = square_graph(&mut rng, true);
    optimize(&mut g, &SolverOptions::default()).unwrap();
    let (h, _) = dense_normal_equations(&g).unwrap();
    let n = h.nrows();
    // Gauge: drop pose 0.
    let inv = h
        .view((3, 3), (n - 3, n - 3))
        .into_owned()
        .try_inverse()
        .unwrap();
    let nodes = [3, 0, 11, 15];
    let mut solver = Solver::new(&g).unwrap();
    let s = solver
        .marginal_covariances(&g, &SolverOptions::default(), &nodes.map(NodeId))
        .unwrap();
    let mut worst: f64 = 0.0;
    for (a, &na) in nodes.iter().enumerate() {
        for (b, &nb) in nodes.iter().enumerate() {
            let want = if na == 0 || nb == 0 {
                Matrix3::zeros()
            } else {
                inv.fixed_view::<3, 3>(3 * (na - 1), 3 * (nb - 1))
                    .into_owned()
            };
            let scale = inv.amax();
            worst = worst.max((s[a * nodes.len() + b] - want).amax() / scale);
        }
    }
    assert!(worst < 1e-12, "relative error {worst}");
}

#[test]
fn chain_relative_covariance_equals_compounding() {
    // No loops: the relative covariance of 2 → 5 is the step covariances compounded along the
    // chain, Σ ← J_p Σ J_pᵀ + J_u Q J_uᵀ (Eq 5.6), which `se2` Jacobians give independently.
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let (_, full) = square_graph(&mut rng, true);
    let edges: Vec<Edge> = full
        .edges
        .iter()
        .filter(|e| e.to.index() == e.from.index() + 1)
        .cloned()
        .collect();
    let mut g = PoseGraph::new(full.poses.clone(), edges);
    optimize(&mut g, &SolverOptions::default()).unwrap();
    let mut solver = Solver::new(&g).unwrap();
    let got = solver
        .relative_covariance(&g, &SolverOptions::default(), NodeId(2), NodeId(5))
        .unwrap();
    let mut p = Se2::identity();
    let mut cov = Matrix3::zeros();
    for e in &g.edges[2..5] {
        let u = e.measurement;
        let (s, c) = p.theta.sin_cos();
        let (ux, uy) = (u.x, u.y);
        let jp = Matrix3::new(
            1.0,
            0.0,
            -s * ux - c * uy,
            0.0,
            1.0,
            c * ux - s * uy,
            0.0,
            0.0,
            1.0,
        );
        let ju = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
        // The edge's covariance is that of its error, whose translation is in the rotated
        // frame R_zᵀ: in frame i it is R_z Σ_e R_zᵀ.
        let (sz, cz) = u.theta.sin_cos();
        let rz = Matrix3::new(cz, -sz, 0.0, sz, cz, 0.0, 0.0, 0.0, 1.0);
        let q = rz * e.information.try_inverse().unwrap() * rz.transpose();
        cov = jp * cov * jp.transpose() + ju * q * ju.transpose();
        p = p.compose(&u);
    }
    let err = (got - cov).amax() / cov.amax();
    assert!(err < 1e-9, "relative error {err}\n{got}\n{cov}");
}

#[test]
fn relative_covariance_is_consistent_by_nees() {
    // 200 Monte-Carlo graphs: the error of the solved relative pose 4 → 13 against the truth,
    // weighted by its marginal covariance, has mean NEES inside the 95 % χ²(3·200) band.
    let runs = 200;
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut sum = 0.0;
    for _ in 0..runs {
        let (truth, mut g) = square_graph(&mut rng, true);
        optimize(&mut g, &SolverOptions::default()).unwrap();
        let mut solver = Solver::new(&g).unwrap();
        let cov = solver
            .relative_covariance(&g, &SolverOptions::default(), NodeId(4), NodeId(13))
            .unwrap();
        let z = g.poses[4].between(&g.poses[13]);
        let t = truth[4].between(&truth[13]);
        let e = Vector3::new(z.x - t.x, z.y - t.y, wrap_angle(z.theta - t.theta));
        sum += (e.transpose() * cov.try_inverse().unwrap() * e)[0];
    }
    let nees = sum / runs as f64;
    let (lo, hi) = mean_nees_bounds(3, runs, 0.95).unwrap();
    assert!(
        lo <= nees && nees <= hi,
        "mean NEES {nees} outside [{lo}, {hi}]"
    );
}

#[test]
fn loops_shrink_the_relative_covariance_and_a_switched_off_loop_does_not() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let (_, g) = square_graph(&mut rng, false);
    let chain: Vec<Edge> = g
        .edges
        .iter()
        .filter(|e| e.to.index() == e.from.index() + 1)
        .cloned()
        .collect();
    let gc = PoseGraph::new(g.poses.clone(), chain.clone());
    let opts = SolverOptions::default();
    let c_chain = Solver::new(&gc)
        .unwrap()
        .relative_covariance(&gc, &opts, NodeId(0), NodeId(15))
        .unwrap();
    let c_loops = Solver::new(&g)
        .unwrap()
        .relative_covariance(&g, &opts, NodeId(0), NodeId(15))
        .unwrap();
    assert!(
        c_loops.trace() < 0.2 * c_chain.trace(),
        "{} vs {}",
        c_loops.trace(),
        c_chain.trace()
    );
    // One wrong loop 0 → 15 (1 m off, information 1e4) under a Cauchy kernel of width 1 has
    // χ² s = 1e4 at these poses and weight w = 1/(1 + s) ≈ 1e-4. Pose 0 is the gauge, so the
    // loop informs the relative pose directly: Σ⁻¹ = Σ_chain⁻¹ + w Ω, exactly.
    let mut wrong = chain;
    let z = g.poses[0].between(&g.poses[15]);
    let omega = Matrix3::from_diagonal(&Vector3::new(1e4, 1e4, 1e4));
    let loop_edge = Edge::new(
        NodeId(0),
        NodeId(15),
        perturb(&z, &Vector3::new(1.0, 0.0, 0.0)),
        omega,
    );
    let s = loop_edge.chi2(&g.poses[0], &g.poses[15]);
    assert!((s - 1e4).abs() < 1e-6, "{s}");
    wrong.push(loop_edge);
    let gw = PoseGraph::new(g.poses.clone(), wrong);
    let robust = SolverOptions {
        robust: RobustKernel::Cauchy(1.0),
        ..opts
    };
    let c_wrong = Solver::new(&gw)
        .unwrap()
        .relative_covariance(&gw, &robust, NodeId(0), NodeId(15))
        .unwrap();
    let want = (c_chain.try_inverse().unwrap() + omega / (1.0 + s))
        .try_inverse()
        .unwrap();
    let rel = (c_wrong - want).amax() / want.amax();
    assert!(rel < 1e-9, "{rel}");
    // The same loop without a kernel counts in full.
    let c_full = Solver::new(&gw)
        .unwrap()
        .relative_covariance(&gw, &opts, NodeId(0), NodeId(15))
        .unwrap();
    let want_full = (c_chain.try_inverse().unwrap() + omega)
        .try_inverse()
        .unwrap();
    let rel_full = (c_full - want_full).amax() / want_full.amax();
    assert!(rel_full < 1e-9, "{rel_full}");
}

#[test]
fn bad_requests_are_errors() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (_, g) = square_graph(&mut rng, false);
    let mut solver = Solver::new(&g).unwrap();
    let opts = SolverOptions::default();
    assert!(matches!(
        solver.marginal_covariances(&g, &opts, &[NodeId(1), NodeId(16)]),
        Err(GraphError::Invalid(_))
    ));
    let many: Vec<NodeId> = (0..=MAX_MARGINAL_POSES).map(|k| NodeId(k % 16)).collect();
    assert!(matches!(
        solver.marginal_covariances(&g, &opts, &many),
        Err(GraphError::Invalid(_))
    ));
    let zero = solver
        .marginal_covariances(&g, &opts, &[NodeId(0)])
        .unwrap();
    assert_eq!(zero, vec![Matrix3::zeros()]);
}
