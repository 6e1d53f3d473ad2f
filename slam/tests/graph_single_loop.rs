//! What one loop closure can correct. A straight chain of odometry edges whose errors are
//! independent from step to step drifts as a random walk. Close it with one exact loop from the
//! last pose to the first, and the least-squares optimum is the conditional mean given that the
//! drift returns to zero: the Brownian bridge `B_k = W_k − (k/N) W_N`. Its mean squared error
//! is `E Σ B_k² / E Σ W_k² = (N² − 1)/6 ÷ N(N + 1)/2 = (N − 1)/(3N)`, so the RMS error falls to
//! `√((N − 1)/(3N)) → 0.577` of the open chain's and no lower, however good the loop.
//!
//! When the drift comes from heading errors instead (the position integrates a heading random
//! walk), the same single loop removes much more, because the loop pins both the end position
//! and the end heading of a smooth error curve.
//!
//! Frames: world x forward, y left; poses (x, y, θ) in metres and radians.

use nalgebra::Matrix3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use slam::graph::{optimize, Edge, EdgeKind, Method, NodeId, PoseGraph, Se2, SolverOptions};

const STEP_M: f64 = 0.1;

/// A straight chain of `n` steps of `STEP_M` along x with one exact loop edge n → 0.
/// `noise[k]` = (δx, δy, δθ) added to odometry step k (body frame of pose k).
/// Returns the graph (initialized by composing the odometry) and the true poses.
fn chain(noise: &[[f64; 3]], sigma: [f64; 3]) -> (PoseGraph, Vec<Se2>) {
    let n = noise.len();
    let truth: Vec<Se2> = (0..=n)
        .map(|k| Se2::new(k as f64 * STEP_M, 0.0, 0.0))
        .collect();
    let info = Matrix3::from_diagonal(&nalgebra::Vector3::new(
        sigma[0].powi(-2),
        sigma[1].powi(-2),
        sigma[2].powi(-2),
    ));
    let mut edges = Vec::new();
    let mut poses = vec![Se2::identity()];
    for (k, d) in noise.iter().enumerate() {
        let z = Se2::new(STEP_M + d[0], d[1], d[2]);
        edges.push(Edge::new(NodeId(k), NodeId(k + 1), z, info));
        let next = poses[k].compose(&z);
        poses.push(next);
    }
    let mut e = Edge::new(
        NodeId(n),
        NodeId(0),
        truth[n].between(&truth[0]),
        Matrix3::identity() * 1e12,
    );
    e.kind = EdgeKind::Loop;
    edges.push(e);
    (PoseGraph::new(poses, edges), truth)
}

fn solve(g: &mut PoseGraph) {
    let opts = SolverOptions {
        method: Method::GaussNewton,
        max_iterations: 50,
        ..SolverOptions::default()
    };
    optimize(g, &opts).expect("the chain solves");
}

/// Σ_k |p_k − t_k|² over the positions.
fn sum_sq(est: &[Se2], truth: &[Se2]) -> f64 {
    est.iter()
        .zip(truth)
        .map(|(e, t)| (e.x - t.x).powi(2) + (e.y - t.y).powi(2))
        .sum()
}

fn gaussian(rng: &mut ChaCha8Rng, sigma: f64) -> f64 {
    let z: f64 = StandardNormal.sample(rng);
    sigma * z
}

#[test]
fn one_exact_loop_on_a_position_random_walk_gives_the_brownian_bridge() {
    // Heading exact (σθ tiny, no heading noise): the problem is linear in the positions and the
    // optimum is the bridge, to solver precision.
    let n = 40;
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let sigma = [0.005, 0.005, 1e-7];
    let noise: Vec<[f64; 3]> = (0..n)
        .map(|_| {
            [
                gaussian(&mut rng, sigma[0]),
                gaussian(&mut rng, sigma[1]),
                0.0,
            ]
        })
        .collect();
    let (mut g, truth) = chain(&noise, sigma);
    let walk = g.poses.clone();
    solve(&mut g);
    let end = (walk[n].x - truth[n].x, walk[n].y - truth[n].y);
    let mut worst: f64 = 0.0;
    for k in 0..=n {
        let f = k as f64 / n as f64;
        let bx = walk[k].x - truth[k].x - f * end.0;
        let by = walk[k].y - truth[k].y - f * end.1;
        worst = worst
            .max((g.poses[k].x - truth[k].x - bx).abs())
            .max((g.poses[k].y - truth[k].y - by).abs());
    }
    println!("optimum vs Brownian bridge: worst {worst:.2e} m (end drift {end:?} m)");
    assert!(worst < 1e-7, "optimum differs from the bridge by {worst} m");
}

/// Mean-square ratio (after / before the loop) over `trials` chains of `n` steps.
fn ms_ratio(n: usize, trials: usize, sigma: [f64; 3], seed: u64) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut before, mut after) = (0.0, 0.0);
    for _ in 0..trials {
        let noise: Vec<[f64; 3]> = (0..n)
            .map(|_| {
                [
                    gaussian(&mut rng, sigma[0]),
                    gaussian(&mut rng, sigma[1]),
                    gaussian(&mut rng, sigma[2]),
                ]
            })
            .collect();
        let (mut g, truth) = chain(&noise, sigma);
        before += sum_sq(&g.poses, &truth);
        solve(&mut g);
        after += sum_sq(&g.poses, &truth);
    }
    after / before
}

#[test]
fn one_loop_cannot_halve_a_position_random_walk_but_can_halve_heading_drift() {
    let (n, trials) = (48, 1000);
    // Position noise only: independent 4.7 mm lateral errors per step (the VO's measured
    // lateral error on the thesis square, 233 driving steps over seeds 1–5).
    let walk = ms_ratio(n, trials, [0.001, 0.0047, 1e-7], 5);
    let theory = (n as f64 - 1.0) / (3.0 * n as f64);
    println!(
        "position random walk, {n} steps: RMS ratio {:.3} (theory {:.3})",
        walk.sqrt(),
        theory.sqrt()
    );
    assert!(
        (walk / theory - 1.0).abs() < 0.08,
        "mean-square ratio {walk} vs theory {theory}"
    );
    assert!(walk.sqrt() > 0.5, "one loop halved a random walk: {walk}");
    // Heading noise only: 0.1° per step, the position integrates the heading.
    let heading = ms_ratio(n, trials, [1e-6, 1e-6, 0.1f64.to_radians()], 6);
    println!(
        "heading random walk, {n} steps: RMS ratio {:.3}",
        heading.sqrt()
    );
    assert!(
        heading.sqrt() < 0.5,
        "one loop should halve heading drift: {}",
        heading.sqrt()
    );
}
