mod geometry_synth;
use geometry_synth::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use slam::geometry::*;
use slam::Calibration;
use std::time::Instant;

#[test]
fn scratch() {
    let cal = Calibration::thesis();
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let (r, t) = robot_motion(0.3, 0.05);
    let s = make_scene(&mut rng, &cal, r, t, 4500, 0.5, 0.2, Structure::Depths(1.0, 6.0));
    let u1: Vec<_> = s.x1.iter().map(|p| cal.undistort_pixel(*p)).collect();
    let u2: Vec<_> = s.x2.iter().map(|p| cal.undistort_pixel(*p)).collect();
    let n1: Vec<_> = s.x1.iter().map(|p| cal.pixel_to_normalized(*p)).collect();
    let n2: Vec<_> = s.x2.iter().map(|p| cal.pixel_to_normalized(*p)).collect();
    let t0 = Instant::now();
    let rf = ransac_fundamental(&u1, &u2, &RansacConfig { threshold: 1.0, ..Default::default() }).unwrap();
    let t1 = Instant::now();
    let re = ransac_essential(&n1, &n2, &RansacConfig { threshold: 1.0 / 813.0, ..Default::default() }).unwrap();
    let t2 = Instant::now();
    let mut k = 0;
    for i in 0..1000 { k += five_point(&n1[i..i + 5], &n2[i..i + 5]).len(); }
    let t3 = Instant::now();
    println!("F: {:?} iters {} nin {} | E: {:?} iters {} nin {} | 5pt solver {:?}/call ({k})", t1 - t0, rf.iterations, rf.n_inliers, t2 - t1, re.iterations, re.n_inliers, (t3 - t2) / 1000);
}
