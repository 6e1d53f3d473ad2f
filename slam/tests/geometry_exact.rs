//! Exact synthetic data: every estimator must be right to near machine precision.
mod geometry_synth;

use geometry_synth::*;
use nalgebra::{Matrix3, Vector2, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use slam::geometry::{
    correct_essential, decompose_homography, eight_point, essential_from_fundamental, five_point,
    pose_from_homography, recover_pose, skew,
};
use slam::Calibration;

fn pinhole() -> Calibration {
    Calibration {
        dist: [0.0; 5],
        ..Calibration::thesis()
    }
}

fn normalized(cal: &Calibration, x: &[Vector2<f64>]) -> Vec<Vector2<f64>> {
    x.iter().map(|p| cal.pixel_to_normalized(*p)).collect()
}

#[test]
fn eight_point_f_is_exact_and_pose_recovered() {
    let cal = pinhole();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let (mut worst_ep, mut worst_r, mut worst_t) = (0.0_f64, 0.0_f64, 0.0_f64);
    for trial in 0..50 {
        let (r, t) = if trial % 2 == 0 {
            generic_motion(&mut rng, 0.3, 0.5)
        } else {
            robot_motion(0.05 + 0.001 * trial as f64, 0.03)
        };
        let s = make_scene(
            &mut rng,
            &cal,
            r,
            t,
            30,
            0.0,
            0.0,
            Structure::Depths(1.0, 4.0),
        );
        let n = if trial % 3 == 0 { 8 } else { 30 };
        let f = eight_point(&s.x1[..n], &s.x2[..n]).unwrap();
        for (a, b) in s.x1.iter().zip(&s.x2) {
            let (a, b) = (a.push(1.0), b.push(1.0));
            worst_ep = worst_ep.max((b.transpose() * f * a)[0].abs() / (a.norm() * b.norm()));
        }
        let e = correct_essential(&essential_from_fundamental(&f, &cal.k(), &cal.k())).unwrap();
        let pose =
            recover_pose(&e, &normalized(&cal, &s.x1), &normalized(&cal, &s.x2), None).unwrap();
        assert_eq!(pose.n_in_front, s.x1.len());
        worst_r = worst_r.max(rot_err(&pose.r, &r));
        worst_t = worst_t.max(dir_err(&pose.t_unit, &t));
        // Triangulated points reproduce the scene up to the scale ‖t‖.
        let p = pose.points[0].unwrap() * t.norm();
        let q = r * p + t;
        assert!((q.xy() / q.z - cal.pixel_to_normalized(s.x2[0])).norm() < 1e-9);
    }
    println!("8-point exact: max |x2ᵀFx1|/(|x1||x2|) = {worst_ep:.2e}, R err {worst_r:.2e} rad, t err {worst_t:.2e} rad");
    assert!(worst_ep < 1e-9);
    assert!(worst_r < 1e-6 && worst_t < 1e-6);
}

#[test]
fn five_point_contains_the_exact_solution() {
    let cal = pinhole();
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let (mut worst_r, mut worst_t, mut worst_e) = (0.0_f64, 0.0_f64, 0.0_f64);
    let mut n_sols = 0;
    for trial in 0..100 {
        let (r, t) = if trial % 2 == 0 {
            generic_motion(&mut rng, 0.3, 0.5)
        } else {
            robot_motion(0.05, 0.05)
        };
        let s = make_scene(
            &mut rng,
            &cal,
            r,
            t,
            20,
            0.0,
            0.0,
            Structure::Depths(1.0, 4.0),
        );
        let (x1, x2) = (normalized(&cal, &s.x1), normalized(&cal, &s.x2));
        let sols = five_point(&x1[..5], &x2[..5]);
        n_sols += sols.len();
        let e_true = skew(&t) * r;
        let e_true = e_true / e_true.norm();
        let best = sols
            .iter()
            .min_by(|a, b| {
                let da = (*a - e_true).norm().min((*a + e_true).norm());
                let db = (*b - e_true).norm().min((*b + e_true).norm());
                da.total_cmp(&db)
            })
            .expect("at least one solution");
        worst_e = worst_e.max((best - e_true).norm().min((best + e_true).norm()));
        let pose = recover_pose(best, &x1, &x2, None).unwrap();
        worst_r = worst_r.max(rot_err(&pose.r, &r));
        worst_t = worst_t.max(dir_err(&pose.t_unit, &t));
    }
    println!(
        "5-point exact: mean {:.1} real solutions, E err {worst_e:.2e}, R err {worst_r:.2e} rad, t err {worst_t:.2e} rad",
        n_sols as f64 / 100.0
    );
    assert!(worst_e < 1e-8 && worst_r < 1e-6 && worst_t < 1e-6);
}

#[test]
fn homography_decomposition_is_exact_on_a_plane() {
    let cal = pinhole();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let (mut worst_r, mut worst_t, mut worst_n, mut ambiguous) = (0.0_f64, 0.0_f64, 0.0_f64, 0);
    for trial in 0..50 {
        // Oblique plane in front of the camera; generic motion.
        let nrm =
            Vector3::new(0.3 * (trial as f64).sin(), -0.4 + 0.01 * trial as f64, 1.0).normalize();
        let d = 3.0;
        let (r, t) = generic_motion(&mut rng, 0.2, 0.4);
        let s = make_scene(&mut rng, &cal, r, t, 40, 0.0, 0.0, Structure::Plane(nrm, d));
        let (x1, x2) = (normalized(&cal, &s.x1), normalized(&cal, &s.x2));
        let h_true: Matrix3<f64> = r + t * nrm.transpose() / d;
        let cands = decompose_homography(&(h_true * 2.7));
        // The true decomposition is among the candidates.
        let hit = cands.iter().any(|c| {
            rot_err(&c.r, &r) < 1e-9
                && (c.t_over_d - t / d).norm() < 1e-9
                && (c.n - nrm).norm() < 1e-9
        });
        if !hit {
            let svd = (h_true * 2.7).svd(false, false);
            for c in &cands {
                println!(
                    "cand R err {:.3e} t {:?} n {:?}",
                    rot_err(&c.r, &r),
                    c.t_over_d,
                    c.n
                );
            }
            println!(
                "true t/d {:?} n {:?} sv {:?}",
                t / d,
                nrm,
                svd.singular_values
            );
        }
        assert!(hit, "trial {trial}: true decomposition not found");
        let pose = pose_from_homography(&(h_true * -1.3), &x1, &x2, None, Some(&nrm)).unwrap();
        ambiguous += pose.ambiguous as usize;
        worst_r = worst_r.max(rot_err(&pose.decomposition.r, &r));
        worst_t = worst_t.max(dir_err(&pose.t_unit, &t));
        worst_n = worst_n.max((pose.decomposition.n - nrm).norm());
    }
    println!(
        "homography exact: R err {worst_r:.2e} rad, t err {worst_t:.2e} rad, n err {worst_n:.2e}"
    );
    assert!(worst_r < 1e-6 && worst_t < 1e-6 && worst_n < 1e-6 && ambiguous == 0);
}
