use super::*;
use crate::spec::robot::STEER_RESOLUTION_DEG;

fn spec() -> AckermannSpec {
    AckermannSpec {
        wheelbase_m: 0.25,
        max_steer_deg: 30.0,
        steer_rate_deg_s: 60.0,
        steer_resolution_deg: STEER_RESOLUTION_DEG,
        steer_sigma_deg: 0.0,
    }
}

/// The bicycle ODE ẋ = v cos θ, ẏ = v sin θ, θ̇ = v tan δ / L by classical RK4 with `n`
/// substeps, δ and v held (as over one physics step).
fn rk4(p: Pose2, v: f64, delta: f64, l: f64, dt: f64, n: usize) -> Pose2 {
    let f = |th: f64| (v * th.cos(), v * th.sin(), v * delta.tan() / l);
    let h = dt / n as f64;
    let (mut x, mut y, mut th) = (p.x_m, p.y_m, p.theta_rad);
    for _ in 0..n {
        let k1 = f(th);
        let k2 = f(th + 0.5 * h * k1.2);
        let k3 = f(th + 0.5 * h * k2.2);
        let k4 = f(th + h * k3.2);
        x += h / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
        y += h / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
        th += h / 6.0 * (k1.2 + 2.0 * k2.2 + 2.0 * k3.2 + k4.2);
    }
    Pose2 {
        x_m: x,
        y_m: y,
        theta_rad: th,
    }
}

#[test]
fn steady_steering_drives_the_circle_of_radius_l_over_tan_delta() {
    let (l, delta) = (0.25, 20f64.to_radians());
    let r = l / delta.tan();
    let mut p = Pose2::default();
    for _ in 0..5000 {
        p = bicycle_update(p, 0.0002, delta, l);
    }
    // 1 m of arc: θ = 1/R, x = R sin θ, y = R (1 − cos θ).
    let th = 1.0 / r;
    assert!((p.theta_rad - th).abs() < 1e-9);
    assert!((p.x_m - r * th.sin()).abs() < 1e-9 && (p.y_m - r * (1.0 - th.cos())).abs() < 1e-9);
}

#[test]
fn servo_and_arcs_equal_the_bicycle_ode_to_1e_6_m() {
    // A steering ramp to the limit and back through straight, rate-limited at 60°/s, 1 kHz.
    let s = spec();
    let mut st = Steering::new(s, crate::rng::stream(1, "steer"));
    let (dt, v) = (1e-3, 0.2);
    let (mut p, mut q) = (Pose2::default(), Pose2::default());
    let mut worst = 0.0f64;
    for k in 0..3000 {
        let target = if k < 1500 { 45f64 } else { -10.0 }.to_radians();
        let d = st.step(target, dt);
        assert!(d.abs() <= s.max_steer_deg.to_radians() + 1e-15);
        p = bicycle_update(p, v * dt, d, s.wheelbase_m);
        q = rk4(q, v, d, s.wheelbase_m, dt, 8);
        worst = worst.max((p.x_m - q.x_m).hypot(p.y_m - q.y_m));
    }
    assert!(worst < 1e-6, "{worst}");
    assert!((p.theta_rad - q.theta_rad).abs() < 1e-9);
    // The ramp takes 0.5 s to the 30° limit: rate limit and clamp both acted.
    assert!((st.angle_rad() + 10f64.to_radians()).abs() < 1e-12);
}

#[test]
fn rear_wheels_roll_the_arc_of_the_rear_track() {
    let (l, b, delta) = (0.25, 0.2, 15f64.to_radians());
    let (dl, dr) = rear_wheel_distances(0.1, delta, l, b);
    assert!((0.5 * (dl + dr) - 0.1).abs() < 1e-15);
    // (Δs_R − Δs_L) / b = Δs tan δ / L: the rear axle's yaw equals the bicycle's.
    assert!(((dr - dl) / b - 0.1 * delta.tan() / l).abs() < 1e-15);
}

#[test]
fn steering_encoder_quantizes_the_window_mean() {
    let mut s = spec();
    s.steer_resolution_deg = 0.5;
    let mut st = Steering::new(s, crate::rng::stream(1, "steer"));
    for _ in 0..100 {
        st.step(10.3f64.to_radians(), 1e-3);
    }
    // Ramp at 60°/s for 100 ms: mean of 0.06°..6°, i.e. 3.03°, read as 3.0°.
    assert!((st.close_window() - 3.0).abs() < 1e-12);
}
