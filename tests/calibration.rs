//! Calibration issue, tests 2 and 3: calibrate the thesis camera from the rendered calibration
//! scenario (pixel noise σ = 1 gray level) and compare with the truth; then run thesis_square
//! with the estimated calibration.

use std::path::Path;

use slam::calib::{calibrate, DistortionModel};
use twin::calibration_scene::{render_views, CalibrationScene};
use twin::cmd::calibrate::detect_all;
use twin::runner::report::report;
use twin::runner::{run_vslam, RunOptions};

fn estimated() -> (slam::Calibration, slam::Calibration, f64) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/calibration.ron");
    let scene = CalibrationScene::load(Some(&path)).expect("scene");
    let images = render_views(&scene).expect("render");
    let (views, rejected) = detect_all(&images, &scene.pattern());
    assert!(rejected.is_empty(), "rejected views: {rejected:?}");
    assert!(
        views.len() >= 9,
        "the thesis used nine views; got {}",
        views.len()
    );
    let res = calibrate(
        &scene.pattern(),
        &views,
        640,
        480,
        DistortionModel::default(),
    )
    .expect("calibrates");
    (res.calibration, scene.true_calibration(), res.rms_px)
}

#[test]
fn rendered_checkerboards_recover_the_thesis_camera() {
    let (c, t, rms) = estimated();
    println!(
        "estimated fx {:.4} (true {:.4}), fy {:.4} ({:.4}), cx {:.4} ({:.4}), cy {:.4} ({:.4}), k1 {:.5} ({}), k2 {:.5} ({}), rms {:.4} px",
        c.fx, t.fx, c.fy, t.fy, c.cx, t.cx, c.cy, t.cy, c.dist[0], t.dist[0], c.dist[1], t.dist[1], rms
    );
    assert!((c.fx / t.fx - 1.0).abs() <= 1e-3, "fx {}", c.fx);
    assert!((c.fy / t.fy - 1.0).abs() <= 1e-3, "fy {}", c.fy);
    assert!((c.cx - t.cx).abs() <= 0.5, "cx {}", c.cx);
    assert!((c.cy - t.cy).abs() <= 0.5, "cy {}", c.cy);
    assert!((c.dist[0] - t.dist[0]).abs() <= 0.005, "k1 {}", c.dist[0]);
    assert!((c.dist[1] - t.dist[1]).abs() <= 0.05, "k2 {}", c.dist[1]);
    assert!(rms <= 0.05, "reprojection RMS {rms} px");
}

#[test]
fn thesis_square_with_the_estimated_calibration_stays_within_10_percent() {
    let (est, _, _) = estimated();
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/thesis_square.ron");
    let mut with_true = Vec::new();
    let mut with_est = Vec::new();
    for seed in [1u64, 2, 3] {
        let s = sim::spec::scenario::Scenario::from_path(&path).expect("scenario");
        let a = report(
            &run_vslam(
                s.clone(),
                &RunOptions {
                    seed: Some(seed),
                    ..Default::default()
                },
            )
            .expect("run"),
            10,
        );
        let b = report(
            &run_vslam(
                s,
                &RunOptions {
                    seed: Some(seed),
                    calibration: Some(est),
                    ..Default::default()
                },
            )
            .expect("run"),
            10,
        );
        with_true.push(a.ate_rmse_m);
        with_est.push(b.ate_rmse_m);
    }
    let (mt, me) = (
        with_true.iter().sum::<f64>() / 3.0,
        with_est.iter().sum::<f64>() / 3.0,
    );
    println!("ATE with true calibration {with_true:.4?} (mean {mt:.4}), estimated {with_est:.4?} (mean {me:.4})");
    assert!(
        me <= 1.1 * mt + 1e-4,
        "estimated calibration ATE {me} vs true {mt}"
    );
}

/// `twin calibrate --views-out`'s `views.json` describes its images: the board corners moved by
/// each view's true pose and projected with the true camera land on the corners the twin's own
/// detector finds in the noise-free renders (nearest-corner RMS; real_clients.sh check 14 does
/// the same with OpenCV).
#[test]
fn views_truth_projects_onto_the_detected_corners() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/calibration.ron");
    let mut scene = CalibrationScene::load(Some(&path)).expect("scene");
    scene.camera.pixel_noise_sigma = 0.0;
    scene.views.truncate(3);
    let images = render_views(&scene).expect("render");
    let (views, rejected) = detect_all(&images, &scene.pattern());
    assert!(rejected.is_empty(), "rejected views: {rejected:?}");
    let cal = scene.true_calibration();
    let corners = scene.board_corners();
    assert_eq!(corners.len(), 9 * 6);
    for (k, (v, found)) in scene.views.iter().zip(&views).enumerate() {
        let c_t_b = CalibrationScene::board_in_camera(v);
        let proj: Vec<_> = corners
            .iter()
            .map(|p| cal.project((c_t_b * p).coords).expect("in front"))
            .collect();
        let sq: f64 = found
            .iter()
            .map(|f| {
                proj.iter()
                    .map(|p| (f - p).norm_squared())
                    .fold(f64::INFINITY, f64::min)
            })
            .sum();
        let rms = (sq / found.len() as f64).sqrt();
        println!("view {k}: detected vs projected truth RMS {rms:.4} px");
        assert_eq!(found.len(), proj.len());
        assert!(rms < 0.1, "view {k}: RMS {rms} px (measured 0.041–0.052)");
    }
    let json = scene.views_truth_json();
    assert_eq!(json["views"].as_array().map(Vec::len), Some(3));
    assert_eq!(json["views"][2]["file"], "view02.png");
    assert_eq!(json["fx"], cal.fx);
    assert_eq!(json["t_cam_board_m"], serde_json::Value::Null);
    assert_eq!(
        json["views"][0]["t_cam_board_m"][2].as_f64(),
        Some(scene.views[0].distance_m)
    );
}
