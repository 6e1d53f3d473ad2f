//! The thesis's own pipeline as an estimator (`twin run --estimator thesis`, `slam: (preset:
//! Thesis, …)`): its three numbers on the thesis square, measured against ground truth, and the
//! pose graph it builds checked against the thesis's weights (Eq 5.4–5.6 on odometry edges, the
//! identity camera covariance on loop edges, Gauss–Newton without a kernel, Eq 5.11).

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use nalgebra::{Matrix3, Vector3};
use slam::graph::{EdgeKind, Method, RobustKernel};
use slam::se2::{between, compose_with_jacobians};
use twin::bridge::{thesis_config, true_calibration};
use twin::runner::estimator::{OdometryEstimator, VslamEstimator};
use twin::runner::report::{ate_rmse, report, truth_in_start_frame, RunReport};
use twin::runner::{run_thesis, run_with, RunOptions, RunRecord};

fn square(seed: u64) -> sim::spec::scenario::Scenario {
    let mut s = sim::spec::scenario::Scenario::from_path(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/thesis_square.ron"),
    )
    .expect("scenario");
    s.seed = seed;
    s
}

/// What `twin run --estimator thesis --seed N --json` reports on the thesis square, measured
/// when the pipeline was added (centimetres): VO path before loop closure, path after it, and
/// the encoders' corner RMSE (Eq 5.3). The thesis reported 10.33, 4.80 and 3.14 cm on its
/// robot; here the unrefined 8-point F errs 58° RMS in the translation direction per keyframe
/// pair on the planar poster boards (seed 1), the degeneracy the thesis names, so its VO path is
/// 4–6× worse than the thesis's.
const MEASURED_CM: [(u64, f64, f64, f64, usize); 3] = [
    // (seed, ate_rmse_vo_m, ate_rmse_m, corner_rmse_odometry_m, loops closed)
    (1, 43.31, 43.31, 5.27, 0),
    (2, 50.97, 50.97, 6.09, 0),
    (3, 62.53, 59.43, 2.30, 1),
];

/// One thesis run and one dead-reckoning run per seed, shared by the tests.
fn runs() -> &'static Vec<(u64, RunRecord, RunReport, RunReport)> {
    static RUNS: OnceLock<Vec<(u64, RunRecord, RunReport, RunReport)>> = OnceLock::new();
    RUNS.get_or_init(|| {
        MEASURED_CM
            .iter()
            .map(|&(seed, ..)| {
                let rec = run_thesis(square(seed), &RunOptions::default()).expect("thesis run");
                let rep = report(&rec, 10);
                let s = square(seed);
                let cfg = twin::bridge::slam_config(&s).expect("config");
                let mut odo = OdometryEstimator::new(cfg, true_calibration(&s)).expect("odometry");
                let odo_rep = report(&run_with(s, &mut odo, false).expect("odometry run"), 10);
                (seed, rec, rep, odo_rep)
            })
            .collect()
    })
}

const TRUE_M: f64 = twin::metrics::revisit::TRUE_LOOP_TRANSLATION_M;
const TRUE_DEG: f64 = twin::metrics::revisit::TRUE_LOOP_ROTATION_DEG;

/// Seeds whose loops are not all true by the metric error: (seed, false loops, bound on the
/// largest translation error m, on the largest rotation error °), bounds 1.2× the measured.
/// Measured: seed 3's one loop (the thesis pipeline on thesis_square, VO graph) is off by 14.94 cm /
/// 2.37°: a revisit, measured too poorly to count as true.
const THESIS_FALSE_LOOPS: &[(u64, usize, f64, f64)] = &[(3, 1, 0.18, 2.85)];

/// Each of the thesis's three numbers within 1.5× of what was measured (either way: a baseline
/// that gets much better has changed too), every closed loop a true revisit, and the
/// loop-closed path not worse than the VO path where a loop closed.
#[test]
fn the_thesis_numbers_on_the_square_stay_near_the_measured_ones() {
    for ((seed, _, r, _), &(s, vo, lc, corner, loops)) in runs().iter().zip(&MEASURED_CM) {
        assert_eq!(*seed, s);
        println!(
            "seed {seed}: VO {:.2} cm, loop-closed {:.2} cm, corner RMSE odometry {:.2} cm, \
             loops {}/{} true, refused {} epipolar {} PnP {} not revisit {} inconsistent",
            r.ate_rmse_vo_m * 100.0,
            r.ate_rmse_m * 100.0,
            r.corner_rmse_odometry_m * 100.0,
            r.loops_closed,
            r.loops_true,
            r.loops_refused_epipolar,
            r.loops_refused_pnp,
            r.loops_refused_not_revisit,
            r.loops_refused_inconsistent
        );
        for (name, got, want) in [
            ("ate_rmse_vo_m", r.ate_rmse_vo_m, vo),
            ("ate_rmse_m", r.ate_rmse_m, lc),
            ("corner_rmse_odometry_m", r.corner_rmse_odometry_m, corner),
        ] {
            let got_cm = got * 100.0;
            assert!(
                got_cm <= 1.5 * want && got_cm >= want / 1.5,
                "seed {seed} {name}: {got_cm:.2} cm, measured {want:.2} cm"
            );
        }
        assert!(r.loop_closure);
        // Every loop joins views of the same place; by the metric error (5 cm / 2°) the
        // thesis pipeline's loops are not all true (see THESIS_FALSE_LOOPS).
        println!(
            "seed {seed}: loops {} true, {} false, {} revisits, errors max {:.2} cm / {:.3}°",
            r.loops_true,
            r.loops_false,
            r.loops_revisit,
            100.0 * r.loop_translation_error_max_m,
            r.loop_rotation_error_max_deg
        );
        assert_eq!(r.loops_revisit, r.loops_closed, "seed {seed}");
        let (false_loops, max_m, max_deg) = THESIS_FALSE_LOOPS
            .iter()
            .find(|f| f.0 == s)
            .map(|f| (f.1, f.2, f.3))
            .unwrap_or((0, TRUE_M, TRUE_DEG));
        assert_eq!(r.loops_false, false_loops, "seed {seed}");
        assert!(
            r.loop_translation_error_max_m <= max_m && r.loop_rotation_error_max_deg <= max_deg,
            "seed {seed}: loop errors {} m / {}°",
            r.loop_translation_error_max_m,
            r.loop_rotation_error_max_deg
        );
        assert_eq!(r.loops_closed, loops, "seed {seed}");
        if r.loops_closed > 0 {
            assert!(
                r.ate_rmse_m <= r.ate_rmse_vo_m,
                "seed {seed}: loop-closed {} > VO {}",
                r.ate_rmse_m,
                r.ate_rmse_vo_m
            );
        } else {
            // No loop: the estimate is the VO path (but for the last frame, the final keyframe's
            // own visual step).
            assert!((r.ate_rmse_m - r.ate_rmse_vo_m).abs() < 1e-5, "seed {seed}");
        }
    }
}

/// The JSON fields mean what the thesis measured: `ate_rmse_vo_m` is the open-loop VO path
/// against the truth, `ate_rmse_m` the loop-closed path, and `corner_rmse_odometry_m` is
/// exactly the dead-reckoning estimator's Eq 5.3 figure (the same encoders, no vision).
#[test]
fn the_json_fields_are_the_thesis_three_numbers() {
    for (seed, rec, r, odo) in runs() {
        let truth = truth_in_start_frame(&rec.truth);
        let open: Vec<_> = rec.results.iter().map(|f| f.vo_open_loop).collect();
        assert_eq!(rec.vo, open, "seed {seed}");
        assert_eq!(r.ate_rmse_vo_m, ate_rmse(&open, &truth));
        assert_eq!(r.ate_rmse_m, ate_rmse(&rec.estimate, &truth));
        assert_eq!(r.corner_rmse_odometry_m, odo.corner_rmse_m, "seed {seed}");
        assert_eq!(r.corner_rmse_odometry_m, odo.corner_rmse_odometry_m);
        assert_eq!(r.ate_rmse_odometry_m, odo.ate_rmse_m);
        assert_eq!(r.corners, 4);
        // No fusion: the per-frame estimate is dead reckoning, its covariance Eq 5.6.
        for f in &rec.results {
            assert_eq!((f.pose, f.cov), (f.odometry, f.odometry_cov));
        }
        // A fixed stride of 10 and no turn keyframes (the end-of-sequence keyframe that offers
        // the last view to the loop closer is not a processed frame's flag).
        for (i, k) in rec.keyframe.iter().enumerate() {
            assert_eq!(*k, i % 10 == 0, "seed {seed} frame {i}");
        }
        // The final estimate is the VO path where no loop moved it (the last frame hangs from
        // the end-of-sequence keyframe, whose step is visual).
        let n = rec.estimate.len();
        let moved = (0..n - 1)
            .map(|i| (rec.estimate[i] - rec.vo[i]).xy().norm())
            .fold(0.0, f64::max);
        if r.loops_closed > 0 {
            assert!(
                moved > 0.01,
                "seed {seed}: the loop moved the path {moved} m"
            );
        } else {
            assert!(moved < 1e-12, "seed {seed}: {moved} m without a loop");
        }
    }
}

/// The graph of seed 3 (its revisit closes): loop edges carry exactly the identity camera
/// covariance in the thesis's centimetres and radians, odometry edges the inverse of the
/// dead-reckoning covariance of their step (Eq 5.4–5.6, recovered from the absolute covariances
/// P_j = J P_i Jᵀ + Σ_ij the run reports), and it is solved by Gauss–Newton without a kernel.
#[test]
fn the_graph_carries_the_thesis_weights() {
    let s = square(3);
    let cfg = thesis_config(&s).expect("config");
    let vocabulary = twin::vocab::default_vocabulary().expect("vocabulary");
    let mut est =
        VslamEstimator::new(cfg, true_calibration(&s), Some(vocabulary)).expect("estimator");
    run_with(s, &mut est, false).expect("run");
    let lc = est.vslam().loop_closer().expect("loop closure is on");
    let opts = lc.config().solver_options();
    assert_eq!(opts.method, Method::GaussNewton);
    assert_eq!(opts.robust, RobustKernel::None);
    let cm = Matrix3::from_diagonal(&Vector3::new(0.01, 0.01, 1.0));
    let loops: Vec<_> = lc
        .edges()
        .iter()
        .filter(|e| e.kind == EdgeKind::Loop)
        .collect();
    assert!(!loops.is_empty(), "seed 3 closes its revisit");
    for e in &loops {
        assert_eq!(
            e.information,
            Matrix3::from_diagonal(&Vector3::new(1e4, 1e4, 1.0))
        );
        assert!((cm * e.information * cm - Matrix3::identity()).abs().max() < 1e-12);
    }
    // Odometry edges: Σ_ij = R_iᵀ (P_j − J P_i Jᵀ) R_i with J = ∂(p_i ⊕ u)/∂p_i, the covariance
    // of the encoders' motion from keyframe i to j in frame i, plus the graph's floor, then
    // rotated into the frame of the edge's error.
    let (frames, results) = (lc.frames(), &est.results);
    let at = |f: u64| &results[(f as usize).min(results.len() - 1)];
    let floor = Matrix3::from_diagonal(&Vector3::new(1e-8, 1e-8, 3e-10));
    let mut checked = 0;
    for e in lc.edges().iter().filter(|e| e.kind == EdgeKind::Odometry) {
        let (ri, rj) = (at(frames[e.from.index()]), at(frames[e.to.index()]));
        let u = between(&ri.odometry, &rj.odometry);
        let (_, jp, _) = compose_with_jacobians(&ri.odometry, &u);
        let (sn, cs) = ri.odometry.z.sin_cos();
        let rot = Matrix3::new(cs, -sn, 0.0, sn, cs, 0.0, 0.0, 0.0, 1.0);
        let world = rj.odometry_cov - jp * ri.odometry_cov * jp.transpose();
        let sigma = rot.transpose() * world * rot;
        let frame_i = (sigma + sigma.transpose()) * 0.5 + floor;
        // The error of Eq 5.2 expresses the translation rotated by the edge's own rotation R_ij:
        // its covariance is R_ijᵀ Σ R_ij (`Edge::information_from_frame_i`).
        let (sz, cz) = e.measurement.theta.sin_cos();
        let rz = Matrix3::new(cz, -sz, 0.0, sz, cz, 0.0, 0.0, 0.0, 1.0);
        let want = rz.transpose() * frame_i * rz;
        let info = e.information.try_inverse().expect("invertible");
        for (a, b) in (0..3).flat_map(|a| (0..3).map(move |b| (a, b))) {
            let scale = (want[(a, a)] * want[(b, b)]).sqrt();
            assert!(
                (info[(a, b)] - want[(a, b)]).abs() <= 1e-6 * scale,
                "edge {}→{} ({a}, {b}): Ω⁻¹ {info} vs Σ {want}",
                e.from,
                e.to
            );
        }
        checked += 1;
    }
    assert!(checked >= 50, "{checked} odometry edges");
}

/// A scenario file for the binary: the thesis square cut to its first side and turn, with an
/// optional `slam` section.
fn short_square(tag: &str, slam: Option<&str>) -> PathBuf {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/thesis_square.ron");
    let text = std::fs::read_to_string(&src).expect("scenario");
    let mut short = twin::scenario::replace_motion(
        &text,
        "[Straight(metres: 1.0, rpm: 20.0), Turn(degrees: 90.0, rpm: 20.0)]",
    )
    .expect("truncate");
    if let Some(section) = slam {
        short = short.replacen(
            "    noise:",
            &format!("    slam: {section},\n    noise:"),
            1,
        );
    }
    let dir = std::env::temp_dir().join(format!("vslam-twin-thesis-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let path = dir.join(format!("{tag}.ron"));
    std::fs::write(&path, short).expect("write");
    path
}

fn twin_json(args: &[&str], scenario: &Path) -> serde_json::Value {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_twin"))
        .arg("run")
        .arg(scenario)
        .args(args)
        .arg("--json")
        .output()
        .expect("twin run");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    let o = v.as_object_mut().expect("object");
    for k in [
        "sim_ms_per_frame",
        "slam_ms_per_frame",
        "slam_ms_per_keyframe",
    ] {
        o.remove(k);
    }
    v
}

/// `--estimator thesis` is the scenario preset, explicit fields override it, and the default
/// estimator is not the thesis's.
#[test]
fn the_estimator_flag_is_the_scenario_preset() {
    let plain = short_square("plain", None);
    let flag = twin_json(&["--estimator", "thesis"], &plain);
    let preset = twin_json(&[], &short_square("preset", Some("(preset: Thesis)")));
    assert_eq!(flag, preset);
    assert_eq!(flag["loop_closure"], true);
    let frames = flag["frames"].as_u64().expect("frames");
    assert_eq!(flag["keyframes"].as_u64(), Some(frames.div_ceil(10)));
    // A stride of 5 over the preset, given in the scenario, with or without the flag.
    let five = short_square("five", Some("(preset: Thesis, stride: 5)"));
    let over = twin_json(&[], &five);
    assert_eq!(over["keyframes"].as_u64(), Some(frames.div_ceil(5)));
    assert_eq!(twin_json(&["--estimator", "thesis"], &five), over);
    let default = twin_json(&[], &plain);
    assert_eq!(default["loop_closure"], false);
    assert_ne!(default["ate_rmse_vo_m"], flag["ate_rmse_vo_m"]);
}
