//! The 3D–3D scale vote (thesis §5.6 with the stereo depth of §4.3.1): with a feature
//! triangulated in both keyframes (raw left camera frames), `P_2 − R P_1 = s t̂`, so each pair
//! votes `s_i = t̂ · (P_2 − R P_1)`; a vote whose residual perpendicular to t̂ exceeds
//! `max_residual_m + max_residual_rel · max(Z_1, Z_2)` is an outlier (a wrong stereo match).
//! The scale is the median vote, accepted with at least `min_points` votes when positive.

use nalgebra::{Matrix3, Vector3};

use super::StereoScaleConfig;

/// The median scale vote of the stereo point pairs `(P_1, P_2)` for the motion
/// `X_2 = R X_1 + s t̂` (`t_unit` is normalized here; `None` when it is not of length ≈ 1), or
/// `None` with fewer than `cfg.min_points` consistent votes or a non-positive median.
pub(super) fn median_scale(
    pairs: impl Iterator<Item = (Vector3<f64>, Vector3<f64>)>,
    r: &Matrix3<f64>,
    t_unit: &Vector3<f64>,
    cfg: &StereoScaleConfig,
) -> Option<f64> {
    let tn = t_unit.norm();
    if !(tn > 0.5 && tn.is_finite()) {
        return None;
    }
    let t = t_unit / tn;
    let mut votes: Vec<f64> = pairs
        .filter_map(|(p1, p2)| {
            let delta = p2 - r * p1;
            let s = t.dot(&delta);
            let perp = (delta - t * s).norm();
            let bound = cfg.max_residual_m + cfg.max_residual_rel * p2.z.max(p1.z);
            (perp <= bound && s.is_finite()).then_some(s)
        })
        .collect();
    if votes.len() < cfg.min_points.max(1) {
        return None;
    }
    votes.sort_by(|a, b| a.total_cmp(b));
    let m = votes.len();
    let med = if m % 2 == 1 {
        votes[m / 2]
    } else {
        0.5 * (votes[m / 2 - 1] + votes[m / 2])
    };
    (med > 0.0).then_some(med)
}
