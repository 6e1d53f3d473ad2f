//! The essential matrix: from F (thesis Eq 5.1, generalized to two cameras), singular-value
//! correction (Eq 4.92–4.95), decomposition into four (R, t) with W (Eq 4.96–4.103) and the
//! cheirality test that picks the physical one (Eq 4.104–4.107, via triangulation).
//!
//! Convention: X2 = R X1 + t, E = [t]× R, x̃2ᵀ E x̃1 = 0 on normalized points; F = K2⁻ᵀ E K1⁻¹,
//! so E = K2ᵀ F K1 (Eq 5.1 has K1 = K2 = K). The thesis writes x' = R(x − t) (Eq 4.83): its t is
//! camera 2's centre in view-1 coordinates, ours is t = −R t_thesis, and its E = R[t_thesis]× =
//! −[t]× R differs from ours only by the (irrelevant) sign.
//!
//! Decomposition: E = U diag(1, 1, 0) Vᵀ with det U = det V = +1 (sign flips allowed since E is
//! defined up to scale), W = [[0, −1, 0], [1, 0, 0], [0, 0, 1]] (Eq 4.97); R ∈ {U W Vᵀ, U Wᵀ Vᵀ}
//! (Eq 4.99, 4.102), t = ±u₃ (third column of U, the left nullspace: tᵀE = 0, Eq 4.103). Of the
//! four, the one with most triangulated points in front of both cameras is returned.

use nalgebra::{Matrix3, Vector2, Vector3};

use super::linalg::unit_frobenius;
use super::triangulate::{depths, triangulate_normalized};
use crate::error::SlamError;

/// E = K2ᵀ F K1 (Eq 5.1), unit Frobenius norm.
pub fn essential_from_fundamental(
    f: &Matrix3<f64>,
    k1: &Matrix3<f64>,
    k2: &Matrix3<f64>,
) -> Matrix3<f64> {
    unit_frobenius(k2.transpose() * f * k1)
}

/// Singular-value correction (Eq 4.92–4.95): Σ̂ = diag((s1+s2)/2, (s1+s2)/2, 0), then scaled to
/// unit Frobenius norm. `None` for a non-finite or rank < 2 input.
pub fn correct_essential(e: &Matrix3<f64>) -> Option<Matrix3<f64>> {
    if !e.iter().all(|v| v.is_finite()) {
        return None;
    }
    let svd = e.svd(true, true);
    let (u, vt) = (svd.u?, svd.v_t?);
    let s = svd.singular_values;
    if !(s[1] > 1e-12 * s[0]) {
        return None;
    }
    let m = 0.5 * (s[0] + s[1]);
    Some(unit_frobenius(
        u * Matrix3::from_diagonal(&Vector3::new(m, m, 0.0)) * vt,
    ))
}

/// The four (R, t) candidates of an essential matrix (Eq 4.96–4.103), ‖t‖ = 1, det R = +1.
pub fn decompose_essential(e: &Matrix3<f64>) -> Option<[(Matrix3<f64>, Vector3<f64>); 4]> {
    if !e.iter().all(|v| v.is_finite()) {
        return None;
    }
    let svd = e.svd(true, true);
    let (mut u, mut vt) = (svd.u?, svd.v_t?);
    if u.determinant() < 0.0 {
        u = -u;
    }
    if vt.determinant() < 0.0 {
        vt = -vt;
    }
    let w = Matrix3::new(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0);
    let r1 = u * w * vt;
    let r2 = u * w.transpose() * vt;
    let t: Vector3<f64> = u.column(2).into();
    let t = t.normalize();
    Some([(r1, t), (r1, -t), (r2, t), (r2, -t)])
}

/// A relative pose recovered from two views.
#[derive(Debug, Clone, PartialEq)]
pub struct RelativePose {
    /// Rotation view 1 → view 2 (X2 = R X1 + t).
    pub r: Matrix3<f64>,
    /// Unit translation direction (scale is unobservable from two views).
    pub t_unit: Vector3<f64>,
    /// Number of (masked) matches triangulated in front of both cameras.
    pub n_in_front: usize,
    /// Triangulated camera-1 points (for ‖t‖ = 1), `None` for masked-out matches or points not
    /// in front of both cameras.
    pub points: Vec<Option<Vector3<f64>>>,
}

/// Number of masked matches with positive depth in both cameras for a candidate pose.
pub fn count_in_front(
    r: &Matrix3<f64>,
    t: &Vector3<f64>,
    x1n: &[Vector2<f64>],
    x2n: &[Vector2<f64>],
    mask: Option<&[bool]>,
) -> usize {
    (0..x1n.len())
        .filter(|&i| mask.is_none_or(|m| m[i]))
        .filter(
            |&i| matches!(depths(r, t, &x1n[i], &x2n[i]), Some((z1, z2)) if z1 > 0.0 && z2 > 0.0),
        )
        .count()
}

/// Chooses among the four decompositions of `e` the one with most points in front of both
/// cameras (cheirality) and triangulates the masked matches (normalized coordinates).
///
/// Errors: [`SlamError::InvalidParameter`] for mismatched lengths, [`SlamError::Numerical`] when
/// E cannot be decomposed, [`SlamError::Degenerate`] when no match is in front of both cameras.
pub fn recover_pose(
    e: &Matrix3<f64>,
    x1n: &[Vector2<f64>],
    x2n: &[Vector2<f64>],
    mask: Option<&[bool]>,
) -> Result<RelativePose, SlamError> {
    if x1n.len() != x2n.len() || mask.is_some_and(|m| m.len() != x1n.len()) {
        return Err(SlamError::InvalidParameter {
            name: "x1n/x2n/mask",
            reason: "lengths differ".into(),
        });
    }
    let cands = decompose_essential(e).ok_or(SlamError::Numerical("E decomposition".into()))?;
    let (mut best, mut best_n) = (0, 0);
    for (k, (r, t)) in cands.iter().enumerate() {
        let n = count_in_front(r, t, x1n, x2n, mask);
        if n > best_n {
            (best, best_n) = (k, n);
        }
    }
    if best_n == 0 {
        return Err(SlamError::Degenerate("no point in front of both cameras"));
    }
    let (r, t) = cands[best];
    let points = (0..x1n.len())
        .map(|i| {
            if !mask.is_none_or(|m| m[i]) {
                return None;
            }
            let p = triangulate_normalized(&r, &t, &x1n[i], &x2n[i])?;
            (p.z > 0.0 && (r * p + t).z > 0.0).then_some(p)
        })
        .collect();
    Ok(RelativePose {
        r,
        t_unit: t,
        n_in_front: best_n,
        points,
    })
}

#[cfg(test)]
mod tests {
    use super::super::linalg::skew;
    use super::*;
    use nalgebra::Rotation3;

    #[test]
    fn decomposition_contains_the_true_pose_and_correction_is_idempotent() {
        let r = *Rotation3::from_euler_angles(0.1, 0.3, -0.2).matrix();
        let t = Vector3::new(0.2, -0.5, 0.8).normalize();
        let e = unit_frobenius(skew(&t) * r);
        let ec = correct_essential(&e).unwrap();
        assert!((ec - e).norm() < 1e-12 || (ec + e).norm() < 1e-12);
        let c = decompose_essential(&e).unwrap();
        let hit = c
            .iter()
            .any(|(rr, tt)| (rr - r).norm() < 1e-12 && (tt - t).norm() < 1e-12);
        assert!(hit, "{c:?}");
        for (rr, _) in &c {
            assert!((rr.determinant() - 1.0).abs() < 1e-12);
        }
    }
}
