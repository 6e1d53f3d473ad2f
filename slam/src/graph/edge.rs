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

use super::node::NodeId;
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

/// A relative-pose constraint between nodes `from` (i) and `to` (j) of
/// [`super::PoseGraph::poses`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Edge {
    /// Node i, the reference pose.
    pub from: NodeId,
    /// Node j, the observed pose.
    pub to: NodeId,
    /// The measurement `z_ij` (pose j in frame i).
    pub measurement: Se2,
    /// Information matrix Ω (symmetric positive definite, x–y–θ order).
    pub information: Matrix3<f64>,
    /// Odometry or loop closure.
    pub kind: EdgeKind,
}

impl Edge {
    /// An edge whose kind is inferred from the nodes (`to == from + 1` ⇒ odometry).
    pub fn new(from: NodeId, to: NodeId, measurement: Se2, information: Matrix3<f64>) -> Self {
        let kind = if to.index() == from.index() + 1 {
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

    /// The information of this edge's error (Eq 5.2) from the information `omega_i` of its
    /// measurement expressed as `(x, y, θ)` in frame i — what compounding (Eq 5.6) and PnP give.
    /// The error's translation is `R_ijᵀ` times the translation error in frame i, so
    /// `Ω_e = Rᵀ Ω_i R` with `R = diag(R_ij, 1)`: the two differ whenever the edge turns.
    pub fn information_from_frame_i(measurement: &Se2, omega_i: &Matrix3<f64>) -> Matrix3<f64> {
        let (c, s) = measurement.cos_sin();
        let r = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
        let o = r.transpose() * omega_i * r;
        (o + o.transpose()) * 0.5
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
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_pose(rng: &mut ChaCha8Rng) -> Se2 {
        Se2::new(
            rng.random_range(-10.0..10.0),
            rng.random_range(-10.0..10.0),
            rng.random_range(-3.1..3.1),
        )
    }

    #[test]
    fn information_from_frame_i_weighs_the_error_as_frame_i_weighs_the_translation() {
        // Node j moved by δ (in frame i) from where a turning measurement z puts it: the error's
        // translation is R_zᵀ δ, so eᵀ Ω_e e must equal δᵀ Ω_i δ for every δ.
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let omega_i = Matrix3::new(4e4, 1e4, 2e3, 1e4, 9e4, -3e3, 2e3, -3e3, 5e5);
        let mut worst = 0.0f64;
        for _ in 0..100 {
            let pi = random_pose(&mut rng);
            let z = Se2::new(0.3, -0.1, rng.random_range(-3.1..3.1));
            let d = Vector3::new(
                rng.random_range(-0.1..0.1),
                rng.random_range(-0.1..0.1),
                rng.random_range(-0.05..0.05),
            );
            let pj = pi.compose(&Se2::new(z.x + d.x, z.y + d.y, z.theta + d.z));
            let edge = Edge::new(
                NodeId(0),
                NodeId(1),
                z,
                Edge::information_from_frame_i(&z, &omega_i),
            );
            let want = (d.transpose() * omega_i * d)[0];
            worst = worst.max((edge.chi2(&pi, &pj) - want).abs() / want);
        }
        assert!(worst < 1e-9, "{worst}");
    }

    #[test]
    fn zero_error_at_exact_measurement() {
        let pi = Se2::new(1.0, 2.0, 3.0);
        let pj = Se2::new(-4.0, 0.5, -2.5);
        let edge = Edge::new(
            NodeId(3),
            NodeId(4),
            pi.between(&pj),
            Matrix3::identity() * 2.0,
        );
        assert!(edge.error(&pi, &pj).norm() < 1e-14);
        assert_eq!(edge.kind, EdgeKind::Odometry);
        assert_eq!(
            Edge::new(NodeId(4), NodeId(3), Se2::identity(), Matrix3::identity()).kind,
            EdgeKind::Loop
        );
    }
}
