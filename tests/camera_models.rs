//! The simulator's camera (the truth) and the SLAM's camera model (what the robot believes) are
//! independent implementations of the same OpenCV model; they must agree to numerical precision,
//! or every estimate downstream inherits a silent bias.

use nalgebra::{Vector2, Vector3};
use sim::camera_model::CameraModel;

#[test]
fn sim_and_slam_camera_models_agree() {
    let s = sim::spec::scenario::Scenario::from_path(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/thesis_square.ron"),
    )
    .expect("scenario");
    let truth = CameraModel::from_spec(&s.camera).expect("camera");
    let cal = twin::bridge::true_calibration(&s);
    let mut worst: f64 = 0.0;
    for i in -10..=10 {
        for j in -8..=8 {
            let p = Vector3::new(i as f64 * 0.04, j as f64 * 0.04, 1.0);
            let a = truth.project(&p).expect("sim projects");
            let b = cal.project(p).expect("slam projects");
            worst = worst.max((a - b).norm());
            // And the ray the renderer shoots through a pixel comes back to that pixel.
            let uv = Vector2::new(320.0 + i as f64 * 15.0, 240.0 + j as f64 * 14.0);
            if let Some(ray) = truth.unproject(uv.x, uv.y) {
                let back = cal.project(ray).expect("in front");
                worst = worst.max((back - uv).norm());
            }
        }
    }
    println!("worst disagreement {worst:e} px");
    assert!(worst < 1e-9, "camera models disagree by {worst} px");
}
