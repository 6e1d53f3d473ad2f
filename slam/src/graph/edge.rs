//! Pose-graph edges: the error function of Eq 5.2 and its analytic Jacobians (Eq 5.8–5.9), both
//! computed by [`crate::se2`].
//!
//! An edge i → j carries a measurement `z_ij = (t_ij, θ_ij)` of pose j seen from pose i and its
//! 3×3 information matrix Ω (inverse covariance, x–y–θ order). The error is
//!
//! `e_ij = [ R_ijᵀ (R_iᵀ (t_j − t_i) − t_ij) ;  wrap(θ_j − θ_i − θ_ij) ]`   (Eq 5.2)
//!
//! and, with the state parametrized additively as `(x, y, θ)` per pose,
//!
//! `A_ij = ∂e/∂x_i = [ −R_ijᵀ R_iᵀ , R_ijᵀ ∂R_iᵀ/∂θ_i (t_j − t_i) ; 0ᵀ , −1 ]`   (Eq 5.8)
//! `B_ij = ∂e/∂x_j = [  R_ijᵀ R_iᵀ , 0 ; 0ᵀ , 1 ]`                             (Eq 5.9)

use nalgebra::{Matrix3, Vector3};

use crate::se2::{relative_error, relative_error_with_jacobians, Se2};

/// What an edge came from, for reporting (the solver treats both alike, except that robust
/// kernels may be restricted to loop edges).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EdgeKind {
    /// Consecutive poses (`to == from + 1`): wheel / visual odometry.
    Odometry,
    /// Any other pair: a loop closure.
    Loop,
}

/// A relative-pose constraint between poses `from` (i) and `to` (j), indices into
/// [`super::PoseGraph::poses`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Edge {
    /// Index i of the reference pose.
    pub from: usize,
    /// Index j of the observed pose.
    pub to: usize,
    /// The measurement `z_ij` (pose j in frame i).
    pub measurement: Se2,
    /// Information matrix Ω (symmetric positive definite, x–y–θ order).
    pub information: Matrix3<f64>,
    /// Odometry or loop closure.
    pub kind: EdgeKind,
}

impl Edge {
    /// An edge whose kind is inferred from the indices (`to == from + 1` ⇒ odometry).
    pub fn new(from: usize, to: usize, measurement: Se2, information: Matrix3<f64>) -> Self {
        let kind = if to == from + 1 {
            EdgeKind::Odometry
        } else {
            EdgeKind::Loop
        };
        Self {
            from,
            to,
            measurement,
            information,
            kind,
        }
    }

    /// The error `e_ij` of Eq 5.2 for poses `pi` (node i) and `pj` (node j).
    #[inline]
    pub fn error(&self, pi: &Se2, pj: &Se2) -> Vector3<f64> {
        relative_error(&self.measurement, pi, pj)
    }

    /// The squared Mahalanobis error `eᵀ Ω e` of this edge.
    #[inline]
    pub fn chi2(&self, pi: &Se2, pj: &Se2) -> f64 {
        let e = self.error(pi, pj);
        e.dot(&(self.information * e))
    }

    /// The error and the Jacobians `(e, A_ij, B_ij)` of Eq 5.2, 5.8 and 5.9.
    #[inline]
    pub fn linearize(&self, pi: &Se2, pj: &Se2) -> (Vector3<f64>, Matrix3<f64>, Matrix3<f64>) {
        relative_error_with_jacobians(&self.measurement, pi, pj)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_error_at_exact_measurement() {
        let pi = Se2::new(1.0, 2.0, 3.0);
        let pj = Se2::new(-4.0, 0.5, -2.5);
        let edge = Edge::new(3, 4, pi.between(&pj), Matrix3::identity() * 2.0);
        assert!(edge.error(&pi, &pj).norm() < 1e-14);
        assert_eq!(edge.kind, EdgeKind::Odometry);
        assert_eq!(
            Edge::new(4, 3, Se2::identity(), Matrix3::identity()).kind,
            EdgeKind::Loop
        );
    }
}
