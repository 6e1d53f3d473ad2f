//! Accuracy gates of the runner issue, over several seeds (median), against ground truth.
//! Each test prints the distribution it measured; `cargo test --release -- --nocapture` shows it.

use std::path::Path;

use twin::bridge::slam_config;
use twin::runner::report::{report, truth_in_start_frame, RunReport};
use twin::runner::{run_vslam, RunOptions};

fn scenario(name: &str) -> sim::spec::scenario::Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(name);
    sim::spec::scenario::Scenario::from_path(&path).expect("scenario loads")
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

const SEEDS: [u64; 5] = [1, 2, 3, 4, 5];

fn thesis_runs(opts: impl Fn(u64) -> RunOptions) -> Vec<RunReport> {
    SEEDS
        .iter()
        .map(|&seed| {
            let rec = run_vslam(scenario("thesis_square.ron"), &opts(seed)).expect("run completes");
            report(&rec, 10)
        })
        .collect()
}

#[test]
fn thesis_square_encoder_and_fused_gates() {
    let reps = thesis_runs(|seed| RunOptions {
        seed: Some(seed),
        ..Default::default()
    });
    let odo: Vec<f64> = reps.iter().map(|r| r.ate_rmse_odometry_m).collect();
    let fused: Vec<f64> = reps.iter().map(|r| r.ate_rmse_m).collect();
    let vo: Vec<f64> = reps.iter().map(|r| r.ate_rmse_vo_m).collect();
    let corners: Vec<f64> = reps.iter().map(|r| r.corner_rmse_odometry_m).collect();
    println!("thesis_square over seeds {SEEDS:?}");
    println!("  encoder-only ATE m: {odo:.4?}");
    println!("  encoder corner RMSE m: {corners:.4?}");
    println!("  VO ATE m: {vo:.4?}");
    println!("  fused ATE m: {fused:.4?}");
    let (mo, mf) = (median(odo), median(fused));
    println!(
        "  medians: encoder {mo:.4} m, fused {mf:.4} m, ratio {:.3}",
        mf / mo
    );
    // The runner issue's gates were encoder-only ≤ 5 cm, fused ≤ 0.6 × encoder-only and ≤ 3 cm.
    // Measured (seeds 1–5): encoder 2.67 cm, fused 0.64 cm (the README's figure), ratio 0.238.
    // The gates sit at 1.5 × those; the lower bounds (÷ 1.5) flag a README figure gone stale.
    let within = |v: f64, measured: f64, what: &str| {
        assert!(
            v <= 1.5 * measured && v >= measured / 1.5,
            "{what} {v:.5} outside [{:.5}, {:.5}] (1.5× around the measured {measured}; update the README if it moved)",
            measured / 1.5,
            1.5 * measured
        );
    };
    within(mo, 0.0267, "encoder-only ATE median, m");
    within(mf, 0.0064, "fused ATE median, m");
    within(mf / mo, 0.238, "fused / encoder-only");
}

#[test]
fn gates_can_fail_when_the_scale_is_ignored() {
    // The thesis's first attempt: unit translation per keyframe (no encoder scale).
    let reps = thesis_runs(|seed| {
        let s = scenario("thesis_square.ron");
        let mut cfg = slam_config(&s).expect("config");
        cfg.encoder_scale = false;
        RunOptions {
            seed: Some(seed),
            slam: Some(cfg),
            ..Default::default()
        }
    });
    let vo: Vec<f64> = reps.iter().map(|r| r.ate_rmse_vo_m).collect();
    println!("VO ATE without encoder scale m: {vo:.3?}");
    assert!(
        median(vo) > 0.05,
        "a VO that ignores the scale must fail the 5 cm gate"
    );
}

#[test]
fn textureless_loses_tracking_and_falls_back_to_odometry() {
    let rec =
        run_vslam(scenario("textureless.ron"), &RunOptions::default()).expect("run completes");
    let rep = report(&rec, 10);
    println!(
        "textureless: {} keyframes, {} lost",
        rep.keyframes, rep.frames_lost
    );
    assert!(rep.keyframes > 5);
    assert_eq!(
        rep.frames_lost, rep.keyframes,
        "every keyframe of a blank world is lost"
    );
    for (e, o) in rec.estimate.iter().zip(&rec.odometry) {
        assert!(
            (e - o).norm() < 1e-12,
            "estimate {e} differs from odometry {o}"
        );
    }
}

#[test]
fn planar_wall_rotation_error_per_keyframe_pair() {
    for solver in [
        slam::geometry::two_view::Solver::Gric,
        slam::geometry::two_view::Solver::EightPointF,
    ] {
        let s = scenario("planar_wall.ron");
        let mut cfg = slam_config(&s).expect("config");
        cfg.frontend.two_view.solver = solver;
        let rec = run_vslam(
            s,
            &RunOptions {
                slam: Some(cfg),
                ..Default::default()
            },
        )
        .expect("run completes");
        assert!(
            rec.estimate.iter().all(|p| p.iter().all(|v| v.is_finite())),
            "NaN in the estimate"
        );
        let truth = truth_in_start_frame(&rec.truth);
        // Per-keyframe error of the VO heading change against the true heading change.
        let kf: Vec<usize> = (0..rec.keyframe.len())
            .filter(|&i| rec.keyframe[i])
            .collect();
        let mut errs = Vec::new();
        for w in kf.windows(2) {
            let dt = slam::se2::wrap_angle(truth[w[1]].z - truth[w[0]].z);
            let dv = slam::se2::wrap_angle(rec.vo[w[1]].z - rec.vo[w[0]].z);
            errs.push((dv - dt).abs().to_degrees());
        }
        let rep = report(&rec, 10);
        let (med, max) = (
            median(errs.clone()),
            errs.iter().cloned().fold(0.0, f64::max),
        );
        println!(
            "planar_wall {solver:?}: per-keyframe VO rotation error median {med:.3}°, max {max:.3}°, lost {}/{}",
            rep.frames_lost, rep.keyframes
        );
        // Measured: median 0.012° for both; max 0.038° (GRIC), 0.134° (8-point F); lost 0 and 1
        // of 32. With the encoder-scaled heading refinement on, the wall is no longer degenerate
        // (the unrefined solvers' 0.43° / 0.31° / 0.24° are gated in tests/claims.rs).
        let (max_bound, lost_bound) = match solver {
            slam::geometry::two_view::Solver::Gric => (0.057, 0),
            _ => (0.20, 1),
        };
        assert!(med <= 0.018, "{solver:?}: median {med}° > 0.018°");
        assert!(max <= max_bound, "{solver:?}: max {max}° > {max_bound}°");
        assert!(
            rep.frames_lost <= lost_bound && rep.keyframes == 32,
            "{solver:?}: lost {}/{}",
            rep.frames_lost,
            rep.keyframes
        );
    }
}

#[test]
fn json_ate_equals_an_independent_computation_from_the_tum_files() {
    let rec = run_vslam(
        scenario("thesis_square.ron"),
        &RunOptions {
            seed: Some(7),
            ..Default::default()
        },
    )
    .expect("run");
    let rep = report(&rec, 10);
    let dir = std::env::temp_dir().join(format!("vslam-twin-gate6-{}", std::process::id()));
    twin::cmd::run::write_outputs(&dir, &rec, &rep).expect("outputs");
    let read = |name: &str| {
        let file = std::fs::File::open(dir.join(name)).expect("tum file");
        twin::tum::read_tum(std::io::BufReader::new(file)).expect("tum poses")
    };
    let gt = read("groundtruth.txt");
    let est = read("estimate.txt");
    assert_eq!(gt.len(), est.len());
    let mut s = 0.0;
    for (g, e) in gt.iter().zip(&est) {
        assert_eq!(g.t_s, e.t_s, "timestamps associate exactly");
        s += (g.x - e.x).powi(2) + (g.y - e.y).powi(2);
    }
    let ate = (s / gt.len() as f64).sqrt();
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).expect("json"))
            .expect("parse");
    let reported = json["ate_rmse_m"].as_f64().expect("ate_rmse_m");
    println!("ATE from TUM files {ate:.9} m, JSON {reported:.9} m");
    assert!((ate - reported).abs() < 1e-6);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The runner renders only the frames an estimator will use. The VSLAM's prediction of its
/// keyframes (`Vslam::needs_image`) must be exact, and skipping the other frames must change
/// nothing: the thesis square and the stereo rig (whose right image follows the left) with
/// every frame rendered, against the skipping runner, bit for bit.
#[test]
fn skipping_unused_frames_changes_nothing() {
    use std::cell::RefCell;
    use twin::runner::estimator::{Estimate, Estimator, VslamEstimator};

    struct EveryFrame {
        inner: VslamEstimator,
        predicted: RefCell<Vec<bool>>,
        keyframes: Vec<bool>,
    }
    impl Estimator for EveryFrame {
        fn name(&self) -> &str {
            "every-frame"
        }
        fn wants_right_image(&self) -> bool {
            self.inner.wants_right_image()
        }
        fn process(&mut self, frame: &slam::vo::Frame<'_>) -> Estimate {
            self.predicted
                .borrow_mut()
                .push(self.inner.wants_image(frame.wheels));
            let e = self.inner.process(frame);
            self.keyframes.push(e.keyframe);
            e
        }
    }

    for name in ["thesis_square.ron", "stereo_square.ron"] {
        let s = scenario(name);
        let cfg = slam_config(&s).expect("config");
        let skipping = run_vslam(s.clone(), &RunOptions::default()).expect("run");
        let cal = twin::bridge::true_calibration(&s);
        let mut inner = VslamEstimator::new(cfg.clone(), cal, None).expect("vslam");
        if cfg.scale == slam::vo::stereo_scale::ScaleSource::Stereo {
            inner = inner.with_stereo(twin::bridge::vo_stereo_scale(&s).expect("rig"));
        }
        let mut every = EveryFrame {
            inner,
            predicted: RefCell::new(Vec::new()),
            keyframes: Vec::new(),
        };
        let full = twin::runner::run_with(s, &mut every, false).expect("run");
        let rendered = every.predicted.borrow().iter().filter(|&&p| p).count();
        println!(
            "{name}: {} frames, {rendered} needed an image",
            every.keyframes.len()
        );
        assert_eq!(
            *every.predicted.borrow(),
            every.keyframes,
            "{name}: prediction"
        );
        assert!(
            rendered < every.keyframes.len() / 2,
            "{name}: {rendered} images"
        );
        // The whole record, every field but the two wall-clock timings: `Debug` prints each f64
        // in its shortest round-trip form, so equal strings are bit-equal values. The runner
        // fills odometry, VO and fused from the VSLAM's per-frame results only for its own
        // estimator, so for the wrapped one those are compared as the results themselves.
        let fields = |r: &twin::runner::RunRecord| {
            vec![
                ("t_s", format!("{:?}", r.t_s)),
                ("truth", format!("{:?}", r.truth)),
                ("truth_v_omega", format!("{:?}", r.truth_v_omega)),
                ("truth_camera", format!("{:?}", r.truth_camera)),
                ("estimate", format!("{:?}", r.estimate)),
                ("estimate_cov", format!("{:?}", r.estimate_cov)),
                ("tracking", format!("{:?}", r.tracking)),
                ("keyframe", format!("{:?}", r.keyframe)),
                ("loops", format!("{:?}", r.loops)),
                ("loop_rejections", format!("{:?}", r.loop_rejections)),
                ("walls", format!("{:?}", r.walls)),
            ]
        };
        let differ: Vec<&str> = fields(&skipping)
            .into_iter()
            .zip(fields(&full))
            .filter(|(a, b)| a.1 != b.1)
            .map(|(a, _)| a.0)
            .collect();
        assert!(
            differ.is_empty(),
            "{name}: the records differ in {differ:?}"
        );
        assert!(
            skipping.results == every.inner.results,
            "{name}: the per-frame VSLAM results differ"
        );
        assert!(
            every.inner.results.len() == full.t_s.len() && !full.truth_camera.is_empty(),
            "{name}: the record compared is the full one"
        );
    }
}
