//! Returns to the start: the position error each time the true path comes back to where it
//! began, the figure of UMBmark (Borenstein & Feng 1996) and of the thesis's square (§5.1, the
//! error where the robot "returns to its starting position").
//!
//! The true path leaves the start once it is farther than `leave_m` from the start position, and
//! returns when it next comes within `return_m`. The return's frame is the first frame of that
//! excursion's closest approach (within 1 mm of its smallest distance), so a robot that stops at
//! the start and turns in place is measured when it arrives. The error at a return is
//! ‖p̂ − p‖ of the estimate against the truth at that frame, both in the start frame (the
//! thesis's alignment, no fit). Positions are (x, y) in metres, world x forward, y left.

use nalgebra::Vector3;

/// How far from the start the path must go to have left it, metres: half the side of the
/// thesis's 1 m square.
pub const LEAVE_M: f64 = 0.5;
/// How near it must come back to have returned, metres. The true path of a scripted square
/// does not close exactly (its controller steers on noisy encoders): on `umbmark` seed 1 the
/// true lap ends lie up to 9.7 cm from the start.
pub const RETURN_M: f64 = 0.2;

/// The frames at which the true path returns to its start (`truth[0]`), in order.
pub fn return_frames(truth: &[Vector3<f64>], leave_m: f64, return_m: f64) -> Vec<usize> {
    let Some(start) = truth.first() else {
        return Vec::new();
    };
    let dist = |p: &Vector3<f64>| (p.xy() - start.xy()).norm();
    let mut out = Vec::new();
    let mut away = false;
    let mut k = 0;
    while k < truth.len() {
        let d = dist(&truth[k]);
        if !away {
            away = d > leave_m;
            k += 1;
            continue;
        }
        if d > return_m {
            k += 1;
            continue;
        }
        // Inside the return radius: the approach lasts until the path leaves it again.
        let end = truth[k..]
            .iter()
            .position(|p| dist(p) > return_m)
            .map_or(truth.len(), |e| k + e);
        let d_min = truth[k..end].iter().map(dist).fold(f64::INFINITY, f64::min);
        let first = (k..end)
            .find(|&f| dist(&truth[f]) <= d_min + 1e-3)
            .unwrap_or(k);
        out.push(first);
        away = false;
        k = end;
    }
    out
}

/// The position error of `estimate` against `truth` at each of `frames` (frames outside either
/// slice are skipped).
pub fn errors_at(frames: &[usize], estimate: &[Vector3<f64>], truth: &[Vector3<f64>]) -> Vec<f64> {
    frames
        .iter()
        .filter_map(|&f| Some((estimate.get(f)?.xy() - truth.get(f)?.xy()).norm()))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `laps` laps of the unit square from the origin, `n` samples per side, with a turn in
    /// place of `hold` samples at each corner.
    fn square(laps: usize, n: usize, hold: usize) -> Vec<Vector3<f64>> {
        let corners = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)];
        let mut p = Vec::new();
        for _ in 0..laps {
            for c in 0..4 {
                let (a, b) = (corners[c], corners[(c + 1) % 4]);
                for s in 0..n {
                    let t = s as f64 / n as f64;
                    p.push(Vector3::new(
                        a.0 + t * (b.0 - a.0),
                        a.1 + t * (b.1 - a.1),
                        0.0,
                    ));
                }
                for _ in 0..hold {
                    p.push(Vector3::new(b.0, b.1, 0.0));
                }
            }
        }
        p
    }

    #[test]
    fn each_lap_returns_once_at_its_arrival() {
        // 3 laps, 100 samples per side and 20 held at each corner: each lap's arrival at the
        // origin is sample 4·120 − 20 of that lap (the first of the held samples).
        let t = square(3, 100, 20);
        let f = return_frames(&t, LEAVE_M, RETURN_M);
        assert_eq!(f, vec![460, 940, 1420]);
        assert!(f.iter().all(|&k| t[k].xy().norm() < 1e-12));
        // A path that never leaves has no return; one that leaves and stays away none either.
        assert!(return_frames(&vec![Vector3::zeros(); 50], LEAVE_M, RETURN_M).is_empty());
        assert!(return_frames(&t[..300], LEAVE_M, RETURN_M).is_empty());
        assert!(return_frames(&[], LEAVE_M, RETURN_M).is_empty());
    }

    #[test]
    fn returns_are_measured_from_wherever_the_path_starts() {
        // The same square, 101 samples per side (so no sample lies exactly on the 0.2 m return
        // radius), moved to start at (2, −1): each side is 121 samples, each lap 484.
        let t: Vec<Vector3<f64>> = square(3, 101, 20)
            .into_iter()
            .map(|p| p + Vector3::new(2.0, -1.0, 0.0))
            .collect();
        assert_eq!(return_frames(&t, LEAVE_M, RETURN_M), vec![464, 948, 1432]);
    }

    #[test]
    fn leaving_and_returning_are_strict_at_their_radii() {
        let along_x = |xs: &[f64]| -> Vec<Vector3<f64>> {
            xs.iter().map(|&x| Vector3::new(x, 0.0, 0.0)).collect()
        };
        // Out to exactly the leave radius and back: the path never left.
        let t = along_x(&[0.0, 0.25, LEAVE_M, 0.25, 0.0]);
        assert!(return_frames(&t, LEAVE_M, RETURN_M).is_empty());
        // Out, back to exactly the return radius, out again: that sample is a return.
        let t = along_x(&[0.0, 1.0, RETURN_M, 1.0]);
        assert_eq!(return_frames(&t, LEAVE_M, RETURN_M), vec![2]);
        // A sample exactly on the return radius inside an approach does not end it: the
        // closest sample after it is the return.
        let t = along_x(&[0.0, 1.0, 0.15, RETURN_M, 0.1, 1.0]);
        assert_eq!(return_frames(&t, LEAVE_M, RETURN_M), vec![4]);
    }

    #[test]
    fn a_pass_near_the_start_is_one_return_at_its_closest_point() {
        // A straight pass at y = 5 cm by the start, from x = −1 to 1 after a start at 0: the
        // path leaves (x < −0.3), then passes within 10 cm once, closest at x = 0 (sample 101).
        // The first sample within 1 mm of that is x = −1 cm (5.099 cm away), sample 100.
        let mut t = vec![Vector3::zeros()];
        t.extend((0..=200).map(|k| Vector3::new(-1.0 + 0.01 * k as f64, 0.05, 0.0)));
        let f = return_frames(&t, LEAVE_M, RETURN_M);
        assert_eq!(f, vec![100]);
        assert!((t[f[0]].x + 0.01).abs() < 1e-9);
    }

    #[test]
    fn errors_are_position_differences_at_the_returns() {
        // Started off the origin, so that the truth at the returns is not zero.
        let t: Vec<Vector3<f64>> = square(2, 50, 5)
            .into_iter()
            .map(|p| p + Vector3::new(0.7, 0.4, 0.0))
            .collect();
        let f = return_frames(&t, LEAVE_M, RETURN_M);
        assert_eq!(f.len(), 2);
        let mut e = t.clone();
        e[f[0]] += Vector3::new(0.03, -0.04, 0.5);
        e[f[1]] += Vector3::new(0.0, 0.01, 0.0);
        let errs = errors_at(&f, &e, &t);
        assert_eq!(errs.len(), 2);
        assert!((errs[0] - 0.05).abs() < 1e-12 && (errs[1] - 0.01).abs() < 1e-12);
        assert!(errors_at(&[10_000], &e, &t).is_empty());
    }
}
