//! Property tests (issue #17 item 10), fixed-seed proptest with bounded case counts:
//! - SE(2) is a group: identity, inverse, associativity, `between`; the compounding and inverse
//!   Jacobians equal central differences;
//! - F, E and H from exact correspondences under random poses: every correspondence is an inlier
//!   with a residual at rounding level, and E gives back the rotation and the translation
//!   direction.

#[path = "../../tests/fuzz_common/mod.rs"]
mod fuzz_common;

use std::sync::atomic::{AtomicUsize, Ordering};

use fuzz_common::{cases, run_target};
use nalgebra::{Matrix3, Rotation3, Vector2, Vector3};
use proptest::prelude::*;
use slam::filter::{continuous_angle, numerical_jacobian};
use slam::geometry::{
    ransac_essential, ransac_fundamental, ransac_homography, recover_pose, sampson_sq, RansacConfig,
};
use slam::se2::{compose_with_jacobians, invert_with_jacobian, wrap_angle, Se2};

fn pose() -> impl Strategy<Value = (f64, f64, f64)> {
    (-50.0f64..50.0, -50.0f64..50.0, -3.2f64..3.2)
}

fn close(a: &Se2, b: &Se2, tol: f64) -> bool {
    (a.x - b.x).abs() <= tol
        && (a.y - b.y).abs() <= tol
        && wrap_angle(a.theta - b.theta).abs() <= tol
}

#[test]
fn se2_group_laws() {
    let s = (pose(), pose(), pose());
    run_target("se2 group laws", vec![], s, cases(2_000), |(a, b, c)| {
        let (a, b, c) = (
            Se2::new(a.0, a.1, a.2),
            Se2::new(b.0, b.1, b.2),
            Se2::new(c.0, c.1, c.2),
        );
        let id = Se2::identity();
        let tol = 1e-9;
        assert!(close(&a.compose(&id), &a, tol) && close(&id.compose(&a), &a, tol));
        assert!(close(&a.compose(&a.inverse()), &id, tol), "a ∘ a⁻¹ = e");
        assert!(close(&a.inverse().compose(&a), &id, tol), "a⁻¹ ∘ a = e");
        assert!(
            close(&a.compose(&b).compose(&c), &a.compose(&b.compose(&c)), 1e-8),
            "associativity"
        );
        assert!(
            close(&a.compose(&a.between(&b)), &b, 1e-8),
            "a ∘ (a ⊖ b) = b"
        );
        assert!(close(&a.inverse().inverse(), &a, tol));
        let p = [1.5, -0.25];
        let q = a.compose(&b).transform_point(p);
        let r = a.transform_point(b.transform_point(p));
        assert!((q[0] - r[0]).abs() < 1e-8 && (q[1] - r[1]).abs() < 1e-8);
    });
}

/// Central differences of `f` at `x` (columns = ∂f/∂x_k), the heading made continuous.
fn numeric_jacobian(f: impl Fn(&Vector3<f64>) -> Vector3<f64>, x: &Vector3<f64>) -> Matrix3<f64> {
    numerical_jacobian(continuous_angle(f, x, 2), x, 1e-6)
}

#[test]
fn se2_jacobians_match_central_differences() {
    run_target(
        "se2 jacobians",
        vec![],
        (pose(), pose()),
        cases(2_000),
        |(p, u)| {
            let p = Vector3::new(p.0, p.1, p.2);
            let u = Vector3::new(u.0 / 10.0, u.1 / 10.0, u.2);
            let (_, jp, ju) = compose_with_jacobians(&p, &u);
            let njp = numeric_jacobian(|x| compose_with_jacobians(x, &u).0, &p);
            let nju = numeric_jacobian(|x| compose_with_jacobians(&p, x).0, &u);
            assert!((jp - njp).amax() < 1e-5, "∂/∂p\n{jp}\n{njp}");
            assert!((ju - nju).amax() < 1e-5, "∂/∂u\n{ju}\n{nju}");
            let (_, ji) = invert_with_jacobian(&u);
            let nji = numeric_jacobian(|x| invert_with_jacobian(x).0, &u);
            assert!((ji - nji).amax() < 1e-5, "∂⊖u/∂u\n{ji}\n{nji}");
        },
    );
}

/// A random two-view scene: rotation angles (rad), translation, and 40 points in front of both
/// cameras (X2 = R X1 + t).
type Scene = ((f64, f64, f64), (f64, f64, f64), u64);

fn scene() -> impl Strategy<Value = Scene> {
    (
        (-0.3f64..0.3, -0.3f64..0.3, -0.3f64..0.3),
        (-1.0f64..1.0, -0.3f64..0.3, -1.0f64..1.0),
        any::<u64>(),
    )
}

fn points(seed: u64, n: usize, planar: bool) -> Vec<Vector3<f64>> {
    let mut x = seed | 1;
    let mut next = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| {
            let (u, v, w) = (next() * 2.0 - 1.0, next() * 2.0 - 1.0, next());
            if planar {
                // The plane z = 4 + 0.3 x − 0.2 y in camera 1.
                let z = 4.0 + 0.3 * (2.0 * u) - 0.2 * (1.5 * v);
                Vector3::new(2.0 * u, 1.5 * v, z)
            } else {
                Vector3::new(2.0 * u, 1.5 * v, 3.0 + 5.0 * w)
            }
        })
        .collect()
}

/// Matches in view 1 and view 2, and the true (R, t).
type Correspondences = (
    Vec<Vector2<f64>>,
    Vec<Vector2<f64>>,
    Matrix3<f64>,
    Vector3<f64>,
);

/// Normalized correspondences of the points visible (z > 0.5) in both views, and (R, t).
fn correspondences(s: &Scene, planar: bool) -> Correspondences {
    let ((rx, ry, rz), (tx, ty, tz), seed) = *s;
    let r = Rotation3::from_euler_angles(rx, ry, rz).into_inner();
    let t = Vector3::new(tx, ty, tz);
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for p in points(seed, 60, planar) {
        let q = r * p + t;
        if p.z > 0.5 && q.z > 0.5 {
            a.push(Vector2::new(p.x / p.z, p.y / p.z));
            b.push(Vector2::new(q.x / q.z, q.y / q.z));
        }
    }
    (a, b, r, t)
}

static E_CHECKED: AtomicUsize = AtomicUsize::new(0);
static F_CHECKED: AtomicUsize = AtomicUsize::new(0);
static H_CHECKED: AtomicUsize = AtomicUsize::new(0);

const K: (f64, f64, f64, f64) = (816.2478, 809.7487, 301.3167, 242.6526);

fn to_pixels(v: &[Vector2<f64>]) -> Vec<Vector2<f64>> {
    v.iter()
        .map(|p| Vector2::new(K.0 * p.x + K.2, K.1 * p.y + K.3))
        .collect()
}

fn exact_cfg(threshold: f64) -> RansacConfig {
    RansacConfig {
        threshold,
        min_inliers: 8,
        ..RansacConfig::default()
    }
}

#[test]
fn essential_from_exact_correspondences_recovers_the_pose() {
    let n = cases(300);
    run_target("E exact", vec![], scene(), n, |s| {
        let (x1, x2, r, t) = correspondences(&s, false);
        if x1.len() < 20 || t.norm() < 0.05 {
            return;
        }
        E_CHECKED.fetch_add(1, Ordering::Relaxed);
        let res = ransac_essential(&x1, &x2, &exact_cfg(1e-4)).expect("E from exact matches");
        assert_eq!(res.n_inliers, x1.len(), "every exact match is an inlier");
        let e = res.model;
        for (a, b) in x1.iter().zip(&x2) {
            let v = Vector3::new(b.x, b.y, 1.0).dot(&(e * Vector3::new(a.x, a.y, 1.0)));
            assert!(v.abs() < 1e-6 * e.norm(), "x2ᵀ E x1 = {v}");
        }
        let pose = recover_pose(&e, &x1, &x2, None).expect("pose");
        let d = pose.r.transpose() * r;
        let angle = ((d.trace() - 1.0) / 2.0).clamp(-1.0, 1.0).acos();
        assert!(angle < 1e-5, "rotation off by {angle} rad");
        let cos = pose.t_unit.dot(&t.normalize());
        assert!(cos > 1.0 - 1e-6, "translation direction cos {cos}");
    });
    let checked = E_CHECKED.load(Ordering::Relaxed);
    assert!(
        checked * 5 >= n as usize * 4,
        "only {checked} of {n} scenes usable"
    );
}

#[test]
fn fundamental_from_exact_correspondences_has_zero_sampson_error() {
    let n = cases(300);
    run_target("F exact", vec![], scene(), n, |s| {
        let (x1, x2, _, t) = correspondences(&s, false);
        if x1.len() < 20 || t.norm() < 0.05 {
            return;
        }
        F_CHECKED.fetch_add(1, Ordering::Relaxed);
        let (p1, p2) = (to_pixels(&x1), to_pixels(&x2));
        let res = ransac_fundamental(&p1, &p2, &exact_cfg(0.01)).expect("F from exact matches");
        assert_eq!(res.n_inliers, p1.len());
        for (a, b) in p1.iter().zip(&p2) {
            let e = sampson_sq(&res.model, a, b).sqrt();
            assert!(e < 1e-3, "Sampson error {e} px");
        }
    });
    let checked = F_CHECKED.load(Ordering::Relaxed);
    assert!(
        checked * 5 >= n as usize * 4,
        "only {checked} of {n} scenes usable"
    );
}

#[test]
fn homography_from_exact_planar_correspondences_maps_them() {
    let n = cases(300);
    run_target("H exact", vec![], scene(), n, |s| {
        let (x1, x2, _, _) = correspondences(&s, true);
        if x1.len() < 20 {
            return;
        }
        H_CHECKED.fetch_add(1, Ordering::Relaxed);
        let (p1, p2) = (to_pixels(&x1), to_pixels(&x2));
        let res = ransac_homography(&p1, &p2, &exact_cfg(0.01)).expect("H from a plane");
        assert_eq!(res.n_inliers, p1.len());
        for (a, b) in p1.iter().zip(&p2) {
            let m = res.model * Vector3::new(a.x, a.y, 1.0);
            let d = (Vector2::new(m.x / m.z, m.y / m.z) - b).norm();
            assert!(d < 1e-3, "transfer error {d} px");
        }
    });
    let checked = H_CHECKED.load(Ordering::Relaxed);
    assert!(
        checked * 5 >= n as usize * 4,
        "only {checked} of {n} scenes usable"
    );
}
