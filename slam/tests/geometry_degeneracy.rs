//! Degenerate configurations: planar scenes (GRIC must choose H), general scenes (GRIC must
//! choose F), pure rotations (flagged), adversarial inputs (typed errors).
mod geometry_synth;

use geometry_synth::*;
use nalgebra::{Matrix3, Vector2, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use slam::geometry::{estimate_two_view, ModelKind, Solver, TwoViewConfig};
use slam::{Calibration, SlamError};

const TRIALS: usize = 100;
/// Image noise of every scene here (px).
const NOISE_PX: f64 = 0.5;

/// `n` correspondences of points 1–4 m deep under the motion (`r`, `t`) in the thesis camera,
/// [`NOISE_PX`] noise, a fraction `outlier_frac` of outliers.
fn depth_scene(
    rng: &mut ChaCha8Rng,
    r: Matrix3<f64>,
    t: Vector3<f64>,
    n: usize,
    outlier_frac: f64,
) -> Scene {
    let (cal, depths) = (Calibration::thesis(), Structure::Depths(1.0, 4.0));
    make_scene(rng, &cal, r, t, n, NOISE_PX, outlier_frac, depths)
}

/// The default two-view configuration with RANSAC seed `seed`.
fn seeded(seed: u64) -> TwoViewConfig {
    TwoViewConfig {
        seed,
        ..Default::default()
    }
}

#[test]
fn gric_chooses_h_for_planar_scenes_and_f_for_general_ones() {
    let cal = Calibration::thesis();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (mut chose_h, mut pose_ok, mut worst_r) = (0, 0, 0.0_f64);
    let mut t_errs = Vec::new();
    for trial in 0..TRIALS {
        // A wall-like oblique plane 2–4 m ahead, generic motion.
        let nrm = Vector3::new(
            rng.random_range(-0.4..0.4),
            rng.random_range(-0.4..0.4),
            1.0,
        )
        .normalize();
        let d = rng.random_range(2.0..4.0);
        let b = rng.random_range(0.2..0.5);
        let (r, t) = generic_motion(&mut rng, 0.15, b);
        let s = make_scene(
            &mut rng,
            &cal,
            r,
            t,
            200,
            NOISE_PX,
            0.2,
            Structure::Plane(nrm, d),
        );
        let cfg = TwoViewConfig {
            plane_normal_prior: Some([nrm.x, nrm.y, nrm.z]),
            ..seeded(trial as u64)
        };
        let res = estimate_two_view(&s.x1, &s.x2, &cal, &cal, &cfg).unwrap();
        if res.model == ModelKind::Homography {
            chose_h += 1;
            let (er, et) = (
                rot_err(&res.r, &r).to_degrees(),
                dir_err(&res.t_unit, &t).to_degrees(),
            );
            worst_r = worst_r.max(er);
            t_errs.push(et);
            pose_ok += (er < 0.5) as usize;
        }
    }
    let (mut chose_f, mut flagged) = (0, 0);
    for trial in 0..TRIALS {
        let b = rng.random_range(0.2..0.5);
        let (r, t) = generic_motion(&mut rng, 0.15, b);
        let s = depth_scene(&mut rng, r, t, 200, 0.2);
        let res = estimate_two_view(&s.x1, &s.x2, &cal, &cal, &seeded(trial as u64)).unwrap();
        chose_f += (res.model == ModelKind::Fundamental) as usize;
        flagged += res.pure_rotation as usize;
    }
    let (tm, tw) = median_max(&t_errs);
    println!(
        "GRIC: planar → H in {chose_h}/{TRIALS} (R within 0.5° in {pose_ok}, worst R {worst_r:.3}°; t direction median {tm:.3}° worst {tw:.3}°); general → F in {chose_f}/{TRIALS}; false pure-rotation flags {flagged}"
    );
    assert!(chose_h >= 95 && pose_ok >= 95 * chose_h / 100);
    assert!(tm < 1.5 && tw < 8.0);
    assert!(chose_f >= 95 && flagged == 0);
}

#[test]
fn pure_rotation_is_flagged() {
    let cal = Calibration::thesis();
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let (mut flagged, mut worst_r) = (0, 0.0_f64);
    let mut parallax = Vec::new();
    for trial in 0..TRIALS {
        let r = random_rotation(&mut rng, 0.1);
        let s = depth_scene(&mut rng, r, Vector3::zeros(), 200, 0.2);
        let res = estimate_two_view(&s.x1, &s.x2, &cal, &cal, &seeded(trial as u64)).unwrap();
        parallax.push(res.median_parallax_deg);
        if res.pure_rotation {
            flagged += 1;
            assert_eq!(res.t_unit, Vector3::zeros());
            worst_r = worst_r.max(rot_err(&res.r, &r).to_degrees());
        }
    }
    let (pm, pw) = median_max(&parallax);
    println!("pure rotation: flagged {flagged}/{TRIALS}, worst R {worst_r:.4}°, parallax median {pm:.4}° worst {pw:.4}°");
    assert!(flagged >= 95 && worst_r < 0.1);
}

#[test]
fn adversarial_inputs_give_typed_errors() {
    let cal = Calibration::thesis();
    let cfg = TwoViewConfig::default();
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let (r, t) = robot_motion(0.1, 0.05);
    let s = depth_scene(&mut rng, r, t, 100, 0.0);
    // Too few.
    for solver in [Solver::EightPointF, Solver::FivePointE, Solver::Gric] {
        let c = TwoViewConfig { solver, ..cfg };
        let e = estimate_two_view(&s.x1[..4], &s.x2[..4], &cal, &cal, &c).unwrap_err();
        assert!(matches!(e, SlamError::TooFewPoints { got: 4, .. }), "{e:?}");
    }
    // NaN.
    let mut x1 = s.x1.clone();
    x1[3].x = f64::NAN;
    assert!(matches!(
        estimate_two_view(&x1, &s.x2, &cal, &cal, &cfg),
        Err(SlamError::NonFinite(_))
    ));
    // Coincident.
    let same = vec![Vector2::new(100.0, 200.0); 50];
    assert_eq!(
        estimate_two_view(&same, &s.x2[..50], &cal, &cal, &cfg),
        Err(SlamError::Degenerate("coincident points"))
    );
    // Collinear.
    let line: Vec<_> = (0..50)
        .map(|i| Vector2::new(10.0 + 10.0 * i as f64, 20.0 + 5.0 * i as f64))
        .collect();
    assert_eq!(
        estimate_two_view(&line, &s.x2[..50], &cal, &cal, &cfg),
        Err(SlamError::Degenerate("collinear points"))
    );
    // All outliers: independent random points in both images.
    let mut no_consensus = 0;
    for trial in 0..20 {
        let a: Vec<_> = (0..200)
            .map(|_| Vector2::new(rng.random_range(0.0..640.0), rng.random_range(0.0..480.0)))
            .collect();
        let b: Vec<_> = (0..200)
            .map(|_| Vector2::new(rng.random_range(0.0..640.0), rng.random_range(0.0..480.0)))
            .collect();
        for solver in [Solver::EightPointF, Solver::FivePointE, Solver::Gric] {
            let c = TwoViewConfig {
                solver,
                seed: trial,
                ..cfg
            };
            match estimate_two_view(&a, &b, &cal, &cal, &c) {
                Err(SlamError::NoConsensus { .. }) => no_consensus += 1,
                other => println!("all-outlier trial {trial} {solver:?}: {other:?}"),
            }
        }
    }
    println!("all outliers: NoConsensus in {no_consensus}/60");
    assert_eq!(no_consensus, 60);
    // Mismatched lengths and a bad calibration.
    assert!(matches!(
        estimate_two_view(&s.x1[..10], &s.x2[..11], &cal, &cal, &cfg),
        Err(SlamError::InvalidParameter { .. })
    ));
    let bad = Calibration { fx: -1.0, ..cal };
    assert!(matches!(
        estimate_two_view(&s.x1, &s.x2, &bad, &cal, &cfg),
        Err(SlamError::InvalidParameter { .. })
    ));
}

#[test]
fn same_input_and_seed_give_identical_output() {
    let cal = Calibration::thesis();
    let mut rng = ChaCha8Rng::seed_from_u64(14);
    let (r, t) = robot_motion(0.08, 0.03);
    let s = depth_scene(&mut rng, r, t, 200, 0.3);
    for solver in [Solver::EightPointF, Solver::FivePointE, Solver::Gric] {
        let cfg = TwoViewConfig {
            solver,
            ..seeded(5)
        };
        let a = estimate_two_view(&s.x1, &s.x2, &cal, &cal, &cfg).unwrap();
        let b = estimate_two_view(&s.x1, &s.x2, &cal, &cal, &cfg).unwrap();
        assert_eq!(a, b);
    }
}
