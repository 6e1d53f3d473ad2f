//! Ground truth for loop closure: whether two camera views see the same place, judged from the
//! true camera poses (the SLAM never sees them), and the verdict on the loops a run closed.
//!
//! Two views overlap when their optical centres are within a distance and their optical axes
//! (camera z, forward) within an angle. Poses are camera-to-world (`w_T_c`), optical frame
//! x right, y down, z forward.

use nalgebra::{Isometry3, Vector3};

/// A closed loop is *true* when its two views are within this distance, metres…
pub const TRUE_LOOP_DISTANCE_M: f64 = 1.0;
/// …and this angle between optical axes, degrees.
pub const TRUE_LOOP_ANGLE_DEG: f64 = 30.0;

/// Whether views `a` and `b` (camera-to-world) have centres within `max_distance_m` and optical
/// axes within `max_angle_deg`.
pub fn views_overlap(
    a: &Isometry3<f64>,
    b: &Isometry3<f64>,
    max_distance_m: f64,
    max_angle_deg: f64,
) -> bool {
    let za = a.rotation * Vector3::z();
    let zb = b.rotation * Vector3::z();
    (a.translation.vector - b.translation.vector).norm() <= max_distance_m
        && za.dot(&zb).clamp(-1.0, 1.0).acos().to_degrees() <= max_angle_deg
}

/// How many loops were closed and how many of them join views of the same place.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LoopVerdict {
    /// Loops closed.
    pub closed: usize,
    /// Of those, true by [`TRUE_LOOP_DISTANCE_M`] / [`TRUE_LOOP_ANGLE_DEG`].
    pub true_loops: usize,
}

/// Judges loops given as (earlier frame, later frame) against the per-frame camera poses; a
/// frame outside `cameras` makes its loop false.
pub fn judge_loops(
    loops: impl IntoIterator<Item = (usize, usize)>,
    cameras: &[Isometry3<f64>],
) -> LoopVerdict {
    let mut v = LoopVerdict::default();
    for (i, j) in loops {
        v.closed += 1;
        if let (Some(a), Some(b)) = (cameras.get(i), cameras.get(j)) {
            if views_overlap(a, b, TRUE_LOOP_DISTANCE_M, TRUE_LOOP_ANGLE_DEG) {
                v.true_loops += 1;
            }
        }
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    /// A camera at (x, y) on the floor plane looking along heading `yaw_deg`.
    fn cam(x: f64, y: f64, yaw_deg: f64) -> Isometry3<f64> {
        // Optical z along the body's x axis, rotated by the yaw about world z.
        let base = UnitQuaternion::from_basis_unchecked(&[
            Vector3::new(0.0, -1.0, 0.0),
            Vector3::new(0.0, 0.0, -1.0),
            Vector3::new(1.0, 0.0, 0.0),
        ]);
        let yaw = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw_deg.to_radians());
        Isometry3::from_parts(Translation3::new(x, y, 0.3), yaw * base)
    }

    #[test]
    fn overlap_is_judged_by_distance_and_axis_angle() {
        let a = cam(0.0, 0.0, 0.0);
        assert!(views_overlap(&a, &cam(0.99, 0.0, 29.9), 1.0, 30.0));
        assert!(!views_overlap(&a, &cam(1.01, 0.0, 0.0), 1.0, 30.0));
        assert!(!views_overlap(&a, &cam(0.0, 0.0, 30.1), 1.0, 30.0));
        assert!(!views_overlap(&a, &cam(0.0, 0.0, 180.0), 1.0, 30.0));
    }

    #[test]
    fn loops_are_counted_true_or_false() {
        let cams = vec![cam(0.0, 0.0, 0.0), cam(5.0, 0.0, 0.0), cam(0.2, 0.1, 10.0)];
        let v = judge_loops([(0, 2), (0, 1), (1, 7)], &cams);
        assert_eq!(
            v,
            LoopVerdict {
                closed: 3,
                true_loops: 1
            }
        );
    }
}
