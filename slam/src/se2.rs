//! SE(2): planar rigid-body poses `(x, y, θ)` and their algebra, the one implementation of the
//! crate (dead reckoning, the filters, the VO, the loop closer and the pose graph all use it).
//!
//! A pose `w_T_b` maps body-frame points to the world frame: `p_w = R(θ) p_b + t`, with world x
//! forward, y left, z up and θ measured counter-clockwise about z (metres, radians). Angles are
//! kept in (−π, π] by [`wrap_angle`][wrap].
//!
//! - Composition `a ⊕ b = a · b` ([`Se2::compose`][sc]; [`compose`][c] on pose vectors): Eq 2.2 /
//!   2.30's compounding of a body-frame increment `u = (v_x, v_y, Δθ)` onto a pose,
//!   `x' = x + v_x cos θ − v_y sin θ`, `y' = y + v_x sin θ + v_y cos θ`, `θ' = θ + Δθ`. Its
//!   Jacobians: `J_s = ∂(p ⊕ u)/∂p` (Eq 5.4, [`jacobian_compose_pose`][js]) and
//!   `J_i = ∂(p ⊕ u)/∂u = Rot(θ)` (Eq 5.5, [`jacobian_compose_increment`][ji]).
//! - Inverse `⊖u = (−R(θ)ᵀ t, −θ)` ([`Se2::inverse`][si]; [`invert_with_jacobian`][ij]).
//! - Between `a ⊖ b = a⁻¹ · b`, the pose of `b` seen from `a` ([`Se2::between`][sb];
//!   [`between`][b]): the measurement `z_ij` of a pose-graph edge i → j. Its Jacobians
//!   ([`jacobians_between`][jb]) are Eq 5.8–5.9 with `z_ij` the identity.
//! - The relative-pose error of Eq 5.2 ([`relative_error`][re]),
//!   `e_ij = [ R_ijᵀ (R_iᵀ (t_j − t_i) − t_ij) ; wrap(θ_j − θ_i − θ_ij) ]`, and its Jacobians
//!   for the additive `(x, y, θ)` parametrization ([`relative_error_with_jacobians`][rej]):
//!   `A_ij = ∂e/∂x_i = [ −R_ijᵀ R_iᵀ , R_ijᵀ ∂R_iᵀ/∂θ_i (t_j − t_i) ; 0ᵀ , −1 ]` (Eq 5.8),
//!   `B_ij = ∂e/∂x_j = [ R_ijᵀ R_iᵀ , 0 ; 0ᵀ , 1 ]` (Eq 5.9).
//!
//! The estimators' outputs are stored bit for bit (`tests/golden/runs.txt`), so every function
//! keeps the floating-point operation order of the code it replaced; the relative error is
//! therefore written out rather than taken as `z ⊖ (x_i ⊖ x_j)`, which would wrap the angle twice.
//!
//! [wrap]: crate::se2::wrap_angle
//! [sc]: crate::se2::Se2::compose
//! [c]: crate::se2::compose
//! [js]: crate::se2::jacobian_compose_pose
//! [ji]: crate::se2::jacobian_compose_increment
//! [si]: crate::se2::Se2::inverse
//! [ij]: crate::se2::invert_with_jacobian
//! [sb]: crate::se2::Se2::between
//! [b]: crate::se2::between
//! [jb]: crate::se2::jacobians_between
//! [re]: crate::se2::relative_error
//! [rej]: crate::se2::relative_error_with_jacobians

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Wraps an angle to (−π, π]. Non-finite input is returned unchanged.
pub fn wrap_angle(a: f64) -> f64 {
    if !a.is_finite() {
        return a;
    }
    let mut w = a.rem_euclid(2.0 * PI);
    if w > PI {
        w -= 2.0 * PI;
    }
    w
}

/// A 2D rigid-body transform: translation `(x, y)` in metres and heading `theta` in radians.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Se2 {
    /// Translation along x (m).
    pub x: f64,
    /// Translation along y (m).
    pub y: f64,
    /// Rotation about z (rad), normally in (−π, π].
    pub theta: f64,
}

impl Se2 {
    /// Builds a pose; `theta` is normalized into (−π, π].
    pub fn new(x: f64, y: f64, theta: f64) -> Self {
        Self {
            x,
            y,
            theta: wrap_angle(theta),
        }
    }

    /// The identity transform.
    pub fn identity() -> Self {
        Self::default()
    }

    /// `(cos θ, sin θ)`.
    #[inline]
    pub fn cos_sin(&self) -> (f64, f64) {
        (self.theta.cos(), self.theta.sin())
    }

    /// Rotates a vector by `R(θ)`.
    #[inline]
    pub fn rotate(&self, v: [f64; 2]) -> [f64; 2] {
        let (c, s) = self.cos_sin();
        [c * v[0] - s * v[1], s * v[0] + c * v[1]]
    }

    /// Applies the transform to a point: `R p + t`.
    #[inline]
    pub fn transform_point(&self, p: [f64; 2]) -> [f64; 2] {
        let r = self.rotate(p);
        [r[0] + self.x, r[1] + self.y]
    }

    /// Composition `self ⊕ other = self · other` (Eq 2.30's compounding of a body-frame
    /// increment `other` onto the pose `self`).
    #[inline]
    pub fn compose(&self, other: &Se2) -> Se2 {
        let (c, s) = self.cos_sin();
        Se2::new(
            self.x + c * other.x - s * other.y,
            self.y + s * other.x + c * other.y,
            self.theta + other.theta,
        )
    }

    /// The inverse transform `self⁻¹ = (−Rᵀ t, −θ)`.
    #[inline]
    pub fn inverse(&self) -> Se2 {
        let (c, s) = self.cos_sin();
        Se2::new(
            -(c * self.x + s * self.y),
            -(-s * self.x + c * self.y),
            -self.theta,
        )
    }

    /// `self ⊖ other = self⁻¹ · other`: the pose of `other` expressed in the frame of `self`.
    #[inline]
    pub fn between(&self, other: &Se2) -> Se2 {
        let (c, s) = self.cos_sin();
        let dx = other.x - self.x;
        let dy = other.y - self.y;
        Se2::new(c * dx + s * dy, -s * dx + c * dy, other.theta - self.theta)
    }

    /// True when all three components are finite.
    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.theta.is_finite()
    }

    /// Difference `self − other` as a 3-vector with the heading difference wrapped to (−π, π]
    /// (the error used for NEES and innovations; not the group difference [`Se2::between`]).
    pub fn error_to(&self, other: &Se2) -> Vector3<f64> {
        Vector3::new(
            self.x - other.x,
            self.y - other.y,
            wrap_angle(self.theta - other.theta),
        )
    }
}

/// A pose vector `(x, y, θ)`, θ taken as given (not re-normalized: wrapping is not bitwise
/// idempotent, and a pose already in (−π, π] must convert exactly).
impl From<Vector3<f64>> for Se2 {
    fn from(v: Vector3<f64>) -> Self {
        Se2 {
            x: v.x,
            y: v.y,
            theta: v.z,
        }
    }
}

/// The pose as the vector `(x, y, θ)`.
impl From<Se2> for Vector3<f64> {
    fn from(p: Se2) -> Self {
        Vector3::new(p.x, p.y, p.theta)
    }
}

/// Composes a body-frame increment `u` onto the pose `p` (pose vectors `(x, y, θ)`, θ of the
/// result wrapped): `p ⊕ u`.
#[inline]
pub fn compose(p: &Vector3<f64>, u: &Vector3<f64>) -> Vector3<f64> {
    Se2::from(*p).compose(&Se2::from(*u)).into()
}

/// `J_s = ∂(p ⊕ u)/∂p` (Eq 5.4, with `u = (V_x, V_y, Δθ)`).
#[inline]
pub fn jacobian_compose_pose(p: &Vector3<f64>, u: &Vector3<f64>) -> Matrix3<f64> {
    let (s, c) = p.z.sin_cos();
    Matrix3::new(
        1.0,
        0.0,
        -s * u.x - c * u.y,
        0.0,
        1.0,
        c * u.x - s * u.y,
        0.0,
        0.0,
        1.0,
    )
}

/// `J_i = ∂(p ⊕ u)/∂u = Rot(θ)` (Eq 5.5).
#[inline]
pub fn jacobian_compose_increment(p: &Vector3<f64>) -> Matrix3<f64> {
    let (s, c) = p.z.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// `p ⊕ u` with its Jacobians with respect to p (Eq 5.4) and u (Eq 5.5).
pub fn compose_with_jacobians(
    p: &Vector3<f64>,
    u: &Vector3<f64>,
) -> (Vector3<f64>, Matrix3<f64>, Matrix3<f64>) {
    (
        compose(p, u),
        jacobian_compose_pose(p, u),
        jacobian_compose_increment(p),
    )
}

/// The inverse `⊖u = (−R(θ)ᵀ t, −θ)` with its Jacobian with respect to u.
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

/// The relative motion `a ⊖ b` from `a` to `b`, expressed in the frame of `a`.
#[inline]
pub fn between(a: &Vector3<f64>, b: &Vector3<f64>) -> Vector3<f64> {
    Se2::from(*a).between(&Se2::from(*b)).into()
}

/// The Jacobians of `a ⊖ b` ([`between`]) with respect to `a` and `b`: with `d = t_b − t_a`,
/// `∂(a ⊖ b)/∂a = [ −R_aᵀ , ∂R_aᵀ/∂θ_a d ; 0ᵀ , −1 ]` and `∂(a ⊖ b)/∂b = [ R_aᵀ , 0 ; 0ᵀ , 1 ]`
/// (Eq 5.8–5.9 with `z_ij` the identity).
pub fn jacobians_between(a: &Vector3<f64>, b: &Vector3<f64>) -> (Matrix3<f64>, Matrix3<f64>) {
    let (s, c) = a.z.sin_cos();
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    let ja = Matrix3::new(
        -c,
        -s,
        -s * dx + c * dy,
        s,
        -c,
        -c * dx - s * dy,
        0.0,
        0.0,
        -1.0,
    );
    let jb = Matrix3::new(c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0);
    (ja, jb)
}

/// The relative-pose error `e_ij` of Eq 5.2 of the measurement `z` (pose j seen from pose i) at
/// the poses `pi` and `pj`.
#[inline]
pub fn relative_error(z: &Se2, pi: &Se2, pj: &Se2) -> Vector3<f64> {
    // R_iᵀ (t_j − t_i) − t_ij
    let (ci, si) = pi.cos_sin();
    let dx = pj.x - pi.x;
    let dy = pj.y - pi.y;
    let lx = ci * dx + si * dy - z.x;
    let ly = -si * dx + ci * dy - z.y;
    let (cz, sz) = z.cos_sin();
    Vector3::new(
        cz * lx + sz * ly,
        -sz * lx + cz * ly,
        wrap_angle(pj.theta - pi.theta - z.theta),
    )
}

/// The error of Eq 5.2 and its Jacobians `(e, A_ij, B_ij)` with respect to `pi` (Eq 5.8) and
/// `pj` (Eq 5.9).
#[inline]
pub fn relative_error_with_jacobians(
    z: &Se2,
    pi: &Se2,
    pj: &Se2,
) -> (Vector3<f64>, Matrix3<f64>, Matrix3<f64>) {
    let (ci, si) = pi.cos_sin();
    let (cz, sz) = z.cos_sin();
    let dx = pj.x - pi.x;
    let dy = pj.y - pi.y;
    let lx = ci * dx + si * dy - z.x;
    let ly = -si * dx + ci * dy - z.y;
    let e = Vector3::new(
        cz * lx + sz * ly,
        -sz * lx + cz * ly,
        wrap_angle(pj.theta - pi.theta - z.theta),
    );
    // M = R_ijᵀ R_iᵀ = R(θ_i + θ_ij)ᵀ.
    let (cm, sm) = ((pi.theta + z.theta).cos(), (pi.theta + z.theta).sin());
    // ∂R_iᵀ/∂θ_i (t_j − t_i) = [−s c; −c −s] d, then rotated by R_ijᵀ.
    let gx = -si * dx + ci * dy;
    let gy = -ci * dx - si * dy;
    let dtx = cz * gx + sz * gy;
    let dty = -sz * gx + cz * gy;
    let a = Matrix3::new(-cm, -sm, dtx, sm, -cm, dty, 0.0, 0.0, -1.0);
    let b = Matrix3::new(cm, sm, 0.0, -sm, cm, 0.0, 0.0, 0.0, 1.0);
    (e, a, b)
}

#[cfg(test)]
#[path = "se2_tests.rs"]
mod tests;
