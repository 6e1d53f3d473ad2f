use super::*;
use crate::nav::map::{Grid, ObstacleMap};
use rand::{RngExt, SeedableRng};

/// An empty `nx` × `ny` grid of 1 m cells with the given cells blocked.
fn grid(nx: usize, ny: usize, blocked: &[(usize, usize)]) -> Grid {
    let mut g = Grid::build(
        &ObstacleMap::default(),
        ((0.0, 0.0), (nx as f64, ny as f64)),
        1.0,
        0.0,
    )
    .expect("grid");
    for &(i, j) in blocked {
        g.set_blocked(i, j, true);
    }
    g
}

/// Dijkstra without a heap: the cheapest cost from `s` to every cell, O(n²).
fn brute_force(g: &Grid, s: (usize, usize)) -> Vec<f64> {
    let n = g.nx * g.ny;
    let mut cost = vec![f64::INFINITY; n];
    let mut done = vec![false; n];
    cost[s.1 * g.nx + s.0] = 0.0;
    loop {
        let Some(k) = (0..n)
            .filter(|&k| !done[k] && cost[k].is_finite())
            .min_by(|&a, &b| cost[a].total_cmp(&cost[b]))
        else {
            return cost;
        };
        done[k] = true;
        for (nc, step) in neighbours(g, (k % g.nx, k / g.nx)) {
            let nk = nc.1 * g.nx + nc.0;
            cost[nk] = cost[nk].min(cost[k] + step);
        }
    }
}

#[test]
fn astar_is_optimal_against_brute_force_dijkstra() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut compared = 0;
    for _ in 0..60 {
        let (nx, ny) = (rng.random_range(3..12), rng.random_range(3..12));
        let blocked: Vec<(usize, usize)> = (0..nx * ny / 3)
            .map(|_| (rng.random_range(0..nx), rng.random_range(0..ny)))
            .collect();
        let g = grid(nx, ny, &blocked);
        let s = (rng.random_range(0..nx), rng.random_range(0..ny));
        let e = (rng.random_range(0..nx), rng.random_range(0..ny));
        let truth = brute_force(&g, s)[e.1 * nx + e.0];
        match astar(&g, s, e) {
            Some((path, cost)) => {
                assert!((cost - truth).abs() < 1e-9, "A* {cost} vs Dijkstra {truth}");
                // The path is connected by legal moves, free, and costs what A* says.
                let mut sum = 0.0;
                for w in path.windows(2) {
                    let step = neighbours(&g, w[0])
                        .find(|(c, _)| *c == w[1])
                        .map(|(_, c)| c);
                    sum += step.expect("a legal move");
                }
                assert!((sum - cost).abs() < 1e-9);
                assert_eq!((path[0], path[path.len() - 1]), (s, e));
                compared += 1;
            }
            None => assert!(
                truth.is_infinite() || !g.is_free(s.0, s.1) || !g.is_free(e.0, e.1),
                "A* found no path where Dijkstra costs {truth}"
            ),
        }
    }
    assert!(compared > 20, "only {compared} reachable cases");
}

#[test]
fn diagonals_do_not_cut_corners() {
    // . #      From (0,0) to (1,1) with (1,0) blocked: not one diagonal step but two axis steps.
    // . .
    let g = grid(2, 2, &[(1, 0)]);
    let (path, cost) = astar(&g, (0, 0), (1, 1)).expect("path");
    assert_eq!(cost, 2.0);
    assert_eq!(path, vec![(0, 0), (0, 1), (1, 1)]);
}

#[test]
fn plan_goes_around_an_inflated_box_and_keeps_clear() {
    // A 0.4 m box between start and goal; inflation 0.2 m.
    let map = ObstacleMap {
        segments: vec![],
        boxes: vec![((1.0, 0.0), (0.4, 0.4), 0.0)],
    };
    let g = Grid::build(&map, ((-0.5, -1.0), (2.5, 1.0)), 0.02, 0.2).expect("grid");
    let p = plan(&g, (0.0, 0.0), (2.0, 0.0)).expect("path");
    assert_eq!(p.points[0], (0.0, 0.0));
    assert_eq!(p.points[p.points.len() - 1], (2.0, 0.0));
    // Every sampled point of the path keeps the inflation radius (less one cell diagonal).
    for w in p.points.windows(2) {
        for k in 0..=50 {
            let t = f64::from(k) / 50.0;
            let q = (
                w[0].0 + t * (w[1].0 - w[0].0),
                w[0].1 + t * (w[1].1 - w[0].1),
            );
            assert!(
                map.distance(q) > 0.2 - 0.02 * std::f64::consts::SQRT_2,
                "{q:?}"
            );
        }
    }
    // The shortest way round a 0.4 m box grown by 0.2 m: two tangents and an arc, ≈ 2.30 m;
    // the grid path after shortcuts is within 3 % of it, and far shorter than the cell path.
    assert!(p.length_m > 2.2 && p.length_m < 2.37, "{}", p.length_m);
    assert!(p.points.len() < 8, "{:?}", p.points);
}

#[test]
fn no_path_into_a_closed_room_is_an_error() {
    let map = ObstacleMap {
        segments: vec![
            ((1.0, 1.0), (2.0, 1.0)),
            ((2.0, 1.0), (2.0, 2.0)),
            ((2.0, 2.0), (1.0, 2.0)),
            ((1.0, 2.0), (1.0, 1.0)),
        ],
        boxes: vec![],
    };
    let g = Grid::build(&map, ((0.0, 0.0), (3.0, 3.0)), 0.05, 0.1).expect("grid");
    assert!(matches!(
        plan(&g, (0.3, 0.3), (1.5, 1.5)),
        Err(NavError::NoPath { .. })
    ));
    assert!(plan(&g, (0.3, 0.3), (2.6, 2.6)).is_ok());
}
