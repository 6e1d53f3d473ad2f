//! Shortest paths on the inflated grid: A* with 8-connectivity, then line-of-sight shortcuts.
//!
//! Moves: the 4 axis neighbours at cost c and the 4 diagonals at cost √2·c, a diagonal only
//! when both axis cells it passes are free (no corner cutting). Heuristic: the octile distance
//! h = c·(max(|Δi|, |Δj|) + (√2 − 1)·min(|Δi|, |Δj|)), admissible and consistent for these
//! moves, so the first expansion of the goal is optimal. Ties are broken by the smaller f, then
//! the smaller cell index, so equal inputs give equal paths. The cell path is then shortened by
//! string pulling: from each kept point, the path is followed while the segment from that point
//! crosses only free cells ([`Grid::line_free`]), and the last such path point is kept next.
//! Frames: world x forward, y left, metres.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use crate::spec::P2;

use super::map::Grid;
use super::NavError;

/// Octile distance between two cells, in cells.
fn octile(a: (usize, usize), b: (usize, usize)) -> f64 {
    let dx = a.0.abs_diff(b.0) as f64;
    let dy = a.1.abs_diff(b.1) as f64;
    dx.max(dy) + (std::f64::consts::SQRT_2 - 1.0) * dx.min(dy)
}

/// The 8 moves (di, dj, cost in cells).
const MOVES: [(i64, i64, f64); 8] = [
    (1, 0, 1.0),
    (-1, 0, 1.0),
    (0, 1, 1.0),
    (0, -1, 1.0),
    (1, 1, std::f64::consts::SQRT_2),
    (1, -1, std::f64::consts::SQRT_2),
    (-1, 1, std::f64::consts::SQRT_2),
    (-1, -1, std::f64::consts::SQRT_2),
];

/// Free neighbours of a cell with their step cost, in cells (the move rules of the module doc).
pub fn neighbours(
    g: &Grid,
    (i, j): (usize, usize),
) -> impl Iterator<Item = ((usize, usize), f64)> + '_ {
    MOVES.iter().filter_map(move |&(di, dj, c)| {
        let (ni, nj) = (i as i64 + di, j as i64 + dj);
        if ni < 0 || nj < 0 {
            return None;
        }
        let (ni, nj) = (ni as usize, nj as usize);
        let ok =
            g.is_free(ni, nj) && (di == 0 || dj == 0 || (g.is_free(ni, j) && g.is_free(i, nj)));
        ok.then_some(((ni, nj), c))
    })
}

/// Cost key for the heap: non-negative finite f64s order like their bit patterns.
fn key(v: f64) -> u64 {
    v.to_bits()
}

/// The cheapest cell path from `start` to `goal` (both included) and its cost in cells, or
/// `None` when the goal cannot be reached (or either cell is blocked).
pub fn astar(
    g: &Grid,
    start: (usize, usize),
    goal: (usize, usize),
) -> Option<(Vec<(usize, usize)>, f64)> {
    if !g.is_free(start.0, start.1) || !g.is_free(goal.0, goal.1) {
        return None;
    }
    let n = g.nx * g.ny;
    let id = |c: (usize, usize)| c.1 * g.nx + c.0;
    let mut cost = vec![f64::INFINITY; n];
    let mut parent = vec![u32::MAX; n];
    let mut closed = vec![false; n];
    let mut open = BinaryHeap::new();
    cost[id(start)] = 0.0;
    open.push(Reverse((key(octile(start, goal)), id(start))));
    while let Some(Reverse((_, k))) = open.pop() {
        if closed[k] {
            continue;
        }
        closed[k] = true;
        let c = (k % g.nx, k / g.nx);
        if c == goal {
            let mut path = vec![c];
            let mut at = k;
            while parent[at] != u32::MAX {
                at = parent[at] as usize;
                path.push((at % g.nx, at / g.nx));
            }
            path.reverse();
            return Some((path, cost[k]));
        }
        for (nc, step) in neighbours(g, c) {
            let nk = id(nc);
            let nv = cost[k] + step;
            if !closed[nk] && nv < cost[nk] {
                cost[nk] = nv;
                parent[nk] = k as u32;
                open.push(Reverse((key(nv + octile(nc, goal)), nk)));
            }
        }
    }
    None
}

/// The free cell nearest to `p` (breadth-first over the 8 moves, up to `max_cells` rings), for a
/// start or goal whose own cell is blocked or outside the grid.
fn nearest_free(g: &Grid, p: P2, max_cells: usize) -> Option<(usize, usize)> {
    let fi = ((p.0 - g.x0) / g.cell_m)
        .floor()
        .clamp(0.0, g.nx as f64 - 1.0) as usize;
    let fj = ((p.1 - g.y0) / g.cell_m)
        .floor()
        .clamp(0.0, g.ny as f64 - 1.0) as usize;
    let mut best: Option<((usize, usize), f64)> = None;
    for ring in 0..=max_cells {
        let (lo_i, hi_i) = (fi.saturating_sub(ring), (fi + ring).min(g.nx - 1));
        let (lo_j, hi_j) = (fj.saturating_sub(ring), (fj + ring).min(g.ny - 1));
        for j in lo_j..=hi_j {
            for i in lo_i..=hi_i {
                let on_ring = i == lo_i || i == hi_i || j == lo_j || j == hi_j;
                if on_ring && g.is_free(i, j) {
                    let c = g.centre(i, j);
                    let d = (c.0 - p.0).hypot(c.1 - p.1);
                    if best.is_none_or(|(_, bd)| d < bd) {
                        best = Some(((i, j), d));
                    }
                }
            }
        }
        if best.is_some() {
            return best.map(|(c, _)| c);
        }
    }
    None
}

/// A planned path: world points from the start to the goal, and its length.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    /// Vertices, metres: the exact start first, the exact goal last.
    pub points: Vec<P2>,
    /// Polyline length, metres.
    pub length_m: f64,
}

/// Polyline length, metres.
pub fn polyline_length(points: &[P2]) -> f64 {
    points
        .windows(2)
        .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
        .sum()
}

/// Plans from `from` to `to` on the grid: A* between their cells (the nearest free cells within
/// 0.5 m when theirs are blocked), then string pulling.
pub fn plan(g: &Grid, from: P2, to: P2) -> Result<Path, NavError> {
    let reach = (0.5 / g.cell_m).ceil() as usize;
    let s = match g.cell_of(from) {
        Some(c) if g.is_free(c.0, c.1) => c,
        _ => nearest_free(g, from, reach).ok_or(NavError::NoPath { from, to })?,
    };
    let e = match g.cell_of(to) {
        Some(c) if g.is_free(c.0, c.1) => c,
        _ => nearest_free(g, to, reach).ok_or(NavError::NoPath { from, to })?,
    };
    let (cells, _) = astar(g, s, e).ok_or(NavError::NoPath { from, to })?;
    let mut pts: Vec<P2> = Vec::with_capacity(cells.len() + 2);
    pts.push(from);
    pts.extend(cells.iter().map(|&(i, j)| g.centre(i, j)));
    pts.push(to);
    let points = shortcut(g, &pts);
    Ok(Path {
        length_m: polyline_length(&points),
        points,
    })
}

/// String pulling (module doc); the first and last points are always kept.
pub fn shortcut(g: &Grid, pts: &[P2]) -> Vec<P2> {
    let Some(&first) = pts.first() else {
        return Vec::new();
    };
    let mut out = vec![first];
    let mut at = 0;
    while at + 1 < pts.len() {
        let mut next = at + 1;
        for k in at + 2..pts.len() {
            if !g.line_free(pts[at], pts[k]) {
                break;
            }
            next = k;
        }
        out.push(pts[next]);
        at = next;
    }
    out
}

/// The point at arc length `s` along a polyline (its end beyond it).
pub fn point_along(pts: &[P2], s: f64) -> P2 {
    point_at(pts, s, false)
}

/// The point at arc length `s` along a polyline; beyond its end, the end, or with
/// `extend_last_leg` the last leg's line continued.
pub(super) fn point_at(pts: &[P2], mut s: f64, extend_last_leg: bool) -> P2 {
    let n = pts.len();
    for (k, w) in pts.windows(2).enumerate() {
        let l = (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1);
        if (s <= l || (extend_last_leg && k + 2 == n)) && l > 0.0 {
            let t = s / l;
            return (
                w[0].0 + t * (w[1].0 - w[0].0),
                w[0].1 + t * (w[1].1 - w[0].1),
            );
        }
        s -= l;
    }
    pts.last().copied().unwrap_or_default()
}

#[cfg(test)]
#[path = "planner_tests.rs"]
mod tests;
