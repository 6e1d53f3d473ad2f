//! Planner benchmarks (navigation issue, goal ≤ 20 ms): a 10 m × 10 m walled map with 12 boxes at
//! 2 cm cells (500 × 500), inflated by footprint 0.12 m + margin 0.08 m; the grid build, and A*
//! with shortcuts from one corner to the opposite one around the boxes.

use sim::nav::map::{Grid, ObstacleMap};
use sim::nav::planner::plan;

fn main() {
    divan::main();
}

fn map() -> ObstacleMap {
    let c = [(0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0)];
    let segments = (0..4).map(|i| (c[i], c[(i + 1) % 4])).collect();
    let boxes = (0..12)
        .map(|k| {
            let (i, j) = ((k % 4) as f64, (k / 4) as f64);
            ((1.8 + 2.2 * i, 2.0 + 3.0 * j), (1.2, 0.6), 15.0 * i)
        })
        .collect();
    ObstacleMap { segments, boxes }
}

fn grid() -> Grid {
    match Grid::build(&map(), ((0.0, 0.0), (10.0, 10.0)), 0.02, 0.2) {
        Ok(g) => g,
        Err(e) => panic!("{e}"),
    }
}

/// Rasterising and inflating the map.
#[divan::bench]
fn grid_build_10m_2cm() -> Grid {
    grid()
}

/// One plan corner to corner (A* over 250 000 cells, then string pulling).
#[divan::bench]
fn plan_10m_2cm_corner_to_corner(bencher: divan::Bencher) {
    let g = grid();
    bencher.bench_local(|| match plan(&g, (0.4, 0.4), (9.6, 9.6)) {
        Ok(p) => p.length_m,
        Err(e) => panic!("{e}"),
    });
}
