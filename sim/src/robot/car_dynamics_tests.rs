use super::*;
use crate::robot::ackermann::bicycle_update;
use crate::robot::Pose2;

/// Velocity after the impulses, about the rear axle (the centre of mass).
fn apply(
    g: &CarGrip,
    pose: (f64, f64, f64),
    vel: (f64, f64, f64),
    imp: &[WheelImpulse; 2],
) -> (f64, f64, f64) {
    let (mut vx, mut vy, mut w) = vel;
    for wi in imp {
        vx += wi.impulse.0 / g.mass_kg;
        vy += wi.impulse.1 / g.mass_kg;
        let (rx, ry) = (wi.point.0 - pose.0, wi.point.1 - pose.1);
        w += (rx * wi.impulse.1 - ry * wi.impulse.0) / g.inertia_kgm2;
    }
    (vx, vy, w)
}

#[test]
fn within_the_friction_bounds_the_step_lands_on_the_bicycle_arc() {
    let g = CarGrip::new(1.5, 0.0108, 0.25, 1e6, 0.8);
    let (pose, vel) = ((0.3, -0.2, 0.7), (0.01, -0.02, 0.3));
    let (s, delta, dt) = (0.08, 0.35, 0.005);
    let imp = g.impulses(pose, vel, s, delta, dt);
    assert!(!imp[0].slipping && !imp[1].slipping);
    let (vx, vy, w) = apply(&g, pose, vel, &imp);
    let kappa = delta.tan() / 0.25;
    assert!((w - s * kappa).abs() < 1e-12, "ω {w}");
    // Explicit Euler with this twist (Rapier's position update) equals the exact arc.
    let exact = bicycle_update(
        Pose2 {
            x_m: pose.0,
            y_m: pose.1,
            theta_rad: pose.2,
        },
        s * dt,
        delta,
        0.25,
    );
    assert!((pose.0 + vx * dt - exact.x_m).abs() < 1e-15);
    assert!((pose.1 + vy * dt - exact.y_m).abs() < 1e-15);
    assert!((pose.2 + w * dt - exact.theta_rad).abs() < 1e-15);
}

#[test]
fn low_friction_bounds_each_contact_and_the_total_by_mu_m_g() {
    let g = CarGrip::new(1.5, 0.0108, 0.25, 0.05, 0.8);
    let dt = 0.005;
    // Fast, at full lock, with a sideways drift: both contacts want more than μ N.
    let pose = (0.0, 0.0, 0.4);
    let imp = g.impulses(pose, (0.1, 0.3, -0.5), 1.0, 0.5, dt);
    let lim_r = 0.05 * g.rear_normal_n * dt;
    let lim_f = 0.05 * g.front_normal_n * dt;
    let n = |i: usize| imp[i].impulse.0.hypot(imp[i].impulse.1);
    assert!(
        imp[0].slipping && n(0) <= lim_r * (1.0 + 1e-12),
        "{} {lim_r}",
        n(0)
    );
    assert!(n(1) <= lim_f * (1.0 + 1e-12), "{} {lim_f}", n(1));
    let total = (imp[0].impulse.0 + imp[1].impulse.0).hypot(imp[0].impulse.1 + imp[1].impulse.1);
    assert!(total <= 0.05 * 1.5 * G_MPS2 * dt * (1.0 + 1e-12));
    // The front impulse is lateral to the steered wheel: no component along its heading.
    let (hx, hy) = ((0.4f64 + 0.5).cos(), (0.4f64 + 0.5).sin());
    assert!((imp[1].impulse.0 * hx + imp[1].impulse.1 * hy).abs() < 1e-15);
}

#[test]
fn loads_split_the_weight() {
    let g = CarGrip::new(2.0, 0.02, 0.25, 0.8, 0.7);
    assert!((g.rear_normal_n + g.front_normal_n - 2.0 * G_MPS2).abs() < 1e-12);
    assert!((g.rear_normal_n - 0.7 * 2.0 * G_MPS2).abs() < 1e-12);
}
