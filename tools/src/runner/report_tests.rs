//! Unit tests of the metrics engine of `twin run` against values worked out by hand: every field
//! of [`report`] on records built so each metric has a closed form, the corner detector on its
//! thresholds, and the gate engine on its boundaries. They are fast so that `cargo mutants` on
//! this file can run them per mutant (CONTRIBUTING.md).

use super::*;
use crate::runner::RunRecord;
use nalgebra::Vector3;
use std::f64::consts::FRAC_PI_2;

/// A straight 0.1 m-per-frame drive of `n` frames that starts at world (1, 2) facing +y: in its
/// start frame frame i is at (0.1 i, 0, 0).
fn straight(n: usize) -> RunRecord {
    RunRecord {
        scenario: "unit".into(),
        seed: 7,
        t_s: (0..n).map(|i| 0.1 * i as f64).collect(),
        truth: (0..n)
            .map(|i| Vector3::new(1.0, 2.0 + 0.1 * i as f64, FRAC_PI_2))
            .collect(),
        truth_v_omega: vec![(1.0, 0.0); n],
        estimate: (0..n)
            .map(|i| Vector3::new(0.1 * i as f64, 0.0, 0.0))
            .collect(),
        estimate_cov: vec![nalgebra::Matrix3::zeros(); n],
        odometry: (0..n)
            .map(|i| Vector3::new(0.1 * i as f64, 0.0, 0.0))
            .collect(),
        vo: (0..n)
            .map(|i| Vector3::new(0.1 * i as f64, 0.0, 0.0))
            .collect(),
        tracking: vec![true; n],
        keyframe: vec![false; n],
        ..Default::default()
    }
}

#[test]
fn truth_in_start_frame_is_relative_to_the_first_pose() {
    let rec = straight(4);
    let t = truth_in_start_frame(&rec.truth);
    for (i, p) in t.iter().enumerate() {
        assert!(
            (p - Vector3::new(0.1 * i as f64, 0.0, 0.0)).norm() < 1e-12,
            "{i}: {p}"
        );
    }
    assert!(truth_in_start_frame(&[]).is_empty());
}

#[test]
fn ate_is_the_rms_of_the_position_errors() {
    let truth = [Vector3::new(0.5, 1.0, 0.0), Vector3::new(1.0, -2.0, 0.0)];
    let est = [Vector3::new(3.5, 5.0, 9.0), Vector3::new(1.0, -2.0, -2.0)];
    // Errors 5 and 0 m (heading ignored): √(25 / 2).
    assert!((ate_rmse(&est, &truth) - (12.5f64).sqrt()).abs() < 1e-12);
    assert_eq!(ate_rmse(&[], &[]), 0.0);
    // A rigidly moved copy aligns to 0; a scaled one does not.
    let t_s = [0.0, 1.0, 2.0];
    let truth = [
        Vector3::zeros(),
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(1.0, 1.0, FRAC_PI_2),
    ];
    let moved: Vec<_> = truth
        .iter()
        .map(|p| Vector3::new(-p.y + 5.0, p.x - 3.0, p.z + FRAC_PI_2))
        .collect();
    assert!(ate_se2_aligned(&t_s, &moved, &truth) < 1e-9);
    let scaled: Vec<_> = truth
        .iter()
        .map(|p| Vector3::new(2.0 * p.x, 2.0 * p.y, p.z))
        .collect();
    assert!(ate_se2_aligned(&t_s, &scaled, &truth) > 0.1);
    assert!(ate_se2_aligned(&t_s[..1], &moved[..1], &truth[..1]).is_nan());
}

#[test]
fn every_field_of_a_report_has_its_closed_form() {
    let n = 21;
    let mut rec = straight(n);
    // Lateral errors e_i = 0.01 i in the estimate, 0.02 at every frame in the odometry, 0.03 in
    // the VO.
    for i in 0..n {
        rec.estimate[i].y = 0.01 * i as f64;
        rec.odometry[i].y = 0.02;
        rec.vo[i].y = -0.03;
    }
    // Driving, then a turn in place at frame 6 (a corner), then driving.
    rec.truth_v_omega[6] = (0.0, 1.0);
    rec.keyframe = (0..n).map(|i| i % 2 == 0).collect();
    rec.tracking[4] = false; // a lost keyframe
    rec.tracking[5] = false; // lost, but not a keyframe
    rec.sim_seconds = 0.042;
    rec.slam_seconds = 0.063;
    let r = report(&rec, 2);
    assert_eq!((r.scenario.as_str(), r.seed, r.frames), ("unit", 7, n));
    assert_eq!((r.keyframes, r.frames_lost), (11, 1));
    assert!((r.distance_m - 2.0).abs() < 1e-12);
    let sum_sq: f64 = (0..n).map(|i| (0.01 * i as f64).powi(2)).sum();
    assert!((r.ate_rmse_m - (sum_sq / n as f64).sqrt()).abs() < 1e-12);
    assert!((r.ate_rmse_odometry_m - 0.02).abs() < 1e-12);
    assert!((r.ate_rmse_vo_m - 0.03).abs() < 1e-12);
    // RPE over 2 frames: every pair's lateral error grows by 0.02 m; no rotation.
    assert_eq!(r.rpe_delta_frames, 2);
    assert!((r.rpe_trans_rmse_m - 0.02).abs() < 1e-12);
    assert!(r.rpe_rot_rmse_deg.abs() < 1e-12);
    assert_eq!(r.corners, 1);
    assert!((r.corner_rmse_m - 0.06).abs() < 1e-12);
    assert!((r.corner_rmse_odometry_m - 0.02).abs() < 1e-12);
    // Final error 0.2 m over a 2 m path.
    assert!((r.drift_per_m - 0.1).abs() < 1e-12);
    assert!((r.sim_ms_per_frame - 2.0).abs() < 1e-12);
    assert!((r.slam_ms_per_frame - 3.0).abs() < 1e-12);
    assert!((r.slam_ms_per_keyframe - 63.0 / 11.0).abs() < 1e-12);
    assert!(r.null_reasons.is_empty(), "{:?}", r.null_reasons);
    assert!(!r.loop_closure && r.loops_closed == 0 && r.loops_false == 0);
    // A lateral error that grows linearly is a pure rotation-free shear: SE(2) alignment leaves
    // some of it, less than the start-pose alignment does.
    assert!(r.ate_rmse_se2_aligned_m > 0.0 && r.ate_rmse_se2_aligned_m < r.ate_rmse_m);
    // RPE with a delta of 0 is taken as 1.
    assert_eq!(report(&rec, 0).rpe_delta_frames, 1);
    assert!((report(&rec, 0).rpe_trans_rmse_m - 0.01).abs() < 1e-12);
}

#[test]
fn a_heading_step_is_a_rotational_rpe() {
    let n = 6;
    let mut rec = straight(n);
    let step = 0.01;
    for p in rec.estimate.iter_mut().skip(3) {
        p.z = step;
    }
    let r = report(&rec, 1);
    // Of the 5 one-frame pairs only 2 → 3 spans the step.
    let want = step.to_degrees() / 5f64.sqrt();
    assert!(
        (r.rpe_rot_rmse_deg - want).abs() < 1e-9,
        "{} against {want}",
        r.rpe_rot_rmse_deg
    );
    // After the step the estimate faces δ off its unchanged positions, so each later 0.1 m step
    // reads 0.1 · 2 sin(δ/2) off in its own frame: pairs 3 → 4 and 4 → 5 of the 5.
    let want = (2.0f64 / 5.0).sqrt() * 0.2 * (step / 2.0).sin();
    assert!(
        (r.rpe_trans_rmse_m - want).abs() < 1e-12,
        "{}",
        r.rpe_trans_rmse_m
    );
    // Frames 0..n: a path that does not move has no drift (not a division by zero).
    let still = report(&straight(1), 1);
    assert_eq!((still.distance_m, still.drift_per_m), (0.0, 0.0));
    assert!(still.ate_rmse_se2_aligned_m.is_nan());
    assert!(still.null_reasons.contains_key("ate_rmse_se2_aligned_m"));
}

#[test]
fn a_non_finite_estimate_gets_a_reason() {
    let mut rec = straight(5);
    rec.estimate[2].x = f64::NAN;
    let r = report(&rec, 1);
    let json = serde_json::to_value(&r).expect("json");
    assert!(json["ate_rmse_m"].is_null());
    assert!(r.null_reasons["ate_rmse_m"].contains("not a finite number"));
    assert!(table(&r).contains("ate_rmse_m is not a number"));
}

#[test]
fn corners_are_turns_in_place_after_driving_on_the_thresholds() {
    let drive = (0.05, 0.0);
    let turn = (0.0, 1.0);
    assert_eq!(corner_frames(&[drive, turn, turn, drive, turn]), vec![1, 4]);
    // Backwards and clockwise count the same.
    assert_eq!(corner_frames(&[(-0.05, 0.0), (0.0, -1.0)]), vec![1]);
    // No turn without driving first.
    assert!(corner_frames(&[turn, turn]).is_empty());
    // Boundaries: driving needs |v| > 0.02 and |ω| < 0.2; a turn |v| < 0.01 and |ω| > 0.05.
    assert!(corner_frames(&[(0.02, 0.0), turn]).is_empty());
    assert!(corner_frames(&[(0.05, 0.2), turn]).is_empty());
    assert!(corner_frames(&[(0.05, -0.2), turn]).is_empty());
    assert!(corner_frames(&[drive, (0.01, 1.0)]).is_empty());
    assert!(corner_frames(&[drive, (-0.01, 1.0)]).is_empty());
    assert!(corner_frames(&[drive, (0.0, 0.05)]).is_empty());
    assert_eq!(corner_frames(&[(0.021, 0.199), (0.0099, 0.051)]), vec![1]);
    assert_eq!(
        corner_frames(&[(-0.021, -0.199), (-0.0099, -0.051)]),
        vec![1]
    );
}

fn gates(text: &str) -> BTreeMap<String, sim::spec::scenario::GateBound> {
    ron::from_str(text).expect("gates parse")
}

#[test]
fn gates_pass_on_their_bounds_and_fail_beyond_them() {
    let report = serde_json::json!({
        "a": 1.0, "b": 2.0, "n": null,
        "null_reasons": { "n": "no frames" }
    });
    let g = gates("{\"a\": Max(1.0), \"b\": Min(2.0)}");
    let v = check_gates_json(&report, &g);
    assert_eq!(v.len(), 2);
    assert!(v.iter().all(|g| g.pass), "{v:?}");
    assert_eq!((v[0].bound.as_str(), v[1].bound.as_str()), ("≤ 1", "≥ 2"));
    let v = check_gates_json(&report, &gates("{\"a\": Max(0.999), \"b\": Min(2.001)}"));
    assert!(v.iter().all(|g| !g.pass), "{v:?}");
    let v = check_gates_json(&report, &gates("{\"a\": Range(1.0, 1.0)}"));
    assert!(v[0].pass && v[0].bound == "1 ≤ x ≤ 1", "{v:?}");
    for bad in ["{\"a\": Range(1.5, 3.0)}", "{\"a\": Range(0.0, 0.5)}"] {
        assert!(!check_gates_json(&report, &gates(bad))[0].pass, "{bad}");
    }
    // Not a number: fails, with the report's reason or the missing name.
    let v = check_gates_json(&report, &gates("{\"n\": Max(1.0), \"zz\": Max(1.0)}"));
    assert!(!v[0].pass && v[0].value.is_nan());
    assert_eq!(v[0].reason.as_deref(), Some("no frames"));
    assert_eq!(
        v[1].reason.as_deref(),
        Some("no metric named zz in the report")
    );
    assert!(check_gates_json(&report, &gates("{\"a\": Max(1.0)}"))[0]
        .reason
        .is_none());
}

#[test]
fn gates_on_a_run_report_and_their_table() {
    let r = report(&straight(5), 1);
    assert_eq!(metric(&r, "frames"), Some(5.0));
    assert!(metric(&r, "ate_rmse_m").is_some_and(|v| v < 1e-12));
    assert_eq!(metric(&r, "distance_m"), Some(r.distance_m));
    assert_eq!(metric(&r, "nothing"), None);
    let v = check_gates(
        &r,
        &gates("{\"frames\": Max(5.0), \"keyframes\": Min(1.0)}"),
    );
    assert_eq!(
        v.iter()
            .map(|g| (g.metric.as_str(), g.pass))
            .collect::<Vec<_>>(),
        [("frames", true), ("keyframes", false)]
    );
    let t = gates_table(&v);
    assert!(t.starts_with("gates:\n"));
    assert!(
        t.contains("frames") && t.contains("pass") && t.contains("FAIL"),
        "{t}"
    );
    assert!(gates_table(&[]).contains("(the scenario defines no gates)"));
    assert!(!gates_table(&v[..1]).contains("no gates"));
}

#[test]
fn the_table_prints_every_figure() {
    let mut rec = straight(11);
    for (i, p) in rec.estimate.iter_mut().enumerate() {
        p.y = 0.01 * i as f64;
    }
    let r = report(&rec, 1);
    let t = table(&r);
    assert!(t.starts_with("scenario unit  seed 7  frames 11 (0 keyframes)  path 1.00 m\n"));
    for line in [
        "  ATE RMSE final            5.92 cm\n",
        "  ATE RMSE odometry         0.00 cm\n",
        "  RPE over 1 frames         1.00 cm   0.000°\n",
        "  drift                   10.000 %\n",
        "  keyframes lost               0\n",
    ] {
        assert!(t.contains(line), "{line:?} not in\n{t}");
    }
    assert!(!t.contains("loops closed"));
    let mut looped = r.clone();
    looped.loop_closure = true;
    looped.loops_closed = 3;
    assert!(table(&looped).contains("loops closed                 3"));
}

#[test]
fn distance_is_the_path_length_in_the_plane_and_corners_need_a_pose() {
    // A diagonal path: every step is (0.3, 0.4) in the start frame, 0.5 m long.
    let n = 8;
    let mut rec = straight(n);
    rec.truth = (0..n)
        .map(|i| Vector3::new(0.3 * i as f64, 0.4 * i as f64, 0.0))
        .collect();
    rec.estimate = rec.truth.clone();
    rec.truth_v_omega[6] = (0.0, 1.0);
    // An odometry that stops at frame 6 has no pose at the corner: the corner is skipped.
    rec.odometry.truncate(6);
    let r = report(&rec, 1);
    assert!((r.distance_m - 3.5).abs() < 1e-12, "{}", r.distance_m);
    assert_eq!(r.corners, 1);
    assert_eq!((r.corner_rmse_m, r.corner_rmse_odometry_m), (0.0, 0.0));
    assert_eq!(r.drift_per_m, 0.0);
    // A turn flagged one frame past the truth's end is no corner either.
    let mut rec = straight(7);
    rec.truth_v_omega.push((0.0, 1.0));
    rec.estimate.push(Vector3::zeros());
    let r = report(&rec, 1);
    assert_eq!((r.corners, r.corner_rmse_m), (1, 0.0));
}

/// A loop from frame i to j measured as the true motion plus (dx, dθ).
fn loop_event(i: u64, j: u64, dx: f64, dtheta_deg: f64) -> slam::vo::loops::LoopEvent {
    slam::vo::loops::LoopEvent {
        query_kf: slam::vo::loops::KeyframeId(0),
        match_kf: slam::vo::loops::KeyframeId(0),
        query_frame: j,
        match_frame: i,
        motion: Vector3::new(0.1 * (j - i) as f64 + dx, 0.0, dtheta_deg.to_radians()),
        covariance: nalgebra::Matrix3::from_diagonal(&Vector3::new(1e-4, 1e-4, 1e-4)),
        score: 0.0,
        inliers: 0,
        consistency_chi2: 0.0,
        chi2: (0.0, 0.0),
        relocalization: false,
    }
}

#[test]
fn loop_errors_by_metric_with_their_max_and_median() {
    let mut rec = straight(10);
    rec.loop_closure = true;
    rec.loops = vec![
        loop_event(0, 9, 0.01, 1.0),
        loop_event(1, 8, 0.04, 3.0),
        loop_event(2, 7, 0.02, 2.5),
    ];
    let r = report(&rec, 1);
    // True within 5 cm and 2°: only the first (the third is 2.5° off).
    assert_eq!((r.loops_closed, r.loops_true, r.loops_false), (3, 1, 2));
    let close = |a: f64, b: f64| (a - b).abs() < 1e-9;
    assert!(close(r.loop_translation_error_max_m, 0.04));
    assert!(close(r.loop_translation_error_median_m, 0.02));
    assert!(close(r.loop_rotation_error_max_deg, 3.0));
    assert!(close(r.loop_rotation_error_median_deg, 2.5));
    // An even count: the median is the mean of the middle two.
    rec.loops.push(loop_event(3, 6, 0.03, 0.5));
    let r = report(&rec, 1);
    assert!(close(r.loop_translation_error_median_m, 0.025));
    assert!(close(r.loop_rotation_error_median_deg, 1.75));
    assert!(close(r.loop_translation_error_max_m, 0.04));
    // Five (odd) and two (even) loops, where n / 2 and n % 2 differ.
    rec.loops.push(loop_event(4, 5, 0.005, 0.1));
    let r = report(&rec, 1);
    assert!(close(r.loop_translation_error_median_m, 0.02));
    rec.loops.truncate(2);
    let r = report(&rec, 1);
    assert!(close(r.loop_translation_error_median_m, 0.025));
    // None: zeros, not NaN.
    rec.loops.clear();
    let r = report(&rec, 1);
    assert_eq!(
        (
            r.loop_translation_error_max_m,
            r.loop_translation_error_median_m
        ),
        (0.0, 0.0)
    );
}
