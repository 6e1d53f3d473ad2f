//! Tests of [`super`]: angle wrapping, the group laws, and every Jacobian (Eq 5.4, 5.5, the
//! inverse's, between's, Eq 5.8, 5.9) against [`crate::filter::numerical_jacobian`].

use super::*;
use crate::filter::{continuous_angle, numerical_jacobian};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn random_pose(rng: &mut ChaCha8Rng, r: f64) -> Vector3<f64> {
    Vector3::new(
        rng.random_range(-r..r),
        rng.random_range(-r..r),
        rng.random_range(-PI..PI),
    )
}

#[test]
fn wrap_angle_range() {
    assert_eq!(wrap_angle(PI), PI);
    assert_eq!(wrap_angle(-PI), PI);
    assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
    assert!((wrap_angle(-3.5 * PI) - 0.5 * PI).abs() < 1e-12);
    assert!((wrap_angle(0.1 + 8.0 * PI) - 0.1).abs() < 1e-12);
    for k in -50..50 {
        let a = wrap_angle(k as f64 * 0.37);
        assert!(a > -PI && a <= PI);
    }
}

#[test]
fn group_laws() {
    let a = Se2::new(1.0, -2.0, 0.7);
    let b = Se2::new(-0.3, 0.5, -2.9);
    let c = Se2::new(4.0, 1.5, 2.2);
    let close = |p: Se2, q: Se2| {
        (p.x - q.x).abs() < 1e-12
            && (p.y - q.y).abs() < 1e-12
            && wrap_angle(p.theta - q.theta).abs() < 1e-12
    };
    assert!(close(a.compose(&a.inverse()), Se2::identity()));
    assert!(close(a.compose(&b).compose(&c), a.compose(&b.compose(&c))));
    assert!(close(a.compose(&a.between(&b)), b));
    assert!(close(a.between(&b), a.inverse().compose(&b)));
    // A point mapped through a then a⁻¹ returns.
    let p = a.inverse().transform_point(a.transform_point([0.3, -1.1]));
    assert!((p[0] - 0.3).abs() < 1e-12 && (p[1] + 1.1).abs() < 1e-12);
}

/// Largest deviation of `J_s` (Eq 5.4), `J_i` (Eq 5.5) and the inverse's Jacobian from central
/// differences over 500 random poses and increments.
fn compose_and_inverse_worst() -> (f64, f64, f64) {
    let mut rng = ChaCha8Rng::seed_from_u64(54);
    let (mut ws, mut wi, mut winv) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..500 {
        let p = random_pose(&mut rng, 10.0);
        let u = random_pose(&mut rng, 1.0);
        let (x, js, ji) = compose_with_jacobians(&p, &u);
        assert_eq!(x, compose(&p, &u));
        assert_eq!(js, jacobian_compose_pose(&p, &u));
        assert_eq!(ji, jacobian_compose_increment(&p));
        let num_s = numerical_jacobian(continuous_angle(|q| compose(q, &u), &p, 2), &p, 1e-6);
        let num_i = numerical_jacobian(continuous_angle(|v| compose(&p, v), &u, 2), &u, 1e-6);
        ws = ws.max((num_s - js).amax());
        wi = wi.max((num_i - ji).amax());
        let (inv, jinv) = invert_with_jacobian(&u);
        assert!(
            compose(&u, &inv).norm() < 1e-15,
            "u ⊕ ⊖u = {}",
            compose(&u, &inv)
        );
        let num_inv = numerical_jacobian(
            continuous_angle(|v| invert_with_jacobian(v).0, &u, 2),
            &u,
            1e-6,
        );
        winv = winv.max((num_inv - jinv).amax());
    }
    (ws, wi, winv)
}

#[test]
fn compose_and_inverse_jacobians_match_numerical_jacobian() {
    let (ws, wi, winv) = compose_and_inverse_worst();
    println!("worst |J - J_num|: J_s {ws:.1e}, J_i {wi:.1e}, inverse {winv:.1e}");
    // Measured 1.3e-9, 8.6e-10, 4.2e-10 (round-off of the central differences, steps up to 1e-5
    // at |x| ≤ 10); bounds 2× measured.
    assert!(ws < 2.6e-9, "J_s (Eq 5.4): {ws:e}");
    assert!(wi < 1.7e-9, "J_i (Eq 5.5): {wi:e}");
    assert!(winv < 8.4e-10, "inverse: {winv:e}");
}

#[test]
fn between_jacobians_match_numerical_jacobian_and_eq_5_8_5_9_at_the_identity() {
    let mut rng = ChaCha8Rng::seed_from_u64(58);
    let (mut wa, mut wb) = (0.0f64, 0.0f64);
    for _ in 0..500 {
        let a = random_pose(&mut rng, 10.0);
        let b = random_pose(&mut rng, 10.0);
        let (ja, jb) = jacobians_between(&a, &b);
        // Exactly Eq 5.8–5.9's A_ij, B_ij for the measurement z_ij = identity.
        let (_, a_ij, b_ij) = relative_error_with_jacobians(&Se2::identity(), &a.into(), &b.into());
        assert_eq!((ja - a_ij).amax(), 0.0);
        assert_eq!((jb - b_ij).amax(), 0.0);
        let num_a = numerical_jacobian(continuous_angle(|x| between(x, &b), &a, 2), &a, 1e-6);
        let num_b = numerical_jacobian(continuous_angle(|x| between(&a, x), &b, 2), &b, 1e-6);
        wa = wa.max((num_a - ja).amax());
        wb = wb.max((num_b - jb).amax());
    }
    println!("worst |J - J_num|: d(a ⊖ b)/da {wa:.1e}, d(a ⊖ b)/db {wb:.1e}");
    // Measured 1.8e-9 and 1.5e-9 (round-off of the central differences, steps up to 1e-5 at
    // |x| ≤ 10); bounds 2× measured.
    assert!(wa < 3.6e-9, "d(a ⊖ b)/da: {wa:e}");
    assert!(wb < 3.0e-9, "d(a ⊖ b)/db: {wb:e}");
}

#[test]
fn relative_error_jacobians_match_numerical_jacobian() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (mut wa, mut wb) = (0.0f64, 0.0f64);
    for _ in 0..500 {
        let pi = Se2::from(random_pose(&mut rng, 10.0));
        let pj = Se2::from(random_pose(&mut rng, 10.0));
        // A measurement near the truth, any angle: `continuous_angle` handles the ±π cut.
        let truth = pi.between(&pj);
        let z = Se2::new(
            truth.x + rng.random_range(-1.0..1.0),
            truth.y + rng.random_range(-1.0..1.0),
            truth.theta + rng.random_range(-0.5..0.5),
        );
        let (e, a, b) = relative_error_with_jacobians(&z, &pi, &pj);
        assert_eq!(e, relative_error(&z, &pi, &pj));
        let (vi, vj) = (Vector3::from(pi), Vector3::from(pj));
        let fi = |x: &Vector3<f64>| relative_error(&z, &Se2::from(*x), &pj);
        let fj = |x: &Vector3<f64>| relative_error(&z, &pi, &Se2::from(*x));
        let num_a = numerical_jacobian(continuous_angle(fi, &vi, 2), &vi, 1e-6);
        let num_b = numerical_jacobian(continuous_angle(fj, &vj, 2), &vj, 1e-6);
        wa = wa.max((num_a - a).amax());
        wb = wb.max((num_b - b).amax());
    }
    println!("worst |J - J_num|: A_ij {wa:.1e}, B_ij {wb:.1e}");
    // Measured 2.1e-9 and 1.4e-9 (round-off of the central differences, steps up to 1e-5 at
    // |x| ≤ 10); bounds 2× measured.
    assert!(wa < 4.2e-9, "A_ij (Eq 5.8): {wa:e}");
    assert!(wb < 2.8e-9, "B_ij (Eq 5.9): {wb:e}");
}

#[test]
fn relative_error_is_zero_at_the_exact_measurement_and_matches_the_group_form() {
    let pi = Se2::new(1.0, 2.0, 3.0);
    let pj = Se2::new(-4.0, 0.5, -2.5);
    assert!(relative_error(&pi.between(&pj), &pi, &pj).norm() < 1e-14);
    // e = z ⊖ (x_i ⊖ x_j) up to rounding (the code wraps the angle once, not twice).
    let z = Se2::new(0.3, -0.2, 1.0);
    let g: Vector3<f64> = z.between(&pi.between(&pj)).into();
    let e = relative_error(&z, &pi, &pj);
    assert!((g - e).amax() < 1e-14, "{g} vs {e}");
}
