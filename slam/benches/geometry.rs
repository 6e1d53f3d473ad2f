//! Two-view RANSAC speed on ~4.5k synthetic matches (80 % inliers, 0.5 px noise).
//! Anchors (OpenCV on the same kind of data): findFundamentalMat RANSAC 0.84 ms,
//! findEssentialMat (5-point) 0.48 ms.
#[path = "../tests/geometry_synth/mod.rs"]
mod geometry_synth;

use geometry_synth::*;
use nalgebra::Vector2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use slam::geometry::{ransac_essential, ransac_fundamental, RansacConfig};
use slam::Calibration;

fn main() {
    divan::main();
}

struct Data {
    u1: Vec<Vector2<f64>>,
    u2: Vec<Vector2<f64>>,
    n1: Vec<Vector2<f64>>,
    n2: Vec<Vector2<f64>>,
}

fn data() -> Data {
    let cal = Calibration::thesis();
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let (r, t) = robot_motion(0.3, 0.05);
    let s = make_scene(
        &mut rng,
        &cal,
        r,
        t,
        4500,
        0.5,
        0.2,
        Structure::Depths(1.0, 6.0),
    );
    Data {
        u1: s.x1.iter().map(|p| cal.undistort_pixel(*p)).collect(),
        u2: s.x2.iter().map(|p| cal.undistort_pixel(*p)).collect(),
        n1: s.x1.iter().map(|p| cal.pixel_to_normalized(*p)).collect(),
        n2: s.x2.iter().map(|p| cal.pixel_to_normalized(*p)).collect(),
    }
}

#[divan::bench]
fn fundamental_8pt_ransac(bencher: divan::Bencher) {
    let d = data();
    let cfg = RansacConfig {
        threshold: 1.0,
        ..Default::default()
    };
    bencher.bench(|| ransac_fundamental(divan::black_box(&d.u1), divan::black_box(&d.u2), &cfg));
}

#[divan::bench]
fn essential_5pt_ransac(bencher: divan::Bencher) {
    let d = data();
    let f = Calibration::thesis();
    let cfg = RansacConfig {
        threshold: 1.0 / (0.5 * (f.fx + f.fy)),
        ..Default::default()
    };
    bencher.bench(|| ransac_essential(divan::black_box(&d.n1), divan::black_box(&d.n2), &cfg));
}

/// One 5-point minimal solve (nullspace, action matrix, eigenvalues, roots) on 5 inliers.
#[divan::bench]
fn essential_5pt_minimal(bencher: divan::Bencher) {
    use slam::geometry::five_point::EssentialProblem;
    use slam::geometry::RansacProblem;
    let d = data();
    let p = EssentialProblem::new(&d.n1, &d.n2).expect("valid problem");
    let samples: Vec<[usize; 5]> = (0..64)
        .map(|k| std::array::from_fn(|i| (k * 37 + i * 911) % d.n1.len()))
        .collect();
    let mut k = 0;
    bencher.bench_local(|| {
        k = (k + 1) % samples.len();
        p.fit_minimal(divan::black_box(&samples[k]))
    });
}
