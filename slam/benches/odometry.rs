//! Per-window cost of dead reckoning and of the fusion EKF (predict, rotation update, keyframe).

use nalgebra::Matrix3;
use slam::filter::{FusionConfig, OdometryFusion};
use slam::odometry::{DeadReckoning, Pose2, RobotGeometry, WheelReading};

fn main() {
    divan::main();
}

#[divan::bench]
fn dead_reckoning_update(b: divan::Bencher) {
    let mut dr = DeadReckoning::new(RobotGeometry::default(), 1.144, Pose2::default()).unwrap();
    let r = WheelReading::new(0.1, 19.5, 20.5);
    b.bench_local(|| dr.update(divan::black_box(&r)).unwrap());
}

#[divan::bench]
fn fusion_predict(b: divan::Bencher) {
    let mut f =
        OdometryFusion::new(FusionConfig::default(), Pose2::default(), Matrix3::zeros()).unwrap();
    let r = WheelReading::new(0.1, 19.5, 20.5);
    b.bench_local(|| f.predict(divan::black_box(&r)).unwrap());
}

#[divan::bench]
fn fusion_rotation_update_and_keyframe(b: divan::Bencher) {
    let mut f =
        OdometryFusion::new(FusionConfig::default(), Pose2::default(), Matrix3::zeros()).unwrap();
    let r = WheelReading::new(0.1, 19.5, 20.5);
    for _ in 0..10 {
        f.predict(&r).unwrap();
    }
    b.bench_local(|| {
        let o = f.update_rotation(divan::black_box(0.01), 0.005).unwrap();
        f.mark_keyframe().unwrap();
        o
    });
}
