//! SE(2) rigid-body poses `(x, y, θ)` — the nodes of the 2D pose graph (§5.6), the poses of the VO.
//!
//! A pose `w_T_b` maps body-frame points to the world frame: `p_w = R(θ) p_b + t`, with world x
//! forward, y left, z up and θ measured counter-clockwise about z (radians). Composition `a ⊕ b`
//! is `a · b`; [`Se2::between`] is `a ⊖ b = a⁻¹ · b`, the pose of `b` seen from `a` (the
//! measurement `z_ij` of an edge i → j, Eq 5.2). Angles are kept in (−π, π].

/// Wraps an angle to (−π, π] (the one implementation, [`crate::odometry::wrap_angle`]).
pub use crate::odometry::wrap_angle as normalize_angle;

/// A 2D rigid-body transform: translation `(x, y)` in metres and heading `theta` in radians.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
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
            theta: normalize_angle(theta),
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
}

/// A pose vector `(x, y, θ)`, θ taken as given (not re-normalized: wrapping is not bitwise
/// idempotent, and a pose already in (−π, π] must convert exactly).
impl From<nalgebra::Vector3<f64>> for Se2 {
    fn from(v: nalgebra::Vector3<f64>) -> Self {
        Se2 {
            x: v.x,
            y: v.y,
            theta: v.z,
        }
    }
}

/// The pose as the vector `(x, y, θ)`.
impl From<Se2> for nalgebra::Vector3<f64> {
    fn from(p: Se2) -> Self {
        nalgebra::Vector3::new(p.x, p.y, p.theta)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn normalize_range() {
        assert_eq!(normalize_angle(PI), PI);
        assert_eq!(normalize_angle(-PI), PI);
        assert!((normalize_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((normalize_angle(-3.5 * PI) - 0.5 * PI).abs() < 1e-12);
        assert!((normalize_angle(0.1 + 8.0 * PI) - 0.1).abs() < 1e-12);
        for k in -50..50 {
            let a = normalize_angle(k as f64 * 0.37);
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
                && normalize_angle(p.theta - q.theta).abs() < 1e-12
        };
        assert!(close(a.compose(&a.inverse()), Se2::identity()));
        assert!(close(a.compose(&b).compose(&c), a.compose(&b.compose(&c))));
        assert!(close(a.compose(&a.between(&b)), b));
        assert!(close(a.between(&b), a.inverse().compose(&b)));
        // A point mapped through a then a⁻¹ returns.
        let p = a.inverse().transform_point(a.transform_point([0.3, -1.1]));
        assert!((p[0] - 0.3).abs() < 1e-12 && (p[1] + 1.1).abs() < 1e-12);
    }
}
