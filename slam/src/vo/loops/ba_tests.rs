//! Tests of the loop window refinement: Jacobians against finite differences, exact data
//! (machine precision), a biased partner prior (the case it exists for), and noisy data
//! (tolerance and covariance consistency).

use super::*;
use crate::filter::numerical_jacobian;
use crate::vo::landmarks::camera_motion;
use crate::vo::loops::pnp::{planar_pnp, PnpPoint};
use nalgebra::SVector;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A wall 1.5–1.9 m ahead of camera i, seen from the loop view `u` and a partner 0.3 m
/// straight ahead (the forward-moving pair of the thesis square's first side).
fn scene(u: &Vector3<f64>, partner: &Vector3<f64>, n: usize) -> Vec<WindowPoint> {
    scene_with_relief(u, partner, n, 0.2)
}

/// The same wall with its depth varying by ±`relief_m` (0.2 m: boxes on it; 0.02 m: a flat
/// poster wall, where lateral offset and rotation are nearly confounded).
fn scene_with_relief(
    u: &Vector3<f64>,
    partner: &Vector3<f64>,
    n: usize,
    relief_m: f64,
) -> Vec<WindowPoint> {
    let mount = CameraMount::default();
    let c_i_t_c_j = camera_motion(&mount, u);
    let c_i_t_c_p = camera_motion(&mount, partner);
    (0..n)
        .map(|k| {
            let f = k as f64 / n as f64;
            let x = Vector3::new(
                -0.6 + 1.2 * f,
                0.25 * (f * 17.0).sin(),
                1.7 + relief_m * (f * 7.0).cos(),
            );
            let q = c_i_t_c_j.inverse_transform_point(&x.into()).coords;
            let r = c_i_t_c_p.inverse_transform_point(&x.into()).coords;
            WindowPoint {
                ray_i: x.normalize(),
                distance_m: x.norm(),
                obs_j: Vector2::new(q.x / q.z, q.y / q.z),
                partner: 0,
                obs_p: Vector2::new(r.x / r.z, r.y / r.z),
            }
        })
        .collect()
}

fn prior(motion: Vector3<f64>, sd_m: f64, sd_rad: f64) -> PartnerPrior {
    PartnerPrior {
        motion,
        cov: Matrix3::from_diagonal(&Vector3::new(sd_m * sd_m, sd_m * sd_m, sd_rad * sd_rad)),
    }
}

fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    (0..12).map(|_| rng.random_range(0.0..1.0)).sum::<f64>() - 6.0
}

const SIGMA: f64 = 0.5 / 816.0;

#[test]
fn landmark_jacobian_matches_finite_differences() {
    let model = Model::new(&CameraMount::default());
    let u = Vector3::new(0.1, -0.05, 0.2);
    let x = Vector3::new(0.3, -0.1, 1.7);
    let n = Vector2::new(0.05, 0.02);
    let (r0, ju, jx) = model.residual_full(&u, &x, &n).expect("in front");
    let (r1, ju1) = model.residual(&u, &x, &n).expect("in front");
    assert_eq!((r0, ju), (r1, ju1));
    let f = |v: &Vector3<f64>| model.residual(&u, v, &n).expect("in front").0;
    let worst = (numerical_jacobian(f, &x, 1e-6) - jx).abs().max();
    assert!(worst < 1e-8, "∂r/∂X vs finite differences: {worst}");
}

/// Exact observations, distances started 5 % off, the loop motion started 2 cm / 2° off: the
/// truth to machine precision.
#[test]
fn exact_data_recovers_motion_partner_and_structure() {
    let u = Vector3::new(-0.005, -0.047, -0.35);
    let v = Vector3::new(0.3, 0.004, 0.01);
    let mut pts = scene(&u, &v, 80);
    let truth: Vec<f64> = pts.iter().map(|p| p.distance_m).collect();
    for (k, p) in pts.iter_mut().enumerate() {
        p.distance_m *= if k % 2 == 0 { 1.05 } else { 0.95 };
    }
    let start = u + Vector3::new(0.02, 0.0, 0.035);
    let fit = refine_window(
        &CameraMount::default(),
        &start,
        &[prior(v, 0.01, 0.01)],
        &pts,
        SIGMA,
    )
    .expect("fit");
    assert!((fit.motion - u).norm() < 1e-9, "{:?} vs {u:?}", fit.motion);
    assert!((fit.partners[0] - v).norm() < 1e-9, "{:?}", fit.partners[0]);
    let worst = fit
        .distances_m
        .iter()
        .zip(&truth)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-9, "distance error {worst}");
    assert!(fit.variance_factor < 1e-12);
}

/// The partner prior's heading is 0.4° off (the odometry's error between two keyframes) and
/// the landmarks were triangulated with it. PnP on those landmarks is off by centimetres along
/// the lateral/rotation direction; the window refinement, free to move the partner, is not.
#[test]
fn biased_partner_prior_is_corrected_by_the_images() {
    let mount = CameraMount::default();
    let u = Vector3::new(-0.005, -0.047, -0.35);
    let v = Vector3::new(0.3, 0.0, 0.0);
    let v_odo = Vector3::new(0.3, 0.0, 0.4f64.to_radians());
    let mut pts = scene(&u, &v, 100);
    // Re-triangulate every landmark with the biased pose: the distance that makes camera i's
    // ray meet the partner's observation ray in the least-squares sense.
    let c_i_t_c_p = camera_motion(&mount, &v_odo);
    for p in pts.iter_mut() {
        let f2 = c_i_t_c_p.rotation * Vector3::new(p.obs_p.x, p.obs_p.y, 1.0);
        let a = nalgebra::Matrix3x2::from_columns(&[p.ray_i, -f2]);
        let dd = (a.transpose() * a)
            .try_inverse()
            .expect("rays not parallel")
            * a.transpose()
            * c_i_t_c_p.translation.vector;
        p.distance_m = dd.x;
    }
    let fixed: Vec<PnpPoint> = pts
        .iter()
        .map(|p| PnpPoint {
            p_c: p.ray_i * p.distance_m,
            sigma_depth_m: 0.0,
            obs: p.obs_j,
        })
        .collect();
    let pnp = planar_pnp(&mount, &fixed, u.z, SIGMA, 1e6).expect("pnp");
    let fit = refine_window(
        &mount,
        &pnp.motion,
        &[prior(v_odo, 0.005, 1f64.to_radians())],
        &pts,
        SIGMA,
    )
    .expect("fit");
    let (e_pnp, e_fit) = (pnp.motion - u, fit.motion - u);
    println!("PnP error {e_pnp:?}, window error {e_fit:?}");
    assert!(
        e_pnp.xy().norm() > 0.01,
        "PnP on the tilted landmarks should be visibly off: {e_pnp:?}"
    );
    assert!(
        e_fit.xy().norm() < 1e-3 && e_fit.z.abs().to_degrees() < 0.02,
        "window error {e_fit:?} (PnP {e_pnp:?})"
    );
    assert!(
        (fit.partners[0].z - v.z).abs().to_degrees() < 0.01,
        "partner heading {}°",
        fit.partners[0].z.to_degrees()
    );
}

/// 0.5 px noise in both views, priors drawn from their own covariance, distances started 3 %
/// off: the motion within 5 mm / 0.1° on every trial, and a mean NEES consistent with 3.
#[test]
fn noisy_windows_meet_tolerance_and_covariance_is_consistent() {
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    let trials = 40;
    let mut nees = 0.0;
    for t in 0..trials {
        let u = Vector3::new(
            0.03 * (t as f64).cos(),
            0.05 * (t as f64).sin(),
            -0.35 + 0.01 * t as f64,
        );
        let v = Vector3::new(0.3, 0.01 * (t as f64 * 0.7).sin(), 0.01);
        let mut pts = scene(&u, &v, 120);
        for p in pts.iter_mut() {
            p.obs_j += Vector2::new(gauss(&mut rng), gauss(&mut rng)) * SIGMA;
            p.obs_p += Vector2::new(gauss(&mut rng), gauss(&mut rng)) * SIGMA;
            p.distance_m *= 1.0 + 0.03 * gauss(&mut rng);
        }
        let (sd_m, sd_rad) = (0.004, 0.3f64.to_radians());
        let noisy_v = v + Vector3::new(
            sd_m * gauss(&mut rng),
            sd_m * gauss(&mut rng),
            sd_rad * gauss(&mut rng),
        );
        let fit = refine_window(
            &CameraMount::default(),
            &Vector3::new(0.0, 0.0, u.z),
            &[prior(noisy_v, sd_m, sd_rad)],
            &pts,
            SIGMA,
        )
        .expect("fit");
        let e = fit.motion - u;
        assert!(
            e.xy().norm() < 0.005 && e.z.abs().to_degrees() < 0.1,
            "trial {t}: error {e:?}"
        );
        nees += (e.transpose() * fit.cov.try_inverse().expect("cov") * e)[0];
    }
    let mean = nees / trials as f64;
    let (lo, hi) = crate::filter::mean_nees_bounds(3, trials, 0.95).expect("band");
    println!("mean NEES {mean:.3}, 95 % band [{lo:.3}, {hi:.3}]");
    assert!(
        mean > lo && mean < hi,
        "mean NEES {mean} outside [{lo}, {hi}]"
    );
}

#[test]
fn bad_input_is_refused() {
    let u = Vector3::new(0.0, 0.0, -0.3);
    let v = Vector3::new(0.3, 0.0, 0.0);
    let pts = scene(&u, &v, 10);
    let m = CameraMount::default();
    let p = [prior(v, 0.01, 0.01)];
    assert!(refine_window(&m, &u, &p, &pts[..2], SIGMA).is_none());
    assert!(refine_window(&m, &u, &[], &pts, SIGMA).is_none());
    assert!(refine_window(&m, &u, &p, &pts, 0.0).is_none());
    let singular = [PartnerPrior {
        motion: v,
        cov: Matrix3::zeros(),
    }];
    assert!(refine_window(&m, &u, &singular, &pts, SIGMA).is_none());
}

/// The model-error sensitivities are derivatives of the refined motion with respect to the
/// amplitude of each error field: they equal central finite differences of the whole
/// refinement (loop-view and partner-view fields), and on a flat poster wall the quadratic
/// field moves the motion mostly along the lateral/rotation direction.
#[test]
fn model_error_sensitivities_match_finite_differences() {
    let u = Vector3::new(-0.005, -0.047, -0.05);
    let v = Vector3::new(0.3, 0.0, 0.0);
    let pts = scene_with_relief(&u, &v, 120, 0.02);
    let m = CameraMount::default();
    let p = [prior(v, 0.003, 0.3f64.to_radians())];
    let fit = refine_window(&m, &u, &p, &pts, SIGMA).expect("fit");
    assert_eq!(fit.sensitivities.len(), 14);
    // The refined motion as a function of the 14 field amplitudes (loop view, then partner).
    let solve = |a: &SVector<f64, 14>| {
        let moved: Vec<WindowPoint> = pts
            .iter()
            .map(|q| {
                let mut q = *q;
                let (fj, fp) = (systematic_fields(&q.obs_j), systematic_fields(&q.obs_p));
                for k in 0..7 {
                    q.obs_j += fj[k] * a[k];
                    q.obs_p += fp[k] * a[k + 7];
                }
                q
            })
            .collect();
        refine_window(&m, &u, &p, &moved, SIGMA)
            .expect("fit")
            .motion
    };
    let fd = numerical_jacobian(solve, &SVector::zeros(), 0.01 / 816.0);
    let mut worst: f64 = 0.0;
    for k in 0..14 {
        let s = fit.sensitivities[k];
        worst = worst.max((fd.column(k) - s).norm() / s.norm().max(1e-3));
    }
    println!("worst relative sensitivity error {worst:.2e}");
    assert!(worst < 1e-3, "sensitivity vs finite differences: {worst}");
    // x² field in the loop view: lateral metres per radian of heading ≈ the wall distance.
    let s = fit.sensitivities[4];
    assert!(
        (s.y / s.z).abs() > 1.0 && (s.y / s.z).abs() < 2.5,
        "quadratic-field sensitivity {s:?}"
    );
    let c0 = fit.cov;
    let c = fit.covariance_with_model_error(1.0 / 816.0);
    assert!(c[(1, 1)] > c0[(1, 1)] && (c - c.transpose()).norm() < 1e-18);
}
