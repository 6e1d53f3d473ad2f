//! Association of estimated poses with ground-truth poses by timestamp.
//!
//! Each estimate is paired with the ground-truth pose nearest in time if `|Δt| ≤ max_dt_s`
//! (`max_dt_s = 0` demands exact equality). Pairs are chosen greedily by increasing `|Δt|` so that
//! every ground-truth pose is used at most once (as TUM's `associate.py`). The result is sorted by
//! estimate index.

use super::{MetricsError, TimedPose};

/// Pairs `(estimate index, ground-truth index)`. Ground truth must be sorted by time.
pub fn associate(
    est: &[TimedPose],
    gt: &[TimedPose],
    max_dt_s: f64,
) -> Result<Vec<(usize, usize)>, MetricsError> {
    if !(max_dt_s.is_finite() && max_dt_s >= 0.0) {
        return Err(MetricsError::InvalidParameter(format!(
            "max_dt_s must be ≥ 0, got {max_dt_s}"
        )));
    }
    if let Some(p) = est.iter().chain(gt).find(|p| !p.t_s.is_finite()) {
        return Err(MetricsError::InvalidPose { t_s: p.t_s });
    }
    if gt.windows(2).any(|w| w[1].t_s < w[0].t_s) {
        return Err(MetricsError::InvalidParameter(
            "ground truth not sorted by time".into(),
        ));
    }
    let mut cand: Vec<(f64, usize, usize)> = Vec::new();
    for (i, e) in est.iter().enumerate() {
        let k = gt.partition_point(|g| g.t_s < e.t_s);
        for j in [k.wrapping_sub(1), k] {
            if let Some(g) = gt.get(j) {
                let dt = (g.t_s - e.t_s).abs();
                if dt <= max_dt_s {
                    cand.push((dt, i, j));
                }
            }
        }
    }
    cand.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut used_e = vec![false; est.len()];
    let mut used_g = vec![false; gt.len()];
    let mut out = Vec::new();
    for (_, i, j) in cand {
        if !used_e[i] && !used_g[j] {
            used_e[i] = true;
            used_g[j] = true;
            out.push((i, j));
        }
    }
    out.sort_unstable();
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(t: f64) -> TimedPose {
        TimedPose::from_se2(t, 0.0, 0.0, 0.0)
    }

    #[test]
    fn nearest_within_tolerance_and_unique() {
        let gt: Vec<_> = [0.0, 0.1, 0.2, 0.3].iter().map(|&t| at(t)).collect();
        let est: Vec<_> = [0.01, 0.12, 0.13, 0.5].iter().map(|&t| at(t)).collect();
        let a = associate(&est, &gt, 0.025).unwrap();
        // 0.12 → 0.1 (dt 0.02); 0.13 → 0.1 is taken, 0.2 is too far; 0.5 unmatched.
        assert_eq!(a, vec![(0, 0), (1, 1)]);
        let exact = associate(&[at(0.1), at(0.15)], &gt, 0.0).unwrap();
        assert_eq!(exact, vec![(0, 1)]);
        assert!(associate(&est, &[at(1.0), at(0.0)], 0.1).is_err());
        assert!(associate(&est, &gt, -1.0).is_err());
    }

    #[test]
    fn equal_timestamps_on_either_side() {
        // Ground truth with two poses at one time is sorted (non-decreasing), not an error.
        let gt = [at(0.0), at(0.1), at(0.1), at(0.2)];
        assert_eq!(
            associate(&[at(0.1), at(0.2)], &gt, 0.0).unwrap(),
            vec![(0, 1), (1, 3)]
        );
        // Two estimates at t = 0.1 and truth at 0 and 0.1: the first takes the exact match
        // (Δt 0), the second the pose before it (Δt 0.1 ≤ 0.15): both neighbours are candidates.
        let gt = [at(0.0), at(0.1)];
        assert_eq!(
            associate(&[at(0.1), at(0.1)], &gt, 0.15).unwrap(),
            vec![(0, 1), (1, 0)]
        );
    }
}
