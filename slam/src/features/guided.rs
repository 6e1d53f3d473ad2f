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
//! filters (cross-check, `max_distance`, Lowe ratio). Trains are bucketed in strips of
//! [`STRIP_PX`] across the line's direction, sorted along it, and each query binary-searches in
//! every strip the stretch its band crosses, so the cost is proportional to the band's area
//! rather than to the number of trains. A query at the epipole
//! (a = b = 0) has no line and no candidates.

use nalgebra::{Matrix3, Vector2, Vector3};

use super::matching::{accept, Match, MatchConfig};
use crate::{hamming, Descriptor, SlamError};

/// Width of the strips trains are bucketed in, pixels.
pub const STRIP_PX: f64 = 8.0;

/// Step of each strip's look-up table along its sorted coordinate, pixels.
const STEP_PX: f64 = 4.0;

/// Largest extent of the train points along either axis, pixels (images up to 4096 px): it
/// bounds the strip tables before they are allocated.
pub const MAX_EXTENT_PX: f64 = 4096.0;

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

/// Trains in strips of [`STRIP_PX`] along one axis (`s`), sorted within each strip by the
/// other coordinate (`r`), stored contiguously.
struct Strips {
    origin: f64,
    /// Strip k holds entries `start[k]..start[k + 1]`.
    start: Vec<usize>,
    /// Smallest r, and the number of [`STEP_PX`] steps the r-range spans.
    r_origin: f64,
    steps: usize,
    /// Strip k, step t: the first entry of the strip with r ≥ r_origin + t·STEP_PX, at
    /// `first[k·(steps + 1) + t]`.
    first: Vec<usize>,
    /// Per entry: (r, s, train index), strip by strip, r increasing.
    items: Vec<(f64, f64, usize)>,
}

impl Strips {
    /// Strips along u (`along_u`: s = u, r = v) or along v (s = v, r = u).
    fn new(pts: &[Vector2<f64>], along_u: bool) -> Strips {
        let sr = |p: &Vector2<f64>| if along_u { (p.x, p.y) } else { (p.y, p.x) };
        let (lo, hi) = pts.iter().fold((f64::MAX, f64::MIN), |(lo, hi), p| {
            let s = sr(p).0;
            (lo.min(s), hi.max(s))
        });
        let (r_lo, r_hi) = pts.iter().fold((f64::MAX, f64::MIN), |(lo, hi), p| {
            let r = sr(p).1;
            (lo.min(r), hi.max(r))
        });
        let steps = ((r_hi - r_lo) / STEP_PX) as usize + 1;
        let n = ((hi - lo) / STRIP_PX) as usize + 1;
        let strip = |s: f64| (((s - lo) / STRIP_PX) as usize).min(n - 1);
        let mut items: Vec<(usize, f64, f64, usize)> = pts
            .iter()
            .enumerate()
            .map(|(j, p)| {
                let (s, r) = sr(p);
                (strip(s), r, s, j)
            })
            .collect();
        items.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)).then(a.3.cmp(&b.3)));
        let mut start = vec![0usize; n + 1];
        for it in &items {
            start[it.0 + 1] += 1;
        }
        for k in 0..n {
            start[k + 1] += start[k];
        }
        let items: Vec<(f64, f64, usize)> =
            items.into_iter().map(|(_, r, s, j)| (r, s, j)).collect();
        let mut first = Vec::with_capacity(n * (steps + 1));
        for k in 0..n {
            let strip = &items[start[k]..start[k + 1]];
            for t in 0..=steps {
                let r = r_lo + t as f64 * STEP_PX;
                first.push(start[k] + strip.partition_point(|it| it.0 < r));
            }
        }
        Strips {
            origin: lo,
            start,
            r_origin: r_lo,
            steps,
            first,
            items,
        }
    }

    /// Calls `f(j, s, r)` for every train of every strip whose r lies in the band's r-range
    /// over that strip, for the line k·s + m·r + c = 0 (|m| ≥ |k|) and half-width w.
    fn for_band(&self, (k, m, c): (f64, f64, f64), w: f64, mut f: impl FnMut(usize, f64, f64)) {
        let inv_m = 1.0 / m;
        let half = w * inv_m.abs();
        // r along the line at the strip's two edges: r(s) = −(k·s + c)/m, stepping by STRIP_PX.
        let dr = -k * STRIP_PX * inv_m;
        let mut r1 = -(k * self.origin + c) * inv_m;
        let (steps, inv_step) = (self.steps as f64, 1.0 / STEP_PX);
        for q in 0..self.start.len() - 1 {
            let r0 = r1;
            r1 += dr;
            let end = self.start[q + 1];
            if self.start[q] == end {
                continue;
            }
            let (lo, hi) = (r0.min(r1) - half, r0.max(r1) + half);
            // The table's entry at or below lo (clamped; NaN-free: m ≠ 0), then a short scan.
            let t = ((lo - self.r_origin) * inv_step).clamp(0.0, steps) as usize;
            for &(r, s, j) in &self.items[self.first[q * (self.steps + 1) + t]..end] {
                if r > hi {
                    break;
                }
                if r >= lo {
                    f(j, s, r);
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
    let bad_points = |reason: String| SlamError::InvalidParameter {
        name: "guided matching points",
        reason,
    };
    if query_px.len() != query.len() || train_px.len() != train.len() {
        return Err(bad_points(format!(
            "{} query points for {} descriptors, {} train points for {} descriptors",
            query_px.len(),
            query.len(),
            train_px.len(),
            train.len()
        )));
    }
    if !(band_px > 0.0 && band_px.is_finite()) {
        return Err(SlamError::InvalidParameter {
            name: "band_px",
            reason: format!("{band_px} is not a positive finite width"),
        });
    }
    let finite = |p: &[Vector2<f64>]| p.iter().all(|v| v.iter().all(|c| c.is_finite()));
    if !finite(query_px) || !finite(train_px) || !f.iter().all(|v| v.is_finite()) {
        return Err(bad_points("a point or F has a non-finite entry".into()));
    }
    let extent = |c: fn(&Vector2<f64>) -> f64| {
        let (lo, hi) = train_px.iter().fold((f64::MAX, f64::MIN), |(lo, hi), p| {
            (lo.min(c(p)), hi.max(c(p)))
        });
        hi - lo
    };
    let (ex, ey) = (extent(|p| p.x), extent(|p| p.y));
    if ex > MAX_EXTENT_PX || ey > MAX_EXTENT_PX {
        return Err(bad_points(format!(
            "the train points span {ex} × {ey} px, beyond the limit of {MAX_EXTENT_PX} px per axis"
        )));
    }
    let mut rows = vec![(u32::MAX, usize::MAX, u32::MAX); query.len()];
    let mut cols = vec![(u32::MAX, usize::MAX); train.len()];
    if train.is_empty() {
        return Ok(BandNeighbours { rows, cols });
    }
    // Lines closer to horizontal walk strips along u, the others strips along v.
    let (by_u, by_v) = (Strips::new(train_px, true), Strips::new(train_px, false));
    for (i, x) in query_px.iter().enumerate() {
        let Some((a, b, c)) = line(f, x) else {
            continue;
        };
        let (d1, j1, d2) = &mut rows[i];
        let mut visit = |j: usize, d: u32| {
            if d < *d1 {
                (*d2, *d1, *j1) = (*d1, d, j);
            } else if d == *d1 {
                *d2 = d;
                *j1 = (*j1).min(j);
            } else if d < *d2 {
                *d2 = d;
            }
            let col = &mut cols[j];
            if d < col.0 || (d == col.0 && i < col.1) {
                *col = (d, i);
            }
        };
        if b.abs() >= a.abs() {
            by_u.for_band((a, b, c), band_px, |j, u, v| {
                if (a * u + b * v + c).abs() <= band_px {
                    visit(j, hamming(&query[i], &train[j]));
                }
            });
        } else {
            by_v.for_band((b, a, c), band_px, |j, v, u| {
                if (a * u + b * v + c).abs() <= band_px {
                    visit(j, hamming(&query[i], &train[j]));
                }
            });
        }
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
        .filter_map(|(i, &row)| {
            (row.1 != usize::MAX)
                .then(|| accept(i, row, nn.cols[row.1].1, cfg))
                .flatten()
        })
        .collect())
}
