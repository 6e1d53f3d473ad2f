mod geometry_synth;
use geometry_synth::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use slam::geometry::fundamental::FundamentalProblem;
use slam::geometry::*;
use slam::Calibration;
use std::time::Instant;

#[test]
fn scratch() {
    let cal = Calibration::thesis();
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let (r, t) = robot_motion(0.3, 0.05);
    let s = make_scene(&mut rng, &cal, r, t, 4500, 0.5, 0.2, Structure::Depths(1.0, 6.0));
    let n1: Vec<_> = s.x1.iter().map(|p| cal.pixel_to_normalized(*p)).collect();
    let n2: Vec<_> = s.x2.iter().map(|p| cal.pixel_to_normalized(*p)).collect();
    let u1: Vec<_> = s.x1.iter().map(|p| cal.undistort_pixel(*p)).collect();
    let u2: Vec<_> = s.x2.iter().map(|p| cal.undistort_pixel(*p)).collect();
    let p = FundamentalProblem::new(&u1, &u2).unwrap();
    let f = p.fit_minimal(&[0, 1000, 2000, 3000, 4000, 500, 1500, 2500])[0];
    let mut mask = vec![false; 4500];
    let mut best = [f64::INFINITY; 5];
    for _ in 0..50 {
        let t0 = Instant::now();
        let c = p.cost(&f, 1.0, f64::INFINITY);
        let t1 = Instant::now();
        let k = p.classify(&f, 1.0, &mut mask);
        let t2 = Instant::now();
        let sols = five_point(&n1[7..12], &n2[7..12]);
        let t3 = Instant::now();
        let _ = FundamentalProblem::new(&u1, &u2).unwrap();
        let t4 = Instant::now();
        let _ = ransac_essential(&n1, &n2, &RansacConfig { threshold: 1.0 / 813.0, ..Default::default() }).unwrap();
        let t5 = Instant::now();
        std::hint::black_box((c, k, sols));
        for (j, d) in [t1 - t0, t2 - t1, t3 - t2, t4 - t3, t5 - t4].iter().enumerate() { best[j] = best[j].min(d.as_secs_f64() * 1e6); }
    }
    println!("µs: cost {:.2} classify {:.2} five_point {:.2} F::new {:.1} E ransac {:.1}", best[0], best[1], best[2], best[3], best[4]);
}
