mod geometry_synth;
use geometry_synth::*;
use nalgebra::Vector3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use slam::geometry::*;
use slam::Calibration;

#[test]
fn scratch() {
    let cal = Calibration::thesis();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for _ in 0..10 {
        let nrm = Vector3::new(rng.random_range(-0.4..0.4), rng.random_range(-0.4..0.4), 1.0).normalize();
        let d = rng.random_range(2.0..4.0);
        let b = rng.random_range(0.2..0.5);
        let (r, t) = generic_motion(&mut rng, 0.15, b);
        let s = make_scene(&mut rng, &cal, r, t, 200, 0.5, 0.2, Structure::Plane(nrm, d));
        let u1: Vec<_> = s.x1.iter().map(|p| cal.undistort_pixel(*p)).collect();
        let u2: Vec<_> = s.x2.iter().map(|p| cal.undistort_pixel(*p)).collect();
        let n1: Vec<_> = s.x1.iter().map(|p| cal.pixel_to_normalized(*p)).collect();
        let n2: Vec<_> = s.x2.iter().map(|p| cal.pixel_to_normalized(*p)).collect();
        let a: Vec<_> = (0..200).filter(|&i| s.inlier[i]).map(|i| u1[i]).collect();
        let bb: Vec<_> = (0..200).filter(|&i| s.inlier[i]).map(|i| u2[i]).collect();
        let h = dlt_homography(&a, &bb).unwrap();
        let hn = cal.k_inv() * h * cal.k();
        let p = pose_from_homography(&hn, &n1, &n2, Some(&s.inlier), Some(&nrm)).unwrap();
        let res = estimate_two_view(&s.x1, &s.x2, &cal, &cal, &TwoViewConfig { plane_normal_prior: Some([nrm.x, nrm.y, nrm.z]), ..Default::default() }).unwrap();
        println!("oracle DLT: R {:.3} t {:.3} | pipeline {:?} R {:.3} t {:.3} nin {} | |t/d| {:.3}", rot_err(&p.decomposition.r, &r).to_degrees(), dir_err(&p.t_unit, &t).to_degrees(),
           res.model, rot_err(&res.r, &r).to_degrees(), dir_err(&res.t_unit, &t).to_degrees(), res.n_inliers, t.norm()/d);
    }
}
