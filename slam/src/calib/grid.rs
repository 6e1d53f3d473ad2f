//! Ordering detected corner candidates into the checkerboard's grid of inner corners.
//!
//! The four outer inner-corners are the vertices of the largest-area quadrilateral on the convex
//! hull of the candidates. A homography from the ideal grid to those four predicts every grid
//! position; each is snapped to the nearest candidate within a fraction of a square, the
//! homography is refit on all snapped corners, and prediction and snapping repeat (so lens
//! distortion bends the prediction with the data). A view whose grid is not fully found is
//! rejected with the reason.
//!
//! Labelling: corner (i, j), i < cols along the longer board side, j < rows, index j·cols + i.
//! The labelling never mirrors the board (it keeps the image orientation of the quadrilateral),
//! so all views share one handedness; the remaining 180° ambiguity of a symmetric board only
//! moves each view's board origin, which calibration does not care about.

use nalgebra::{Matrix3, Vector2};

use super::homography::board_homography;
use super::{CalibError, Pattern};

fn cross(o: &Vector2<f64>, a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
}

/// Convex hull (Andrew's monotone chain), counter-clockwise in a y-up frame.
fn convex_hull(points: &[Vector2<f64>]) -> Vec<Vector2<f64>> {
    let mut p: Vec<Vector2<f64>> = points.to_vec();
    p.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let mut lower: Vec<Vector2<f64>> = Vec::new();
    for q in &p {
        while lower.len() >= 2 && cross(&lower[lower.len() - 2], &lower[lower.len() - 1], q) <= 0.0
        {
            lower.pop();
        }
        lower.push(*q);
    }
    let mut upper: Vec<Vector2<f64>> = Vec::new();
    for q in p.iter().rev() {
        while upper.len() >= 2 && cross(&upper[upper.len() - 2], &upper[upper.len() - 1], q) <= 0.0
        {
            upper.pop();
        }
        upper.push(*q);
    }
    lower.pop();
    upper.pop();
    lower.extend(upper);
    lower
}

fn quad_area(q: &[Vector2<f64>; 4]) -> f64 {
    0.5 * (cross(&q[0], &q[1], &q[2]) + cross(&q[0], &q[2], &q[3]))
}

/// The largest-area quadrilateral with vertices on the hull (hull order kept).
fn largest_quad(hull: &[Vector2<f64>]) -> Option<[Vector2<f64>; 4]> {
    let n = hull.len();
    if n < 4 {
        return None;
    }
    let mut best: Option<([Vector2<f64>; 4], f64)> = None;
    // Hulls of grid corners are small (tens of points); O(n⁴) over them is fine.
    for a in 0..n {
        for b in a + 1..n {
            for c in b + 1..n {
                for d in c + 1..n {
                    let q = [hull[a], hull[b], hull[c], hull[d]];
                    let area = quad_area(&q).abs();
                    if best.as_ref().is_none_or(|(_, ba)| area > *ba) {
                        best = Some((q, area));
                    }
                }
            }
        }
    }
    best.map(|(q, _)| q)
}

fn apply(h: &Matrix3<f64>, p: &Vector2<f64>) -> Vector2<f64> {
    let v = h * p.push(1.0);
    v.xy() / v.z
}

/// Orders candidate corners (pixels) into the pattern's grid.
pub fn order_grid(
    candidates: &[Vector2<f64>],
    pattern: &Pattern,
) -> Result<Vec<Vector2<f64>>, CalibError> {
    let need = pattern.cols * pattern.rows;
    if candidates.len() < need {
        return Err(CalibError::Input(format!(
            "board not fully found: {} corner candidates, the pattern has {need}",
            candidates.len()
        )));
    }
    let hull = convex_hull(candidates);
    let quad = largest_quad(&hull)
        .ok_or_else(|| CalibError::Input("board not found: corners are collinear".into()))?;
    // Side lengths decide which pair of opposite sides runs along the columns.
    let side = |a: usize, b: usize| (quad[a] - quad[b]).norm();
    let long01 = side(0, 1) + side(2, 3) >= side(1, 2) + side(3, 0);
    let (c0, c1, c2, c3) = if long01 { (0, 1, 2, 3) } else { (1, 2, 3, 0) };
    let (cols, rows) = (
        pattern.cols.max(pattern.rows),
        pattern.cols.min(pattern.rows),
    );
    // Ideal grid coordinates of the four outer corners, in hull order.
    let ideal = [
        Vector2::new(0.0, 0.0),
        Vector2::new((cols - 1) as f64, 0.0),
        Vector2::new((cols - 1) as f64, (rows - 1) as f64),
        Vector2::new(0.0, (rows - 1) as f64),
    ];
    let image = [quad[c0], quad[c1], quad[c2], quad[c3]];
    let mut h = board_homography(&ideal, &image)?;
    let grid: Vec<Vector2<f64>> = (0..rows)
        .flat_map(|j| (0..cols).map(move |i| Vector2::new(i as f64, j as f64)))
        .collect();
    let mut snapped: Vec<Option<Vector2<f64>>> = vec![None; grid.len()];
    for _ in 0..4 {
        // Snapping radius: 35 % of the local square size.
        for (k, g) in grid.iter().enumerate() {
            let p = apply(&h, g);
            let sq = (apply(&h, &(g + Vector2::new(1.0, 0.0))) - p)
                .norm()
                .min((apply(&h, &(g + Vector2::new(0.0, 1.0))) - p).norm());
            let radius = 0.35 * sq;
            snapped[k] = candidates
                .iter()
                .map(|c| (c, (c - p).norm()))
                .filter(|(_, d)| *d <= radius)
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(c, _)| *c);
        }
        let (src, dst): (Vec<Vector2<f64>>, Vec<Vector2<f64>>) = grid
            .iter()
            .zip(&snapped)
            .filter_map(|(g, s)| s.map(|s| (*g, s)))
            .unzip();
        if src.len() < 4 {
            break;
        }
        h = board_homography(&src, &dst)?;
    }
    let missing = snapped.iter().filter(|s| s.is_none()).count();
    if missing > 0 {
        return Err(CalibError::Input(format!(
            "board not fully found: {missing} of {need} inner corners missing"
        )));
    }
    let mut out: Vec<Vector2<f64>> = snapped.into_iter().flatten().collect();
    let mut uniq = out.clone();
    uniq.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    uniq.dedup();
    if uniq.len() != out.len() {
        return Err(CalibError::Input(
            "board not fully found: two grid corners snapped to one candidate".into(),
        ));
    }
    // Re-index when the pattern is given with cols < rows.
    if pattern.cols != cols {
        out = (0..pattern.rows)
            .flat_map(|j| (0..pattern.cols).map(move |i| (i, j)))
            .map(|(i, j)| out[i * cols + j])
            .collect();
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Calibration;
    use nalgebra::{Rotation3, Vector3};

    fn project_board(pattern: &Pattern, rot: (f64, f64, f64), dist: f64) -> Vec<Vector2<f64>> {
        let cal = Calibration::thesis();
        let r = Rotation3::from_euler_angles(
            rot.0.to_radians(),
            rot.1.to_radians(),
            rot.2.to_radians(),
        );
        let (w, h) = (
            (pattern.cols - 1) as f64 * pattern.square_m,
            (pattern.rows - 1) as f64 * pattern.square_m,
        );
        let t = Vector3::new(0.0, 0.0, dist) - r * Vector3::new(w / 2.0, h / 2.0, 0.0);
        pattern
            .board_points()
            .iter()
            .map(|b| {
                cal.project(r * Vector3::new(b.x, b.y, 0.0) + t)
                    .expect("visible")
            })
            .collect()
    }

    #[test]
    fn orders_a_distorted_tilted_board_with_clutter() {
        let pattern = Pattern {
            cols: 9,
            rows: 6,
            square_m: 0.025,
        };
        let truth = project_board(&pattern, (25.0, -20.0, 12.0), 0.35);
        let mut cands = truth.clone();
        // Shuffle deterministically and add clutter far from the grid nodes.
        cands.reverse();
        cands.swap(3, 40);
        cands.push(truth[0] + Vector2::new(7.5, 6.0));
        let ordered = order_grid(&cands, &pattern).expect("grid found");
        // Same grid up to the 180° symmetry of the board, never mirrored.
        let direct = ordered
            .iter()
            .zip(&truth)
            .all(|(a, b)| (a - b).norm() < 1e-12);
        let flipped = ordered
            .iter()
            .zip(truth.iter().rev())
            .all(|(a, b)| (a - b).norm() < 1e-12);
        assert!(direct || flipped, "grid ordering wrong");
    }

    #[test]
    fn missing_corners_reject_the_view() {
        let pattern = Pattern {
            cols: 9,
            rows: 6,
            square_m: 0.025,
        };
        let mut cands = project_board(&pattern, (10.0, 10.0, 0.0), 0.4);
        let lost = cands.remove(20);
        // Keep the count: a clutter point between grid nodes stands in for the lost corner.
        cands.push(lost + (cands[21] - lost) * 0.5 + (cands[29] - lost) * 0.5);
        let err = order_grid(&cands, &pattern).unwrap_err();
        assert!(err.to_string().contains("not fully found"), "{err}");
    }
}
