//! Differential-drive model: exact arc vs. fine integration, special cases, Jacobians vs.
//! finite differences (thesis Eq 2.25–2.30, 5.4–5.6).

use nalgebra::{Matrix3, Vector2, Vector3};
use slam::filter::numerical_jacobian;
use slam::odometry::model::{cosc, cosc_deriv, sinc, sinc_deriv, BodyIncrement, SMALL_ANGLE};
use slam::odometry::{DeadReckoning, DiffDriveModel, RobotGeometry, WheelReading};
use slam::se2::Se2;
use std::f64::consts::PI;

fn model() -> DiffDriveModel {
    DiffDriveModel::new(RobotGeometry::default(), 1.144).unwrap()
}

/// Integrates the continuous kinematics ẋ = v cos θ, ẏ = v sin θ, θ̇ = ω with many Euler substeps.
fn fine_integration(
    g: &RobotGeometry,
    s: Vector3<f64>,
    r: &WheelReading,
    n: usize,
) -> Vector3<f64> {
    let (ds, dth) = g.body_increment(r);
    let (v, w) = (ds / r.dt_s, dth / r.dt_s);
    let h = r.dt_s / n as f64;
    let mut x = s;
    for _ in 0..n {
        // midpoint rule
        let th = x[2] + 0.5 * w * h;
        x[0] += v * h * th.cos();
        x[1] += v * h * th.sin();
        x[2] += w * h;
    }
    x
}

#[test]
fn arc_update_matches_continuous_kinematics() {
    let m = model();
    let s = Vector3::new(0.3, -0.2, 0.7);
    for (l, r) in [
        (20.0, 20.0),
        (20.0, -20.0),
        (0.0, 20.0),
        (15.0, 25.0),
        (-5.0, 30.0),
        (20.0, 20.0 + 1e-9),
    ] {
        let rd = WheelReading::new(0.5, l, r);
        let exact = DiffDriveModel::apply(&s, &m.increment(&rd));
        let fine = fine_integration(&m.geometry, s, &rd, 20_000);
        let e = (exact - fine).abs().max();
        assert!(e < 1e-9, "({l},{r}): {e}");
    }
}

#[test]
fn arc_update_equals_icc_rotation_eq_2_30() {
    // Generic case: rotate about the ICC (Eq 2.27–2.30).
    let m = model();
    let s: Vector3<f64> = Vector3::new(1.0, 2.0, -0.4);
    let rd = WheelReading::new(1.0, 10.0, 25.0);
    let (ds, dth) = m.geometry.body_increment(&rd);
    let rho = ds / dth; // Eq 2.25 (times dt)
    let icc = Vector2::new(s[0] - rho * s[2].sin(), s[1] + rho * s[2].cos());
    let (sw, cw) = dth.sin_cos();
    let d = Vector2::new(s[0] - icc[0], s[1] - icc[1]);
    let p = Vector2::new(cw * d[0] - sw * d[1], sw * d[0] + cw * d[1]) + icc;
    let ours = DiffDriveModel::apply(&s, &m.increment(&rd));
    assert!((ours[0] - p[0]).abs() < 1e-13 && (ours[1] - p[1]).abs() < 1e-13);
    assert!((ours[2] - (s[2] + dth)).abs() < 1e-13);
}

#[test]
fn special_cases_straight_in_place_and_pivot() {
    let m = model();
    let g = m.geometry;
    let s = Vector3::new(0.0, 0.0, PI / 2.0);
    // Straight: exactly along the heading.
    let st = DiffDriveModel::apply(&s, &m.increment(&WheelReading::new(0.1, 20.0, 20.0)));
    let ds = g.metres_per_rpm_second() * 2.0;
    assert!(st[0].abs() < 1e-15 && (st[1] - ds).abs() < 1e-15 && (st[2] - PI / 2.0).abs() < 1e-15);
    // In place: no translation, Δθ = 2·Δs_wheel / l.
    let ip = DiffDriveModel::apply(&s, &m.increment(&WheelReading::new(0.1, -20.0, 20.0)));
    assert!(ip[0].abs() < 1e-15 && ip[1].abs() < 1e-15);
    assert!((ip[2] - (PI / 2.0 + 2.0 * ds / g.track_m)).abs() < 1e-14);
    // Pivot about the stopped left wheel: the left wheel contact point stays put.
    let s0 = Vector3::new(0.0, 0.0, 0.0);
    let pv = DiffDriveModel::apply(&s0, &m.increment(&WheelReading::new(1.0, 0.0, 20.0)));
    let half = g.track_m / 2.0;
    let left0 = Vector2::new(0.0, half);
    let left1 = Vector2::new(pv[0] - half * pv[2].sin(), pv[1] + half * pv[2].cos());
    assert!((left1 - left0).norm() < 1e-14, "{}", (left1 - left0).norm());
}

#[test]
fn series_branches_are_continuous() {
    // At the switch-over point the series and the closed forms agree.
    let t = SMALL_ANGLE * (1.0 - 1e-15);
    let c = SMALL_ANGLE;
    assert!((sinc(t) - sinc(c)).abs() < 1e-15);
    assert!((cosc(t) - cosc(c)).abs() < 1e-15);
    assert!((sinc_deriv(t) - sinc_deriv(c)).abs() < 1e-13);
    assert!((cosc_deriv(t) - cosc_deriv(c)).abs() < 1e-13);
    // Series against the closed forms inside the series range (closed forms accurate there to
    // ~1e-16/a²) and at 0 against the limits.
    for a in [0.049, 0.03, 0.02] {
        assert!((sinc(a) - a.sin() / a).abs() < 1e-15);
        assert!((cosc(a) - (1.0 - a.cos()) / a).abs() < 1e-14);
        assert!((sinc_deriv(a) - (a * a.cos() - a.sin()) / (a * a)).abs() < 1e-12);
        assert!((cosc_deriv(a) - (a * a.sin() - (1.0 - a.cos())) / (a * a)).abs() < 1e-12);
    }
    assert_eq!(
        (sinc(0.0), cosc(0.0), sinc_deriv(0.0), cosc_deriv(0.0)),
        (1.0, 0.0, 0.0, 0.5)
    );
}

#[test]
fn jacobians_match_finite_differences() {
    let m = model();
    for (l, r) in [
        (20.0, 20.0),
        (-20.0, 20.0),
        (12.0, 27.0),
        (0.0, 20.0),
        (20.0, 20.0 + 1e-4),
    ] {
        let rd = WheelReading::new(0.1, l, r);
        for th in [0.0, 0.9, -2.5, 3.0] {
            let s = Vector3::new(0.4, -1.1, th);
            let inc = m.increment(&rd);
            // J_s (Eq 5.4)
            let num =
                numerical_jacobian(|x: &Vector3<f64>| DiffDriveModel::apply(x, &inc), &s, 1e-6);
            let js = DiffDriveModel::jacobian_state(&s, &inc);
            assert!((num - js).abs().max() < 1e-9, "J_s ({l},{r},{th})");
            // J_i (Eq 5.5) w.r.t. the body increment (v_x, v_y, Δθ).
            let u = Vector3::new(inc.dx_m, inc.dy_m, inc.dtheta_rad);
            let f_u = |u: &Vector3<f64>| {
                let b = BodyIncrement {
                    ds_m: 0.0,
                    dtheta_rad: u[2],
                    dx_m: u[0],
                    dy_m: u[1],
                };
                DiffDriveModel::apply(&s, &b)
            };
            let num = numerical_jacobian(f_u, &u, 1e-5);
            assert!(
                (num - DiffDriveModel::jacobian_input(&s)).abs().max() < 1e-9,
                "J_i"
            );
            // Full input Jacobian w.r.t. wheel RPM: J_i G.
            let w = Vector2::new(l, r);
            let f_w = |w: &Vector2<f64>| {
                DiffDriveModel::apply(&s, &m.increment(&WheelReading::new(0.1, w[0], w[1])))
            };
            let num = numerical_jacobian(f_w, &w, 1e-4);
            let an = m.jacobian_wheels(&s, &rd);
            assert!(
                (num - an).abs().max() < 1e-10,
                "J_w ({l},{r},{th}): {}",
                (num - an).abs().max()
            );
        }
    }
}

#[test]
fn covariance_propagation_formula_and_straight_line_closed_form() {
    // Straight line along x, zero initial covariance: heading variance grows linearly,
    // σ_θ² = n (k dt σ)² · 2 / l², and σ_y² follows the discrete sum
    // Σ_j (Δs · j)²·σ_Δθ² + (Δs/2)²... checked against explicit J P Jᵀ + J_i Q J_iᵀ sums.
    let g = RobotGeometry::default();
    let sigma = 1.144;
    let mut dr = DeadReckoning::new(g, sigma, Se2::default()).unwrap();
    let n = 100;
    let rd = WheelReading::new(0.1, 20.0, 20.0);
    for _ in 0..n {
        dr.update(&rd).unwrap();
    }
    let kdt = g.metres_per_rpm_second() * 0.1;
    let var_dth = 2.0 * (kdt * sigma / g.track_m).powi(2);
    let var_ds = 0.5 * (kdt * sigma).powi(2);
    let p = dr.covariance();
    assert!((p[(2, 2)] - n as f64 * var_dth).abs() < 1e-15);
    assert!((p[(0, 0)] - n as f64 * var_ds).abs() < 1e-15);
    // y error after n steps: θ error before step j (j-1 increments) times Δs, plus the in-step
    // lateral term Δs·cosc(Δθ) ≈ Δs Δθ/2: y_n = Σ_j Δs (θ_{j-1} + Δθ_j / 2), θ_j = Σ_{i≤j} Δθ_i.
    // Var = var_dth Δs² Σ_i (n − i + ½)², i = 1..n.
    let ds = 20.0 * kdt;
    let sum: f64 = (1..=n).map(|i| (n as f64 - i as f64 + 0.5).powi(2)).sum();
    assert!((p[(1, 1)] - var_dth * ds * ds * sum).abs() < 1e-12 * p[(1, 1)]);
    assert!(p[(0, 1)].abs() < 1e-18 && p[(0, 2)].abs() < 1e-18);
    // Path length and elapsed time.
    assert!((dr.path_length_m() - n as f64 * ds).abs() < 1e-12);
    assert!((dr.elapsed_s() - 10.0).abs() < 1e-12);
    let _ = Matrix3::<f64>::zeros();
}

#[test]
fn bad_input_is_rejected_without_changing_state() {
    let mut dr = DeadReckoning::new(RobotGeometry::default(), 1.0, Se2::default()).unwrap();
    dr.update(&WheelReading::new(0.1, 20.0, 20.0)).unwrap();
    let before = dr.clone();
    assert!(dr.update(&WheelReading::new(0.1, f64::NAN, 1.0)).is_err());
    assert!(dr.update(&WheelReading::new(-0.1, 1.0, 1.0)).is_err());
    assert_eq!(dr, before);
    assert!(DeadReckoning::new(RobotGeometry::default(), -1.0, Se2::default()).is_err());
    let bad_cov = Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0);
    assert!(
        DeadReckoning::with_covariance(RobotGeometry::default(), 1.0, Se2::default(), bad_cov)
            .is_err()
    );
}
