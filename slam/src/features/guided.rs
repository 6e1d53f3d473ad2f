//! Guided matching (#15 item 2): Hamming matching restricted to an epipolar band.
//!
//! With a predicted fundamental matrix F (for the VO, from the encoders' relative motion and the
//! calibration, F = K⁻ᵀ [t]ₓ R K⁻¹), query keypoint x₁ (homogeneous, undistorted pixels) can
//! only match train keypoints x₂ near its epipolar line l = F·x₁ = (a, b, c) in the train image:
//!
//!   d(x₂, l) = |a·u₂ + b·v₂ + c| / √(a² + b²) ≤ `band_px`.
//!
//! The candidate pairs are exactly those (i, j). Over them the matcher computes what
//! [`super::matching`] computes over all pairs — per query the best and second-best Hamming
//! distance, per train the best query, ties to the smaller index — and applies the same
//! filters (cross-check, `max_distance`, Lowe ratio). Trains are bucketed in a grid of
//! [`CELL_PX`] cells, and each query visits only the cells its band crosses, so the cost is
//! proportional to the band's area rather than to the number of trains. A query at the epipole
//! (a = b = 0) has no line and no candidates.

use nalgebra::{Matrix3, Vector2, Vector3};

use super::matching::{Match, MatchConfig};
use crate::{hamming, Descriptor, SlamError};

/// Side of the grid cells trains are bucketed in, pixels.
pub const CELL_PX: f64 = 16.0;

/// Best/second-best over the band pairs: per query (best distance, best train, second-best
/// distance), `(u32::MAX, usize::MAX, u32::MAX)` for a query with no candidate; per train
/// (best distance, best query), `(u32::MAX, usize::MAX)` without one.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BandNeighbours {
    /// Per query.
    pub rows: Vec<(u32, usize, u32)>,
    /// Per train.
    pub cols: Vec<(u32, usize)>,
}

/// Trains bucketed by position.
struct Grid {
    origin: Vector2<f64>,
    nx: usize,
    ny: usize,
    /// Train indices of cell (cx, cy) are `items[start[cy·nx + cx]..start[cy·nx + cx + 1]]`,
    /// in increasing order.
    start: Vec<usize>,
    items: Vec<usize>,
}

impl Grid {
    fn new(pts: &[Vector2<f64>]) -> Grid {
        let (mut lo, mut hi) = (pts[0], pts[0]);
        for p in pts {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        let nx = ((hi.x - lo.x) / CELL_PX) as usize + 1;
        let ny = ((hi.y - lo.y) / CELL_PX) as usize + 1;
        let cell = |p: &Vector2<f64>| {
            let cx = (((p.x - lo.x) / CELL_PX) as usize).min(nx - 1);
            let cy = (((p.y - lo.y) / CELL_PX) as usize).min(ny - 1);
            cy * nx + cx
        };
        let mut start = vec![0usize; nx * ny + 1];
        for p in pts {
            start[cell(p) + 1] += 1;
        }
        for k in 0..nx * ny {
            start[k + 1] += start[k];
        }
        let mut fill = start.clone();
        let mut items = vec![0usize; pts.len()];
        for (j, p) in pts.iter().enumerate() {
            let c = cell(p);
            items[fill[c]] = j;
            fill[c] += 1;
        }
        Grid {
            origin: lo,
            nx,
            ny,
            start,
            items,
        }
    }

    /// Calls `f` with every train of every cell the band |a·u + b·v + c| ≤ w (a² + b² = 1) can
    /// touch: walks the grid's columns when the line is closer to horizontal, else its rows.
    fn for_band(&self, (a, b, c): (f64, f64, f64), w: f64, mut f: impl FnMut(usize)) {
        let horizontal = b.abs() >= a.abs();
        // Along the walked axis s (u for a horizontal line), the other coordinate is
        // r(s) = −(k·s + c)/m ± w/|m|, with (k, m) = (a, b) or (b, a).
        let (k, m, n_walk, n_other, o_walk, o_other) = if horizontal {
            (a, b, self.nx, self.ny, self.origin.x, self.origin.y)
        } else {
            (b, a, self.ny, self.nx, self.origin.y, self.origin.x)
        };
        let half = w / m.abs();
        for s in 0..n_walk {
            let (s0, s1) = (
                o_walk + s as f64 * CELL_PX,
                o_walk + (s + 1) as f64 * CELL_PX,
            );
            let (r0, r1) = (-(k * s0 + c) / m, -(k * s1 + c) / m);
            let (lo, hi) = (r0.min(r1) - half, r0.max(r1) + half);
            let (lo, hi) = ((lo - o_other) / CELL_PX, (hi - o_other) / CELL_PX);
            if hi < 0.0 || lo >= n_other as f64 {
                continue;
            }
            let (t0, t1) = (lo.max(0.0) as usize, (hi as usize).min(n_other - 1));
            for t in t0..=t1 {
                let cell = if horizontal {
                    t * self.nx + s
                } else {
                    s * self.nx + t
                };
                for &j in &self.items[self.start[cell]..self.start[cell + 1]] {
                    f(j);
                }
            }
        }
    }
}

/// The normalized epipolar line (a, b, c), a² + b² = 1, of `x` under `f`; `None` at the epipole.
fn line(f: &Matrix3<f64>, x: &Vector2<f64>) -> Option<(f64, f64, f64)> {
    let l = f * Vector3::new(x.x, x.y, 1.0);
    let n = l.x.hypot(l.y);
    (n > 0.0 && n.is_finite()).then(|| (l.x / n, l.y / n, l.z / n))
}

/// Nearest neighbours over the pairs whose train lies within `band_px` of the query's
/// epipolar line `F·x₁` (points in undistorted pixels).
pub fn band_neighbours(
    query_px: &[Vector2<f64>],
    query: &[Descriptor],
    train_px: &[Vector2<f64>],
    train: &[Descriptor],
    f: &Matrix3<f64>,
    band_px: f64,
) -> Result<BandNeighbours, SlamError> {
    if query_px.len() != query.len() || train_px.len() != train.len() {
        return Err(SlamError::InvalidParameter {
            name: "guided matching points",
            reason: format!(
                "{} query points for {} descriptors, {} train points for {} descriptors",
                query_px.len(),
                query.len(),
                train_px.len(),
                train.len()
            ),
        });
    }
    if !(band_px > 0.0 && band_px.is_finite()) {
        return Err(SlamError::InvalidParameter {
            name: "band_px",
            reason: format!("{band_px} is not a positive finite width"),
        });
    }
    let finite = |p: &[Vector2<f64>]| p.iter().all(|v| v.iter().all(|c| c.is_finite()));
    if !finite(query_px) || !finite(train_px) || !f.iter().all(|v| v.is_finite()) {
        return Err(SlamError::InvalidParameter {
            name: "guided matching points",
            reason: "a point or F has a non-finite entry".into(),
        });
    }
    let mut rows = vec![(u32::MAX, usize::MAX, u32::MAX); query.len()];
    let mut cols = vec![(u32::MAX, usize::MAX); train.len()];
    if train.is_empty() {
        return Ok(BandNeighbours { rows, cols });
    }
    let grid = Grid::new(train_px);
    for (i, x) in query_px.iter().enumerate() {
        let Some(l) = line(f, x) else { continue };
        let (d1, j1, d2) = &mut rows[i];
        grid.for_band(l, band_px, |j| {
            let p = &train_px[j];
            if (l.0 * p.x + l.1 * p.y + l.2).abs() > band_px {
                return;
            }
            let d = hamming(&query[i], &train[j]);
            if d < *d1 {
                (*d2, *d1, *j1) = (*d1, d, j);
            } else if d == *d1 {
                *d2 = d;
                *j1 = (*j1).min(j);
            } else if d < *d2 {
                *d2 = d;
            }
            let c = &mut cols[j];
            if d < c.0 || (d == c.0 && i < c.1) {
                *c = (d, i);
            }
        });
    }
    Ok(BandNeighbours { rows, cols })
}

/// Guided matching: [`band_neighbours`] filtered as [`super::matching::filter`] filters the
/// brute-force tables (queries without a candidate give no match).
pub fn match_guided(
    query_px: &[Vector2<f64>],
    query: &[Descriptor],
    train_px: &[Vector2<f64>],
    train: &[Descriptor],
    f: &Matrix3<f64>,
    band_px: f64,
    cfg: &MatchConfig,
) -> Result<Vec<Match>, SlamError> {
    let nn = band_neighbours(query_px, query, train_px, train, f, band_px)?;
    Ok(nn
        .rows
        .iter()
        .enumerate()
        .filter_map(|(i, &(d1, j, d2))| {
            if j == usize::MAX || (cfg.cross_check && nn.cols[j].1 != i) || d1 > cfg.max_distance {
                return None;
            }
            if let Some(r) = cfg.ratio {
                if d2 != u32::MAX && (d1 as f32) >= r * d2 as f32 {
                    return None;
                }
            }
            Some(Match {
                query: i,
                train: j,
                distance: d1,
            })
        })
        .collect())
}
