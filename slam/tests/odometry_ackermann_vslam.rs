//! The VSLAM on an Ackermann car (`VslamConfig::ackermann`): each encoder window that carries a
//! steering angle is predicted by `slam::odometry::AckermannModel` (bicycle yaw Δθ = Δs tan δ / L
//! with its covariance), windows without one by the differential drive's model, and a
//! differential-drive configuration ignores steering angles altogether.

use nalgebra::{Matrix3, Vector3};
use slam::odometry::{AckermannConfig, AckermannReading, DiffDriveModel, RobotGeometry};
use slam::vo::{Frame, Vslam, VslamConfig, WheelReading};
use slam::{Calibration, SlamError};

fn car() -> AckermannConfig {
    AckermannConfig {
        wheelbase_m: 0.25,
        steer_sigma_deg: 0.1,
        steer_weight: 1.0,
    }
}

fn cfg(ackermann: Option<AckermannConfig>) -> VslamConfig {
    VslamConfig {
        ackermann,
        ..VslamConfig::default()
    }
}

/// 30 frames of 4 windows: rear wheels about 20 RPM (the inner one slower), steering 20° left.
fn windows() -> Vec<Vec<WheelReading>> {
    (0..30)
        .map(|f| {
            (0..4)
                .map(|k| {
                    let j = (f * 4 + k) as f64;
                    WheelReading::new(0.1, 19.0 + 0.01 * j, 21.0 - 0.005 * j)
                        .with_steer_deg(20.0 + 0.02 * j)
                })
                .collect()
        })
        .collect()
}

fn run(cfg: VslamConfig, frames: &[Vec<WheelReading>]) -> (Vector3<f64>, Matrix3<f64>) {
    let mut v = Vslam::new(cfg, Calibration::thesis()).expect("vslam");
    let mut last = (Vector3::zeros(), Matrix3::zeros());
    for (i, w) in frames.iter().enumerate() {
        let r = v.process(&Frame {
            t_s: 0.4 * i as f64,
            image: None,
            wheels: w,
            right: None,
        });
        assert_eq!(
            r.pose, r.odometry,
            "no images: the fused pose is the odometry"
        );
        last = (r.odometry, r.odometry_cov);
    }
    last
}

#[test]
fn a_car_predicts_with_the_ackermann_model_and_its_covariance() {
    let frames = windows();
    let g = RobotGeometry {
        wheel_radius_m: 0.04,
        track_m: 0.20,
    };
    let model = car().model(g, 1.144).expect("model");
    let (mut x, mut p) = (Vector3::zeros(), Matrix3::zeros());
    for w in frames.iter().flatten() {
        let r = AckermannReading {
            wheels: WheelReading::new(w.dt_s, w.left_rpm, w.right_rpm),
            steer_deg: w.steer_deg.expect("steered"),
        };
        (x, p) = model.propagate(&x, &p, &r).expect("propagate");
    }
    let (got, cov) = run(cfg(Some(car())), &frames);
    assert!((got - x).abs().max() < 1e-12, "{got} vs {x}");
    assert!((cov - p).abs().max() < 1e-15, "{cov} vs {p}");
    // The yaw is the steering's: 120 windows of Δs tan δ / L, not the rear wheels' difference.
    let diff = run(cfg(None), &frames).0;
    let dd = DiffDriveModel::new(g, 1.144).expect("dd");
    let mut y = Vector3::zeros();
    for w in frames.iter().flatten() {
        y = DiffDriveModel::apply(&y, &dd.increment(w));
    }
    assert_eq!(diff, y, "a differential drive ignores the steering angle");
    assert!((got.z - diff.z).abs() > 0.5, "{} vs {}", got.z, diff.z);
}

#[test]
fn windows_without_a_steering_angle_fall_back_to_the_differential_drive() {
    let frames: Vec<Vec<WheelReading>> = windows()
        .into_iter()
        .map(|f| {
            f.into_iter()
                .map(|w| WheelReading {
                    steer_deg: None,
                    ..w
                })
                .collect()
        })
        .collect();
    assert_eq!(run(cfg(Some(car())), &frames), run(cfg(None), &frames));
}

#[test]
fn bad_ackermann_fields_are_errors_naming_the_field() {
    let cases = [
        (
            AckermannConfig {
                wheelbase_m: 0.0,
                ..car()
            },
            "ackermann.wheelbase_m",
        ),
        (
            AckermannConfig {
                wheelbase_m: f64::NAN,
                ..car()
            },
            "ackermann.wheelbase_m",
        ),
        (
            AckermannConfig {
                steer_sigma_deg: -1.0,
                ..car()
            },
            "ackermann.steer_sigma_deg",
        ),
        (
            AckermannConfig {
                steer_weight: 1.5,
                ..car()
            },
            "ackermann.steer_weight",
        ),
    ];
    for (a, field) in cases {
        match Vslam::new(cfg(Some(a)), Calibration::thesis()) {
            Err(SlamError::InvalidParameter { name, .. }) => assert_eq!(name, field),
            Err(e) => panic!("{field}: {e}"),
            Ok(_) => panic!("{field}: accepted"),
        }
    }
}
