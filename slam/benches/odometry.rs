//! Per-window cost of dead reckoning and of the fusion EKF (predict, heading-change update,
//! keyframe clone reset).

use nalgebra::{Matrix3, Vector3};
use slam::odometry::{DeadReckoning, DiffDriveModel, RobotGeometry, WheelReading};
use slam::se2::Se2;
use slam::vo::fusion::HeadingFusion;

fn main() {
    divan::main();
}

/// The fusion filter at the origin with the thesis encoder model and a 99 % gate.
fn fusion() -> (HeadingFusion, DiffDriveModel) {
    let f = HeadingFusion::with_gate_probability(Vector3::zeros(), Matrix3::zeros(), 0.99).unwrap();
    (
        f,
        DiffDriveModel::new(RobotGeometry::default(), 1.144).unwrap(),
    )
}

#[divan::bench]
fn dead_reckoning_update(b: divan::Bencher) {
    let mut dr = DeadReckoning::new(RobotGeometry::default(), 1.144, Se2::default()).unwrap();
    let r = WheelReading::new(0.1, 19.5, 20.5);
    b.bench_local(|| dr.update(divan::black_box(&r)).unwrap());
}

#[divan::bench]
fn fusion_predict(b: divan::Bencher) {
    let (mut f, m) = fusion();
    let r = WheelReading::new(0.1, 19.5, 20.5);
    b.bench_local(|| f.predict_reading(&m, divan::black_box(&r)).unwrap());
}

#[divan::bench]
fn fusion_rotation_update_and_keyframe(b: divan::Bencher) {
    let (mut f, m) = fusion();
    let r = WheelReading::new(0.1, 19.5, 20.5);
    for _ in 0..10 {
        f.predict_reading(&m, &r).unwrap();
    }
    b.bench_local(|| {
        let o = f.update_heading_change(divan::black_box(0.01), 0.005 * 0.005);
        f.reset_clone();
        o
    });
}
