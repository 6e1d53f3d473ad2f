//! Kalman filter (Eq 3.14–3.20) and EKF (Eq 3.21–3.27) against analytic results.

use nalgebra::{
    Matrix1, Matrix2, Matrix3, Matrix3x2, RowVector2, SMatrix, Vector1, Vector2, Vector3,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use slam::filter::{mean_nees_bounds, numerical_jacobian, ExtendedKalmanFilter, KalmanFilter};
use slam::se2::wrap_angle;

/// Discrete white-noise-acceleration (constant-velocity) model with period `t` (s) and
/// acceleration noise `sa`: transition F, noise gain g, Q = g gᵀ σ_a², position measurement H.
fn constant_velocity(
    t: f64,
    sa: f64,
) -> (Matrix2<f64>, Vector2<f64>, Matrix2<f64>, RowVector2<f64>) {
    let g = Vector2::new(t * t / 2.0, t);
    let q = g * g.transpose() * (sa * sa);
    (
        Matrix2::new(1.0, t, 0.0, 1.0),
        g,
        q,
        RowVector2::new(1.0, 0.0),
    )
}

#[test]
fn scalar_random_walk_reaches_analytic_steady_state() {
    let (q, r) = (0.3, 2.0);
    let mut kf = KalmanFilter::<1>::new(Vector1::new(0.0), Matrix1::new(10.0)).unwrap();
    let mut gain = 0.0;
    for _ in 0..200 {
        kf.predict(&Matrix1::new(1.0), &Matrix1::new(q)).unwrap();
        let rep = kf
            .update(
                &Vector1::new(0.0),
                &Matrix1::new(1.0),
                &Matrix1::new(r),
                None,
            )
            .unwrap();
        gain = rep.gain[0];
    }
    let p_prior = 0.5 * (q + (q * q + 4.0 * q * r).sqrt());
    let k = p_prior / (p_prior + r);
    assert!((gain - k).abs() < 1e-12, "{gain} vs {k}");
    assert!((kf.covariance()[0] - (1.0 - k) * p_prior).abs() < 1e-12);
}

#[test]
fn constant_velocity_gain_matches_alpha_beta_steady_state() {
    // Discrete white-noise acceleration model; steady-state gain (α, β/T) with tracking index
    // λ = σ_a T² / σ_r (Kalata; Bar-Shalom et al. §6.5).
    let (t, sa, sr) = (0.1, 0.5, 0.05);
    let (f, _, q, h) = constant_velocity(t, sa);
    let mut kf = KalmanFilter::<2>::new(Vector2::zeros(), Matrix2::identity() * 100.0).unwrap();
    let mut w = Vector2::zeros();
    for _ in 0..5000 {
        kf.predict(&f, &q).unwrap();
        w = kf
            .update(&Vector1::new(0.0), &h, &Matrix1::new(sr * sr), None)
            .unwrap()
            .gain
            .column(0)
            .into_owned();
    }
    let lam = sa * t * t / sr;
    let root = (lam * lam + 8.0 * lam).sqrt();
    let alpha = -(lam * lam + 8.0 * lam - (lam + 4.0) * root) / 8.0;
    let beta = (lam * lam + 4.0 * lam - lam * root) / 4.0;
    assert!((w[0] - alpha).abs() < 1e-10, "alpha {} vs {alpha}", w[0]);
    assert!(
        (w[1] - beta / t).abs() < 1e-9,
        "beta/T {} vs {}",
        w[1],
        beta / t
    );
}

#[test]
fn static_kf_equals_batch_least_squares() {
    // x static (F = I, Q = 0); sequential updates = information-form batch posterior.
    let p0 = Matrix2::new(4.0, 0.5, 0.5, 2.0);
    let x0 = Vector2::new(1.0, -1.0);
    let mut kf = KalmanFilter::<2>::new(x0, p0).unwrap();
    let hs = [
        RowVector2::new(1.0, 2.0),
        RowVector2::new(-0.5, 1.0),
        RowVector2::new(3.0, 0.1),
    ];
    let zs = [0.7, -2.0, 4.0];
    let rs = [0.3, 0.1, 2.0];
    let mut info = p0.try_inverse().unwrap();
    let mut eta = info * x0;
    for ((h, z), r) in hs.iter().zip(zs).zip(rs) {
        kf.predict(&Matrix2::identity(), &Matrix2::zeros()).unwrap();
        kf.update(&Vector1::new(z), h, &Matrix1::new(r), None)
            .unwrap();
        info += h.transpose() * h / r;
        eta += h.transpose() * z / r;
    }
    let p = info.try_inverse().unwrap();
    let x = p * eta;
    assert!((kf.state() - x).abs().max() < 1e-12);
    assert!((kf.covariance() - p).abs().max() < 1e-12);
}

#[test]
fn constant_velocity_kf_is_consistent_and_gates_outliers() {
    let (t, sa, sr) = (0.1, 0.5, 0.05);
    let (f, g, q, h) = constant_velocity(t, sa);
    let r = Matrix1::new(sr * sr);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let na = Normal::new(0.0, sa).unwrap();
    let nr = Normal::new(0.0, sr).unwrap();
    let runs = 200;
    let mut nees = 0.0;
    for _ in 0..runs {
        let p0 = Matrix2::new(1.0, 0.0, 0.0, 1.0);
        let truth0 = Vector2::new(
            Normal::new(0.0, 1.0).unwrap().sample(&mut rng),
            Normal::new(0.0, 1.0).unwrap().sample(&mut rng),
        );
        let mut x = truth0;
        let mut kf = KalmanFilter::<2>::new(Vector2::zeros(), p0).unwrap();
        for _ in 0..50 {
            x = f * x + g * na.sample(&mut rng);
            kf.predict(&f, &q).unwrap();
            let z = x[0] + nr.sample(&mut rng);
            kf.update(&Vector1::new(z), &h, &r, Some(1e9)).unwrap();
        }
        let e = kf.state() - x;
        nees += e.dot(&(kf.covariance().try_inverse().unwrap() * e));
    }
    let nees = nees / runs as f64;
    let (lo, hi) = mean_nees_bounds(2, runs, 0.95).unwrap();
    println!("CV KF mean NEES {nees:.3} in [{lo:.3}, {hi:.3}]");
    assert!(nees > lo && nees < hi);
    // Gate: a 100σ outlier is rejected and leaves the state untouched.
    let mut kf = KalmanFilter::<2>::new(Vector2::zeros(), Matrix2::identity() * 0.01).unwrap();
    let before = kf.clone();
    let rep = kf
        .update(&Vector1::new(100.0), &h, &r, Some(6.635))
        .unwrap();
    assert!(!rep.accepted && rep.nis > 1e4);
    assert_eq!(kf, before);
    // Bad input: non-PSD R, singular S.
    assert!(kf
        .update(&Vector1::new(0.0), &h, &Matrix1::new(-1.0), None)
        .is_err());
    let mut z = KalmanFilter::<2>::new(Vector2::zeros(), Matrix2::zeros()).unwrap();
    assert!(z
        .update(&Vector1::new(0.0), &h, &Matrix1::new(0.0), None)
        .is_err());
}

/// Range–bearing to two landmarks from a planar pose (x, y, θ), with its analytic Jacobian.
fn range_bearing(s: &Vector3<f64>, lm: &Vector2<f64>) -> (Vector2<f64>, SMatrix<f64, 2, 3>) {
    let d = lm - Vector2::new(s[0], s[1]);
    let r2 = d.norm_squared();
    let r = r2.sqrt();
    let z = Vector2::new(r, wrap_angle(d[1].atan2(d[0]) - s[2]));
    let j = SMatrix::<f64, 2, 3>::new(-d[0] / r, -d[1] / r, 0.0, d[1] / r2, -d[0] / r2, -1.0);
    (z, j)
}

/// Unicycle motion with control (v dt, ω dt) and its Jacobians.
fn unicycle(s: &Vector3<f64>, u: &Vector2<f64>) -> (Vector3<f64>, Matrix3<f64>, Matrix3x2<f64>) {
    let (sn, c) = s[2].sin_cos();
    let x = Vector3::new(s[0] + u[0] * c, s[1] + u[0] * sn, s[2] + u[1]);
    let f = Matrix3::new(1.0, 0.0, -u[0] * sn, 0.0, 1.0, u[0] * c, 0.0, 0.0, 1.0);
    let b = Matrix3x2::new(c, 0.0, sn, 0.0, 0.0, 1.0);
    (x, f, b)
}

/// EKF prediction with the unicycle control `u` and process covariance `q`.
fn predict_unicycle(ekf: &mut ExtendedKalmanFilter<3>, u: &Vector2<f64>, q: &Matrix3<f64>) {
    ekf.predict(|s| unicycle(s, u).0, |s| unicycle(s, u).1, q)
        .unwrap();
}

/// EKF update with the range–bearing measurement `z` of landmark `lm` (bearing residual wrapped).
fn update_range_bearing(
    ekf: &mut ExtendedKalmanFilter<3>,
    lm: &Vector2<f64>,
    z: &Vector2<f64>,
    r: &Matrix2<f64>,
) {
    ekf.update_with_residual(
        z,
        |s| range_bearing(s, lm).0,
        |s| range_bearing(s, lm).1,
        r,
        None,
        |a, b| Vector2::new(a[0] - b[0], wrap_angle(a[1] - b[1])),
    )
    .unwrap();
}

#[test]
fn ekf_model_jacobians_match_finite_differences() {
    let lm = Vector2::new(3.0, 1.5);
    for s in [Vector3::new(0.0, 0.0, 0.3), Vector3::new(1.0, -2.0, -2.9)] {
        let num = numerical_jacobian(|x: &Vector3<f64>| range_bearing(x, &lm).0, &s, 1e-6);
        assert!((num - range_bearing(&s, &lm).1).abs().max() < 1e-9);
        let u = Vector2::new(0.2, 0.1);
        let num = numerical_jacobian(|x: &Vector3<f64>| unicycle(x, &u).0, &s, 1e-6);
        assert!((num - unicycle(&s, &u).1).abs().max() < 1e-9);
        let num = numerical_jacobian(|uu: &Vector2<f64>| unicycle(&s, uu).0, &u, 1e-6);
        assert!((num - unicycle(&s, &u).2).abs().max() < 1e-9);
    }
}

#[test]
fn ekf_with_linear_models_equals_kf() {
    let f = Matrix2::new(1.0, 0.1, 0.0, 1.0);
    let q = Matrix2::new(0.01, 0.002, 0.002, 0.03);
    let h = RowVector2::new(1.0, 0.5);
    let r = Matrix1::new(0.2);
    let mut kf = KalmanFilter::<2>::new(Vector2::new(1.0, 2.0), Matrix2::identity()).unwrap();
    let mut ekf =
        ExtendedKalmanFilter::<2>::new(Vector2::new(1.0, 2.0), Matrix2::identity()).unwrap();
    for i in 0..20 {
        let z = Vector1::new(0.3 * i as f64);
        kf.predict(&f, &q).unwrap();
        ekf.predict(|x| f * x, |_| f, &q).unwrap();
        kf.update(&z, &h, &r, None).unwrap();
        ekf.update(&z, |x| h * x, |_| h, &r, None).unwrap();
    }
    assert!((kf.state() - ekf.state()).abs().max() < 1e-12);
    assert!((kf.covariance() - ekf.covariance()).abs().max() < 1e-12);
}

#[test]
fn ekf_range_bearing_localization() {
    // Exact data: noise-free controls and measurements keep the EKF on the truth.
    // Noisy data: Monte-Carlo NEES within a loose band (EKF linearisation), errors ≪ prior.
    let lms = [
        Vector2::new(4.0, 0.0),
        Vector2::new(0.0, 4.0),
        Vector2::new(-3.0, -3.0),
    ];
    let (sr, sb) = (0.05, 0.02);
    let r = Matrix2::new(sr * sr, 0.0, 0.0, sb * sb);
    let qu = Matrix2::new(0.01f64.powi(2), 0.0, 0.0, 0.005f64.powi(2));
    let u = Vector2::new(0.1, 0.05);
    // exact
    let mut truth = Vector3::new(0.0, 0.0, 0.0);
    let mut ekf = ExtendedKalmanFilter::<3>::new(truth, Matrix3::identity() * 1e-6).unwrap();
    for _ in 0..100 {
        let (xn, _, b) = unicycle(&truth, &u);
        truth = xn;
        predict_unicycle(&mut ekf, &u, &(b * qu * b.transpose()));
        for lm in &lms {
            update_range_bearing(&mut ekf, lm, &range_bearing(&truth, lm).0, &r);
        }
    }
    let e = ekf.state() - truth;
    assert!(e.abs().max() < 1e-12, "{e}");
    // noisy
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let n01 = Normal::new(0.0, 1.0).unwrap();
    let runs = 100;
    let mut nees = 0.0;
    let mut worst = 0.0f64;
    for _ in 0..runs {
        let mut truth = Vector3::new(0.0, 0.0, 0.0);
        let p0 = Matrix3::identity() * 0.01;
        let x0 = Vector3::new(
            0.1 * n01.sample(&mut rng),
            0.1 * n01.sample(&mut rng),
            0.1 * n01.sample(&mut rng),
        );
        let mut ekf = ExtendedKalmanFilter::<3>::new(x0, p0).unwrap();
        for _ in 0..60 {
            let un = u + Vector2::new(0.01 * n01.sample(&mut rng), 0.005 * n01.sample(&mut rng));
            truth = unicycle(&truth, &un).0;
            let b = unicycle(ekf.state(), &u).2;
            predict_unicycle(&mut ekf, &u, &(b * qu * b.transpose()));
            for lm in &lms {
                let z = range_bearing(&truth, lm).0
                    + Vector2::new(sr * n01.sample(&mut rng), sb * n01.sample(&mut rng));
                update_range_bearing(&mut ekf, lm, &z, &r);
            }
        }
        let mut e = ekf.state() - truth;
        e[2] = wrap_angle(e[2]);
        worst = worst.max(e.fixed_rows::<2>(0).norm());
        nees += e.dot(&(ekf.covariance().try_inverse().unwrap() * e));
    }
    let nees = nees / runs as f64;
    println!("range-bearing EKF: mean NEES {nees:.3}, worst position error {worst:.4} m");
    assert!(nees > 2.0 && nees < 4.0);
    assert!(worst < 0.1);
}
