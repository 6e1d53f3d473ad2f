//! The numbers of a run: ATE (final, odometry, VO), RPE, corner RMSE (thesis Eq 5.3), lost frames,
//! timing; the readable table, the JSON object, and the scenario's accuracy gates.
//!
//! Frames: every estimator's map frame is the robot's start pose, so ground truth is expressed in
//! the start frame (T_0⁻¹ T_i) and compared without any further alignment ("start-pose" alignment,
//! the thesis's way of measuring). The SE(2)-aligned ATE (best rigid fit) is reported beside it.

use std::collections::BTreeMap;

use nalgebra::Vector3;
use serde::Serialize;

use super::RunRecord;
use slam::se2::between;

/// The metrics of one run (the `twin run --json` object).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct RunReport {
    /// Scenario name.
    pub scenario: String,
    /// Seed.
    pub seed: u64,
    /// Frames simulated.
    pub frames: usize,
    /// Keyframes processed by the estimator.
    pub keyframes: usize,
    /// Path length of the ground truth, metres.
    pub distance_m: f64,
    /// ATE RMSE of the final estimate, metres.
    pub ate_rmse_m: f64,
    /// ATE RMSE of dead reckoning, metres.
    pub ate_rmse_odometry_m: f64,
    /// ATE RMSE of the thesis-style VO, metres.
    pub ate_rmse_vo_m: f64,
    /// ATE RMSE of the final estimate after the best SE(2) alignment, metres.
    pub ate_rmse_se2_aligned_m: f64,
    /// RPE translational RMSE over `rpe_delta_frames`, metres.
    pub rpe_trans_rmse_m: f64,
    /// RPE rotational RMSE, degrees.
    pub rpe_rot_rmse_deg: f64,
    /// Frame delta of the RPE.
    pub rpe_delta_frames: usize,
    /// RMSE at the path corners (thesis Eq 5.3) of the final estimate, metres.
    pub corner_rmse_m: f64,
    /// Same for dead reckoning.
    pub corner_rmse_odometry_m: f64,
    /// Number of corners found.
    pub corners: usize,
    /// Final position error divided by path length.
    pub drift_per_m: f64,
    /// Keyframes where tracking was lost.
    pub frames_lost: usize,
    /// The frames at which the true path returns to its start (UMBmark's lap ends;
    /// [`crate::metrics::laps`]). Absent when it never does.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub lap_end_frames: Vec<usize>,
    /// The final estimate's position error at each of those frames, metres.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub lap_end_errors_m: Vec<f64>,
    /// Dead reckoning's position error there, metres.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub lap_end_errors_odometry_m: Vec<f64>,
    /// Whether loop closure was enabled.
    pub loop_closure: bool,
    /// Loops closed.
    pub loops_closed: usize,
    /// Of those, true by their metric error: the measured relative pose within 5 cm and 2° of
    /// the true one ([`crate::metrics::revisit`]).
    pub loops_true: usize,
    /// Loops whose measured relative pose is off by more than 5 cm or 2° (`loops_closed −
    /// loops_true`; gate it with `Max(0)`).
    pub loops_false: usize,
    /// Loops joining overlapping views (centres within 1 m, optical axes within 30°), however
    /// well measured.
    pub loops_revisit: usize,
    /// Largest translation error of a closed loop's relative pose, metres (0 without loops).
    pub loop_translation_error_max_m: f64,
    /// Median of those translation errors, metres (0 without loops).
    pub loop_translation_error_median_m: f64,
    /// Largest rotation error of a closed loop's relative pose, degrees (0 without loops).
    pub loop_rotation_error_max_deg: f64,
    /// Median of those rotation errors, degrees (0 without loops).
    pub loop_rotation_error_median_deg: f64,
    /// Every closed loop's frames and errors, in the order closed.
    pub loop_errors: Vec<crate::metrics::LoopError>,
    /// Loop candidates refused by two-view RANSAC.
    pub loops_refused_epipolar: usize,
    /// Refused by PnP or the window refinement.
    pub loops_refused_pnp: usize,
    /// Refused as too far or too much turned to be a revisit.
    pub loops_refused_not_revisit: usize,
    /// Refused as inconsistent with the odometry graph.
    pub loops_refused_inconsistent: usize,
    /// Refused as less certain than the loop closer's precision bound (`max_sigma_m`,
    /// `max_sigma_deg`).
    pub loops_refused_uncertain: usize,
    /// Taken out again because the graph solved with them disagreed (`residual_chi2`).
    pub loops_refused_residual: usize,
    /// Simulation (physics + render) wall time per frame, ms.
    pub sim_ms_per_frame: f64,
    /// Estimator wall time per frame, ms.
    pub slam_ms_per_frame: f64,
    /// Estimator wall time per keyframe, ms.
    pub slam_ms_per_keyframe: f64,
    /// The map's landmarks against the true surfaces (present when the estimator keeps a map:
    /// loop closure on).
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub map: Option<crate::metrics::map::MapStats>,
    /// How estimate and truth were aligned.
    pub alignment: String,
    /// Why a metric is `null` in the JSON (not a finite number): metric name → reason. Absent
    /// when every metric is a number.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub null_reasons: BTreeMap<String, String>,
    /// Navigation goals and their summary (`nav_…` fields), only for runs with `Navigate` steps.
    #[serde(flatten)]
    pub navigation: Option<super::nav_report::NavReport>,
    /// Tracking loss and relocalization (`reloc_…` fields), only for runs with `Kidnap` or
    /// `Blackout` steps.
    #[serde(flatten)]
    pub relocalization: Option<super::reloc_report::RelocReport>,
}

/// Ground truth expressed in the frame of its first pose.
pub fn truth_in_start_frame(truth: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
    match truth.first() {
        Some(t0) => truth.iter().map(|t| between(t0, t)).collect(),
        None => Vec::new(),
    }
}

fn rmse(errs: impl Iterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for e in errs {
        s += e * e;
        n += 1;
    }
    if n == 0 {
        0.0
    } else {
        (s / n as f64).sqrt()
    }
}

/// Position RMSE between two equally long trajectories.
pub fn ate_rmse(est: &[Vector3<f64>], truth: &[Vector3<f64>]) -> f64 {
    rmse(
        est.iter()
            .zip(truth)
            .map(|(e, t)| ((e.x - t.x).powi(2) + (e.y - t.y).powi(2)).sqrt()),
    )
}

/// ATE RMSE after the best rigid SE(2) alignment (Umeyama in the plane, `crate::metrics`).
pub fn ate_se2_aligned(t_s: &[f64], est: &[Vector3<f64>], truth: &[Vector3<f64>]) -> f64 {
    ate_se2_aligned_checked(t_s, est, truth).unwrap_or(f64::NAN)
}

/// [`ate_se2_aligned`], or why the alignment is undefined.
pub fn ate_se2_aligned_checked(
    t_s: &[f64],
    est: &[Vector3<f64>],
    truth: &[Vector3<f64>],
) -> Result<f64, crate::metrics::MetricsError> {
    use crate::metrics::{ate, Alignment, TimedPose};
    let to = |v: &[Vector3<f64>]| -> Vec<TimedPose> {
        t_s.iter()
            .zip(v)
            .map(|(t, p)| TimedPose::from_se2(*t, p.x, p.y, p.z))
            .collect()
    };
    ate(&to(est), &to(truth), 0.0, Alignment::Se2).map(|r| r.translation_m.rmse)
}

/// Fills [`RunReport::null_reasons`]: the SE(2) alignment's own error, and a generic reason for
/// any other metric that is not a finite number.
fn null_reasons(
    r: &RunReport,
    se2: &Result<f64, crate::metrics::MetricsError>,
) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    if let Err(e) = se2 {
        out.insert(
            "ate_rmse_se2_aligned_m".to_string(),
            format!(
                "the best rigid SE(2) fit is undefined over these {} frames: {e} (a trajectory that \
                 does not move, or a single frame, fixes no rotation)",
                r.frames
            ),
        );
    }
    if let Ok(serde_json::Value::Object(m)) = serde_json::to_value(r) {
        for (k, v) in m {
            if v.is_null() && !out.contains_key(&k) {
                out.insert(
                    k,
                    "not a finite number: the estimate or the ground truth holds non-finite poses"
                        .to_string(),
                );
            }
        }
    }
    out
}

/// Frames where the robot starts turning in place after driving: the corners of a square path.
pub fn corner_frames(v_omega: &[(f64, f64)]) -> Vec<usize> {
    let mut corners = Vec::new();
    let mut driving = false;
    for (i, &(v, w)) in v_omega.iter().enumerate() {
        if v.abs() > 0.02 && w.abs() < 0.2 {
            driving = true;
        } else if driving && v.abs() < 0.01 && w.abs() > 0.05 {
            corners.push(i);
            driving = false;
        }
    }
    corners
}

/// Computes the report of a run.
pub fn report(rec: &RunRecord, rpe_delta: usize) -> RunReport {
    let truth = truth_in_start_frame(&rec.truth);
    let n = truth.len();
    let distance: f64 = truth
        .windows(2)
        .map(|w| ((w[1].x - w[0].x).powi(2) + (w[1].y - w[0].y).powi(2)).sqrt())
        .sum();
    let corners = corner_frames(&rec.truth_v_omega);
    let at =
        |traj: &[Vector3<f64>], idx: &[usize]| -> f64 {
            rmse(idx.iter().filter(|&&i| i < traj.len() && i < n).map(|&i| {
                ((traj[i].x - truth[i].x).powi(2) + (traj[i].y - truth[i].y).powi(2)).sqrt()
            }))
        };
    let d = rpe_delta.max(1);
    let mut rpe_t = Vec::new();
    let mut rpe_r = Vec::new();
    for i in 0..n.saturating_sub(d) {
        let de = between(&rec.estimate[i], &rec.estimate[i + d]);
        let dt = between(&truth[i], &truth[i + d]);
        let err = between(&dt, &de);
        rpe_t.push((err.x * err.x + err.y * err.y).sqrt());
        rpe_r.push(err.z.to_degrees());
    }
    let final_err = match (rec.estimate.last(), truth.last()) {
        (Some(e), Some(t)) => ((e.x - t.x).powi(2) + (e.y - t.y).powi(2)).sqrt(),
        _ => 0.0,
    };
    let keyframes = rec.keyframe.iter().filter(|&&k| k).count();
    let lost = rec
        .tracking
        .iter()
        .zip(&rec.keyframe)
        .filter(|(t, k)| **k && !**t)
        .count();
    let frames = n.max(1) as f64;
    let se2 = ate_se2_aligned_checked(&rec.t_s, &rec.estimate, &truth);
    let verdict = crate::metrics::judge_loops(
        rec.loops.iter().map(|l| crate::metrics::MeasuredLoop {
            match_frame: l.match_frame as usize,
            query_frame: l.query_frame as usize,
            motion: l.motion,
            covariance: Some(l.covariance),
        }),
        &rec.truth,
        &rec.truth_camera,
    );
    let max_median = |f: fn(&crate::metrics::LoopError) -> f64| -> (f64, f64) {
        let mut v: Vec<f64> = verdict.errors.iter().map(f).collect();
        v.sort_by(f64::total_cmp);
        match v.len() {
            0 => (0.0, 0.0),
            n if n % 2 == 1 => (v[n - 1], v[n / 2]),
            n => (v[n - 1], 0.5 * (v[n / 2 - 1] + v[n / 2])),
        }
    };
    let (trans_max, trans_median) = max_median(|e| e.translation_m);
    let (rot_max, rot_median) = max_median(|e| e.rotation_deg);
    let lap_ends = crate::metrics::laps::return_frames(
        &truth,
        crate::metrics::laps::LEAVE_M,
        crate::metrics::laps::RETURN_M,
    );
    let mut rep = RunReport {
        lap_end_errors_m: crate::metrics::laps::errors_at(&lap_ends, &rec.estimate, &truth),
        lap_end_errors_odometry_m: crate::metrics::laps::errors_at(
            &lap_ends,
            &rec.odometry,
            &truth,
        ),
        lap_end_frames: lap_ends,
        scenario: rec.scenario.clone(),
        seed: rec.seed,
        frames: n,
        keyframes,
        distance_m: distance,
        ate_rmse_m: ate_rmse(&rec.estimate, &truth),
        ate_rmse_odometry_m: ate_rmse(&rec.odometry, &truth),
        ate_rmse_vo_m: ate_rmse(&rec.vo, &truth),
        ate_rmse_se2_aligned_m: se2.as_ref().copied().unwrap_or(f64::NAN),
        rpe_trans_rmse_m: rmse(rpe_t.into_iter()),
        rpe_rot_rmse_deg: rmse(rpe_r.into_iter()),
        rpe_delta_frames: d,
        corner_rmse_m: at(&rec.estimate, &corners),
        corner_rmse_odometry_m: at(&rec.odometry, &corners),
        corners: corners.len(),
        drift_per_m: if distance > 0.0 {
            final_err / distance
        } else {
            0.0
        },
        frames_lost: lost,
        loop_closure: rec.loop_closure,
        loops_closed: verdict.closed,
        loops_true: verdict.true_loops,
        loops_false: verdict.closed - verdict.true_loops,
        loops_revisit: verdict.revisits,
        loop_translation_error_max_m: trans_max,
        loop_translation_error_median_m: trans_median,
        loop_rotation_error_max_deg: rot_max,
        loop_rotation_error_median_deg: rot_median,
        loop_errors: verdict.errors.clone(),
        loops_refused_epipolar: rec.loop_rejections.epipolar,
        loops_refused_pnp: rec.loop_rejections.pnp,
        loops_refused_not_revisit: rec.loop_rejections.not_revisit,
        loops_refused_inconsistent: rec.loop_rejections.inconsistent,
        loops_refused_uncertain: rec.loop_rejections.uncertain,
        loops_refused_residual: rec.loop_rejections.residual,
        sim_ms_per_frame: rec.sim_seconds * 1e3 / frames,
        slam_ms_per_frame: rec.slam_seconds * 1e3 / frames,
        slam_ms_per_keyframe: rec.slam_seconds * 1e3 / keyframes.max(1) as f64,
        map: map_stats(rec),
        alignment:
            "start pose (estimate map frame = true start pose); se2_aligned = best rigid SE(2) fit"
                .into(),
        null_reasons: BTreeMap::new(),
        navigation: super::nav_report::nav_report(rec),
        relocalization: super::reloc_report::reloc_report(rec),
    };
    rep.null_reasons = null_reasons(&rep, &se2);
    rep
}

/// The 95 % quantile of χ²(3), the bound of a consistent loop's NEES.
const CHI2_3_95: f64 = 7.81;

/// Tolerance of the map's "within" fraction, metres (#10: 2 cm).
pub const MAP_TOLERANCE_M: f64 = 0.02;

/// The map's landmarks placed in the world with the true start pose (the map frame is the
/// start pose, as for the trajectories) and measured against the true surfaces.
pub fn map_world_distances(rec: &RunRecord) -> Vec<f64> {
    let Some(t0) = rec.truth.first() else {
        return Vec::new();
    };
    let (s, c) = t0.z.sin_cos();
    rec.map
        .iter()
        .map(|m| {
            let p = Vector3::new(
                t0.x + c * m.p_m.x - s * m.p_m.y,
                t0.y + s * m.p_m.x + c * m.p_m.y,
                m.p_m.z,
            );
            rec.surfaces.distance_m(&p)
        })
        .collect()
}

fn map_stats(rec: &RunRecord) -> Option<crate::metrics::map::MapStats> {
    let sigma: Vec<f64> = rec.map.iter().map(|m| m.sigma_depth_m).collect();
    crate::metrics::map::map_stats(&map_world_distances(rec), &sigma, MAP_TOLERANCE_M)
}

/// The value of a named metric, for gates and sweeps.
pub fn metric(r: &RunReport, name: &str) -> Option<f64> {
    let v = serde_json::to_value(r).ok()?;
    v.get(name)?.as_f64()
}

/// One gate's verdict.
#[derive(Debug, Clone, Serialize)]
pub struct GateResult {
    /// Metric name.
    pub metric: String,
    /// Bound it must satisfy.
    pub bound: String,
    /// Measured value.
    pub value: f64,
    /// Whether it passed.
    pub pass: bool,
    /// Why the value is not a number, when it is not (the gate then fails).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
}

/// Checks gates given as metric → maximum (or `(min: a, max: b)`).
pub fn check_gates(
    r: &RunReport,
    gates: &BTreeMap<String, sim::spec::scenario::GateBound>,
) -> Vec<GateResult> {
    let v = serde_json::to_value(r).unwrap_or_default();
    check_gates_json(&v, gates)
}

/// [`check_gates`] on any JSON report object (`twin eval` gates its own report with it): a
/// metric that is missing, not a number or not finite fails.
pub fn check_gates_json(
    report: &serde_json::Value,
    gates: &BTreeMap<String, sim::spec::scenario::GateBound>,
) -> Vec<GateResult> {
    gates
        .iter()
        .map(|(name, b)| {
            let value = report
                .get(name)
                .and_then(serde_json::Value::as_f64)
                .unwrap_or(f64::NAN);
            let pass = value.is_finite()
                && b.min().is_none_or(|m| value >= m)
                && b.max().is_none_or(|m| value <= m);
            let bound = match (b.min(), b.max()) {
                (Some(lo), Some(hi)) => format!("{lo} ≤ x ≤ {hi}"),
                (Some(lo), None) => format!("≥ {lo}"),
                (None, Some(hi)) => format!("≤ {hi}"),
                (None, None) => "any".into(),
            };
            let reason = if value.is_finite() {
                None
            } else {
                Some(
                    report
                        .get("null_reasons")
                        .and_then(|m| m.get(name))
                        .and_then(serde_json::Value::as_str)
                        .map(str::to_string)
                        .unwrap_or_else(|| format!("no metric named {name} in the report")),
                )
            };
            GateResult {
                metric: name.clone(),
                bound,
                value,
                pass,
                reason,
            }
        })
        .collect()
}

/// The `gates:` block of the readable output.
pub fn gates_table(verdicts: &[GateResult]) -> String {
    let mut s = String::from("gates:\n");
    for g in verdicts {
        s += &format!(
            "  {:<24} {:>12.6}  {:<16} {}\n",
            g.metric,
            g.value,
            g.bound,
            if g.pass { "pass" } else { "FAIL" }
        );
    }
    if verdicts.is_empty() {
        s += "  (the scenario defines no gates)\n";
    }
    s
}

/// The readable table.
pub fn table(r: &RunReport) -> String {
    let cm = |m: f64| format!("{:8.2} cm", m * 100.0);
    let mut s = String::new();
    s += &format!(
        "scenario {}  seed {}  frames {} ({} keyframes)  path {:.2} m\n",
        r.scenario, r.seed, r.frames, r.keyframes, r.distance_m
    );
    s += &format!("  ATE RMSE final        {}\n", cm(r.ate_rmse_m));
    s += &format!("  ATE RMSE odometry     {}\n", cm(r.ate_rmse_odometry_m));
    s += &format!("  ATE RMSE VO           {}\n", cm(r.ate_rmse_vo_m));
    s += &format!("  ATE final, SE2-aligned{}\n", cm(r.ate_rmse_se2_aligned_m));
    s += &format!(
        "  corner RMSE (Eq 5.3)  {}  (odometry {}; {} corners)\n",
        cm(r.corner_rmse_m),
        cm(r.corner_rmse_odometry_m).trim(),
        r.corners
    );
    s += &format!(
        "  RPE over {} frames     {}  {:6.3}°\n",
        r.rpe_delta_frames,
        cm(r.rpe_trans_rmse_m),
        r.rpe_rot_rmse_deg
    );
    s += &format!("  drift                 {:8.3} %\n", r.drift_per_m * 100.0);
    s += &format!("  keyframes lost        {:8}\n", r.frames_lost);
    if r.loop_closure {
        s += &format!(
            "  loops closed          {:8}  ({} true within 5 cm / 2°, {} revisits; errors max {:.2} cm / {:.3}°, median {:.2} cm / {:.3}°)\n  loop candidates refused  {} epipolar, {} PnP, {} not a revisit, {} inconsistent, {} uncertain, {} by the solved graph\n",
            r.loops_closed,
            r.loops_true,
            r.loops_revisit,
            100.0 * r.loop_translation_error_max_m,
            r.loop_rotation_error_max_deg,
            100.0 * r.loop_translation_error_median_m,
            r.loop_rotation_error_median_deg,
            r.loops_refused_epipolar,
            r.loops_refused_pnp,
            r.loops_refused_not_revisit,
            r.loops_refused_inconsistent,
            r.loops_refused_uncertain,
            r.loops_refused_residual
        );
        let mut nees: Vec<f64> = r.loop_errors.iter().filter_map(|e| e.nees).collect();
        if !nees.is_empty() {
            nees.sort_by(f64::total_cmp);
            let over = nees.iter().filter(|&&d| d > CHI2_3_95).count();
            s += &format!(
                "  loop NEES (3 DOF)     median {:.2} (χ² 2.37), {:.1} % above the 95 % bound {CHI2_3_95} ({} loops)\n",
                nees[nees.len() / 2],
                100.0 * over as f64 / nees.len() as f64,
                nees.len()
            );
        }
    }
    if let (Some(first), Some(last)) = (r.lap_end_errors_m.first(), r.lap_end_errors_m.last()) {
        let cm = |e: Option<&f64>| e.map_or(f64::NAN, |e| 100.0 * e);
        let odo = &r.lap_end_errors_odometry_m;
        if r.lap_end_errors_m.len() == 1 {
            s += &format!(
                "  return to the start   {:8.2} cm  (odometry {:.2} cm)\n",
                100.0 * first,
                cm(odo.first()),
            );
        } else {
            let worst = r.lap_end_errors_m.iter().copied().fold(0.0, f64::max);
            s += &format!(
                "  returns to the start  {:8}  (estimate {:.2} → {:.2} cm, worst {:.2} cm; odometry {:.2} → {:.2} cm)\n",
                r.lap_end_errors_m.len(),
                100.0 * first,
                100.0 * last,
                100.0 * worst,
                cm(odo.first()),
                cm(odo.last()),
            );
        }
    }
    if let Some(m) = &r.map {
        s += &format!(
            "  map                   {:8} landmarks, RMS {:.2} cm to the true surfaces, {:.1} % within {:.0} cm, {:.1} % within 2σ\n",
            m.points,
            100.0 * m.rms_m,
            100.0 * m.within,
            100.0 * m.tolerance_m,
            100.0 * m.within_2sigma
        );
    }
    s += &format!(
        "  time per frame        sim {:.2} ms, slam {:.2} ms ({:.2} ms per keyframe)\n",
        r.sim_ms_per_frame, r.slam_ms_per_frame, r.slam_ms_per_keyframe
    );
    s += "  alignment: estimate map frame = true start pose (thesis convention)\n";
    if let Some(n) = &r.navigation {
        s += &super::nav_report::nav_table(n);
    }
    if let Some(rl) = &r.relocalization {
        s += &super::reloc_report::reloc_table(rl);
    }
    for (k, why) in &r.null_reasons {
        s += &format!("  {k} is not a number: {why}\n");
    }
    s
}

#[cfg(test)]
#[path = "report_tests.rs"]
mod tests;
