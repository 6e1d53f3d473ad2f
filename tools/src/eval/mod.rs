//! `twin eval`: scores any estimator's trajectory against a twin export or run, with the metrics
//! of `twin run` ([`crate::metrics`]: ATE, RPE, corner RMSE of thesis Eq 5.3, drift).
//!
//! Estimate poses are associated with the truth by timestamp ([`crate::metrics::associate`],
//! nearest within `max_dt_s`, each truth pose used once), aligned once with the chosen
//! alignment (origin = evo's `--align_origin`; SE(2); SE(3) Umeyama = evo `-a`; Sim(3) Umeyama =
//! evo `-as`, for monocular SLAMs of arbitrary scale), and every metric is computed on the
//! aligned estimate:
//! * ATE: position error per associated pose, RMSE (and mean, median, max, rotation RMSE);
//! * RPE over `rpe_delta` associated poses, all pairs (evo `--all_pairs`);
//! * corners: the truth frames where the robot starts turning in place after driving
//!   ([`crate::runner::report::corner_frames`] on the truth twist); RMSE of the position error
//!   there. Only when the truth carries its twist (`run.mcap`, or a twin MCAP beside the truth);
//! * drift: the position error at the last associated pose over the truth path length.
//!
//! On `twin run --out`'s files with `--align origin` (estimate and truth share the start frame,
//! both start at the identity) every number is `twin run`'s; `se2` gives its
//! `ate_rmse_se2_aligned_m` as `ate_rmse_m`.

/// Reading the trajectories `twin eval` compares.
pub mod load;

use anyhow::{bail, Result};
use serde::Serialize;

use crate::metrics::{
    associate, ate, drift_per_metre, rpe, Alignment, AlignmentTransform, TimedPose,
};
use load::{Trajectory, Truth};

/// Options of one evaluation.
#[derive(Debug, Clone, Copy)]
pub struct EvalOptions {
    /// Alignment of the estimate onto the truth.
    pub alignment: Alignment,
    /// Association tolerance, seconds (evo's default 0.01).
    pub max_dt_s: f64,
    /// RPE delta, associated poses.
    pub rpe_delta: usize,
}

impl Default for EvalOptions {
    fn default() -> Self {
        EvalOptions {
            alignment: Alignment::Origin,
            max_dt_s: 0.01,
            rpe_delta: 10,
        }
    }
}

/// The numbers of `twin eval` (its `--json` object; gates use these names).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct EvalReport {
    /// Truth file.
    pub truth: String,
    /// Estimate file.
    pub estimate: String,
    /// Alignment.
    pub alignment: Alignment,
    /// Poses in the truth.
    pub poses_truth: usize,
    /// Poses in the estimate.
    pub poses_estimate: usize,
    /// Estimate poses associated with a truth pose.
    pub poses_matched: usize,
    /// Truth path length, metres.
    pub distance_m: f64,
    /// ATE RMSE after alignment, metres.
    pub ate_rmse_m: f64,
    /// ATE mean, metres.
    pub ate_mean_m: f64,
    /// ATE median, metres.
    pub ate_median_m: f64,
    /// ATE maximum, metres.
    pub ate_max_m: f64,
    /// Rotation ATE RMSE, degrees.
    pub ate_rot_rmse_deg: f64,
    /// RPE delta, associated poses.
    pub rpe_delta_frames: usize,
    /// RPE translational RMSE, metres (`None` with too few poses).
    pub rpe_trans_rmse_m: Option<f64>,
    /// RPE rotational RMSE, degrees.
    pub rpe_rot_rmse_deg: Option<f64>,
    /// Corner RMSE (thesis Eq 5.3), metres (`None` without the truth twist).
    pub corner_rmse_m: Option<f64>,
    /// Corners with an associated estimate.
    pub corners: usize,
    /// Final position error over the path length.
    pub drift_per_m: f64,
    /// Scale of the alignment (1 unless Sim(3)).
    pub scale: f64,
    /// The alignment transform applied to the estimate.
    pub transform: AlignmentTransform,
}

/// The truth and the aligned estimate, associated pose by pose (for the plot).
#[derive(Debug, Clone)]
pub struct Aligned {
    /// Truth poses of the associated pairs.
    pub truth: Vec<TimedPose>,
    /// Aligned estimate poses, with the truth's timestamps.
    pub estimate: Vec<TimedPose>,
}

fn rms(v: impl Iterator<Item = f64>) -> Option<f64> {
    let (mut s, mut n) = (0.0, 0usize);
    for e in v {
        s += e * e;
        n += 1;
    }
    (n > 0).then(|| (s / n as f64).sqrt())
}

/// Evaluates `est` against `truth`.
pub fn evaluate(truth: &Truth, est: &Trajectory, o: &EvalOptions) -> Result<(EvalReport, Aligned)> {
    let gt = &truth.traj.poses;
    let pairs = associate(&est.poses, gt, o.max_dt_s)?;
    if pairs.is_empty() {
        let span = |p: &[TimedPose]| match (p.first(), p.last()) {
            (Some(a), Some(b)) => format!("{} … {} s", a.t_s, b.t_s),
            _ => "no poses".into(),
        };
        bail!(
            "{}: no pose within {} s of a truth pose (estimate {}, line {}; truth {} spans {})",
            est.path.display(),
            o.max_dt_s,
            span(&est.poses),
            est.lines.first().copied().unwrap_or(0),
            truth.traj.path.display(),
            span(gt)
        );
    }
    // The estimate on the truth's clock, pair by pair.
    let e: Vec<TimedPose> = pairs
        .iter()
        .map(|&(i, j)| TimedPose {
            t_s: gt[j].t_s,
            ..est.poses[i]
        })
        .collect();
    let g: Vec<TimedPose> = pairs.iter().map(|&(_, j)| gt[j]).collect();
    let a = ate(&e, &g, 0.0, o.alignment)?;
    let aligned = e
        .iter()
        .map(|p| {
            Ok(TimedPose::from_isometry(
                p.t_s,
                &a.transform.apply_pose(&p.isometry()?),
            ))
        })
        .collect::<Result<Vec<_>>>()?;
    let r = rpe(&aligned, &g, 0.0, o.rpe_delta.max(1)).ok();
    let drift = drift_per_metre(&aligned, gt, 0.0)?;
    let distance_m: f64 = gt
        .windows(2)
        .map(|w| (w[1].position() - w[0].position()).norm())
        .sum();
    let (corner_rmse_m, corners) = match &truth.twist {
        Some(tw) => {
            let frames = crate::runner::report::corner_frames(tw);
            let errs: Vec<f64> = frames
                .iter()
                .filter_map(|&c| pairs.iter().position(|&(_, j)| j == c))
                .map(|k| (g[k].position() - aligned[k].position()).norm())
                .collect();
            (rms(errs.iter().copied()), errs.len())
        }
        None => (None, 0),
    };
    let report = EvalReport {
        truth: truth.traj.path.display().to_string(),
        estimate: est.path.display().to_string(),
        alignment: o.alignment,
        poses_truth: gt.len(),
        poses_estimate: est.poses.len(),
        poses_matched: pairs.len(),
        distance_m,
        ate_rmse_m: a.translation_m.rmse,
        ate_mean_m: a.translation_m.mean,
        ate_median_m: a.translation_m.median,
        ate_max_m: a.translation_m.max,
        ate_rot_rmse_deg: a.rotation_rad.rmse.to_degrees(),
        rpe_delta_frames: o.rpe_delta.max(1),
        rpe_trans_rmse_m: r.as_ref().map(|r| r.translation_m.rmse),
        rpe_rot_rmse_deg: r.as_ref().map(|r| r.rotation_rad.rmse.to_degrees()),
        corner_rmse_m,
        corners,
        drift_per_m: drift.drift_ratio,
        scale: a.transform.scale,
        transform: a.transform,
    };
    Ok((
        report,
        Aligned {
            truth: g,
            estimate: aligned,
        },
    ))
}

/// The readable table.
pub fn table(r: &EvalReport) -> String {
    let cm = |m: f64| format!("{:8.2} cm", m * 100.0);
    let opt_cm = |m: Option<f64>| m.map_or("       n/a".to_string(), cm);
    let mut s = format!(
        "truth {} ({} poses)\nestimate {} ({} poses, {} matched)  alignment {:?}\n",
        r.truth, r.poses_truth, r.estimate, r.poses_estimate, r.poses_matched, r.alignment
    );
    s += &format!("  ATE RMSE              {}\n", cm(r.ate_rmse_m));
    s += &format!(
        "  ATE mean / median / max  {:.2} / {:.2} / {:.2} cm, rotation {:.3}°\n",
        r.ate_mean_m * 100.0,
        r.ate_median_m * 100.0,
        r.ate_max_m * 100.0,
        r.ate_rot_rmse_deg
    );
    s += &format!(
        "  RPE over {} frames     {}  {}\n",
        r.rpe_delta_frames,
        opt_cm(r.rpe_trans_rmse_m),
        r.rpe_rot_rmse_deg
            .map_or("n/a".into(), |d| format!("{d:6.3}°"))
    );
    s += &format!(
        "  corner RMSE (Eq 5.3)  {}  ({} corners{})\n",
        opt_cm(r.corner_rmse_m),
        r.corners,
        if r.corner_rmse_m.is_none() {
            "; the truth has no twist"
        } else {
            ""
        }
    );
    s += &format!("  drift                 {:8.3} %\n", r.drift_per_m * 100.0);
    s += &format!("  path                  {:8.2} m\n", r.distance_m);
    if r.alignment == Alignment::Sim3 {
        s += &format!("  scale                 {:8.5}\n", r.scale);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Isometry3, Translation3, UnitQuaternion};
    use std::path::PathBuf;

    fn traj(name: &str, poses: Vec<TimedPose>) -> Trajectory {
        let lines = (1..=poses.len()).collect();
        Trajectory {
            path: PathBuf::from(name),
            poses,
            lines,
        }
    }

    fn square(n: usize) -> Vec<TimedPose> {
        (0..n)
            .map(|i| {
                let s = i as f64 * 0.05;
                TimedPose::from_se2(s, s.cos() * 1.5 + 0.2 * s, (1.3 * s).sin(), 0.4 * s)
            })
            .collect()
    }

    #[test]
    fn sim3_recovers_a_monocular_scale_and_origin_is_evo_align_origin() {
        let gt = square(200);
        // The "monocular" estimate: the truth in another frame at scale 0.37.
        let a = Isometry3::from_parts(
            Translation3::new(1.0, -2.0, 0.3),
            UnitQuaternion::from_euler_angles(0.2, -0.1, 0.9),
        );
        let est: Vec<_> = gt
            .iter()
            .map(|p| {
                let m = a * p.isometry().unwrap();
                let q = Isometry3::from_parts(
                    Translation3::from(m.translation.vector * 0.37),
                    m.rotation,
                );
                TimedPose::from_isometry(p.t_s + 0.002, &q)
            })
            .collect();
        let truth = Truth {
            traj: traj("gt", gt.clone()),
            twist: None,
        };
        let o = EvalOptions {
            alignment: Alignment::Sim3,
            ..Default::default()
        };
        let (r, _) = evaluate(&truth, &traj("est", est.clone()), &o).unwrap();
        assert_eq!(r.poses_matched, 200);
        assert!((r.scale - 1.0 / 0.37).abs() < 1e-9, "{}", r.scale);
        assert!(r.ate_rmse_m < 1e-9 && r.drift_per_m < 1e-9);
        assert!(r.rpe_trans_rmse_m.unwrap() < 1e-9);
        assert_eq!((r.corner_rmse_m, r.corners), (None, 0));
        // SE(3) cannot undo the scale; origin alignment matches the first poses exactly.
        let rigid = EvalOptions {
            alignment: Alignment::Se3,
            ..Default::default()
        };
        assert!(
            evaluate(&truth, &traj("est", est.clone()), &rigid)
                .unwrap()
                .0
                .ate_rmse_m
                > 0.1
        );
        let same = traj("same", gt.clone());
        let (o0, al) = evaluate(&truth, &same, &EvalOptions::default()).unwrap();
        assert_eq!(o0.ate_rmse_m, 0.0);
        assert_eq!(al.estimate[0], gt[0]);
    }

    #[test]
    fn no_shared_timestamps_names_the_estimate() {
        let truth = Truth {
            traj: traj("truth.txt", square(20)),
            twist: None,
        };
        let late: Vec<_> = square(20)
            .into_iter()
            .map(|p| TimedPose {
                t_s: p.t_s + 100.0,
                ..p
            })
            .collect();
        let e = evaluate(&truth, &traj("late.txt", late), &EvalOptions::default())
            .expect_err("must fail");
        let msg = format!("{e:#}");
        assert!(msg.starts_with("late.txt: no pose within 0.01 s"), "{msg}");
        assert!(
            msg.contains("100 … 100.95") && msg.contains("truth.txt spans 0 … 0.95"),
            "{msg}"
        );
    }

    #[test]
    fn corners_come_from_the_truth_twist() {
        // Drive along x, then turn in place at frame 10: one corner there.
        let gt: Vec<_> = (0..20)
            .map(|i| TimedPose::from_se2(i as f64 * 0.1, (i.min(10) as f64) * 0.01, 0.0, 0.0))
            .collect();
        let twist: Vec<_> = (0..20)
            .map(|i| if i < 10 { (0.1, 0.0) } else { (0.0, 0.5) })
            .collect();
        let est: Vec<_> = gt
            .iter()
            .map(|p| TimedPose {
                y: p.y + 0.03,
                ..*p
            })
            .collect();
        let truth = Truth {
            traj: traj("gt", gt),
            twist: Some(twist),
        };
        let (r, _) = evaluate(
            &truth,
            &traj("e", est),
            &EvalOptions {
                alignment: Alignment::None,
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(r.corners, 1);
        assert!((r.corner_rmse_m.unwrap() - 0.03).abs() < 1e-12);
        assert!((r.drift_per_m - 0.03 / 0.1).abs() < 1e-9);
    }
}
