//! SE(2) pose algebra of the planar robot on pose vectors `(x, y, θ)` (world x forward, y left,
//! θ counter-clockwise): `p ⊕ u` (Eq 2.30's compounding) with its Jacobians (Eq 5.4–5.6), the
//! inverse `⊖u` with its Jacobian, and the relative motion `a ⊖ b` expressed in the frame of
//! `a`. The group operations are those of [`crate::graph::Se2`], the one implementation; this
//! module adapts them to the `Vector3` poses of the filters and adds the Jacobians.

use nalgebra::{Matrix3, Vector3};

use crate::graph::Se2;

/// Composes a body-frame increment onto a pose.
pub fn compose(p: &Vector3<f64>, u: &Vector3<f64>) -> Vector3<f64> {
    Se2::from(*p).compose(&Se2::from(*u)).into()
}

/// SE(2) compounding `p ⊕ u` with its Jacobians with respect to p and u.
pub fn compose_with_jacobians(
    p: &Vector3<f64>,
    u: &Vector3<f64>,
) -> (Vector3<f64>, Matrix3<f64>, Matrix3<f64>) {
    let (s, c) = p.z.sin_cos();
    let jp = Matrix3::new(
        1.0,
        0.0,
        -s * u.x - c * u.y,
        0.0,
        1.0,
        c * u.x - s * u.y,
        0.0,
        0.0,
        1.0,
    );
    let ju = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
    (compose(p, u), jp, ju)
}

/// SE(2) inverse `⊖u = (−R(θ)ᵀ t, −θ)` with its Jacobian with respect to u.
pub fn invert_with_jacobian(u: &Vector3<f64>) -> (Vector3<f64>, Matrix3<f64>) {
    let (s, c) = u.z.sin_cos();
    let inv = Se2::from(*u).inverse().into();
    let j = Matrix3::new(
        -c,
        -s,
        s * u.x - c * u.y,
        s,
        -c,
        c * u.x + s * u.y,
        0.0,
        0.0,
        -1.0,
    );
    (inv, j)
}

/// The relative motion from `a` to `b` expressed in the frame of `a`.
pub fn between(a: &Vector3<f64>, b: &Vector3<f64>) -> Vector3<f64> {
    Se2::from(*a).between(&Se2::from(*b)).into()
}
