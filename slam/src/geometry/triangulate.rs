//! Two-view triangulation (thesis Eq 4.104–4.107 solve the depth Z from one image coordinate;
//! here the symmetric linear DLT of Hartley & Zisserman §12.2 is used, plus a closed-form
//! two-depth least-squares solve for fast cheirality tests), reprojection errors and parallax.
//!
//! Convention: P1 = [I | 0], P2 = [R | t], a point X1 in camera-1 coordinates maps to
//! X2 = R X1 + t; normalized image points x = (X/Z, Y/Z). Camera 2's centre in camera-1
//! coordinates is C2 = −Rᵀ t.

use nalgebra::{Matrix3, Matrix3x4, Matrix4, SymmetricEigen, Vector2, Vector3};

/// Linear (DLT) triangulation of one point from two 3×4 projection matrices: the rows
/// x·P₃ − P₁ and y·P₃ − P₂ of each view stacked into A (4×4), X = argmin ‖A X‖, ‖X‖ = 1.
/// Returns the Euclidean point (in the frame the projections map from), `None` at infinity.
pub fn triangulate_dlt(
    p1: &Matrix3x4<f64>,
    p2: &Matrix3x4<f64>,
    x1: &Vector2<f64>,
    x2: &Vector2<f64>,
) -> Option<Vector3<f64>> {
    let mut a = Matrix4::zeros();
    for (k, (p, x)) in [(p1, x1), (p2, x2)].into_iter().enumerate() {
        let r0 = p.row(2) * x.x - p.row(0);
        let r1 = p.row(2) * x.y - p.row(1);
        // Row scaling does not change the exact solution but balances the two views.
        let (n0, n1) = (r0.norm(), r1.norm());
        if !(n0 > 0.0 && n1 > 0.0) {
            return None;
        }
        a.set_row(2 * k, &(r0 / n0));
        a.set_row(2 * k + 1, &(r1 / n1));
    }
    let ata = a.transpose() * a;
    if !ata.iter().all(|v| v.is_finite()) {
        return None;
    }
    let eig = SymmetricEigen::try_new(ata, 1e-15, 200)?;
    let (imin, _) = eig
        .eigenvalues
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))?;
    let h = eig.eigenvectors.column(imin);
    if h[3].abs() < 1e-12 * h.norm() {
        return None;
    }
    let x = Vector3::new(h[0] / h[3], h[1] / h[3], h[2] / h[3]);
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// DLT triangulation in normalized coordinates with P1 = [I|0], P2 = [R|t]; the point in
/// camera-1 coordinates.
pub fn triangulate_normalized(
    r: &Matrix3<f64>,
    t: &Vector3<f64>,
    x1n: &Vector2<f64>,
    x2n: &Vector2<f64>,
) -> Option<Vector3<f64>> {
    let p1 = Matrix3x4::identity();
    let mut p2 = Matrix3x4::zeros();
    p2.fixed_view_mut::<3, 3>(0, 0).copy_from(r);
    p2.set_column(3, t);
    triangulate_dlt(&p1, &p2, x1n, x2n)
}

/// Depths (Z1, Z2) of a match in both cameras from the least-squares solution of
/// Z1 R x̃1 + t = Z2 x̃2 (2×2 normal equations; the midpoint method). `None` when the rays are
/// parallel (no parallax) or the result is not finite.
#[inline]
pub fn depths(
    r: &Matrix3<f64>,
    t: &Vector3<f64>,
    x1n: &Vector2<f64>,
    x2n: &Vector2<f64>,
) -> Option<(f64, f64)> {
    let a = r * Vector3::new(x1n.x, x1n.y, 1.0);
    let b = Vector3::new(x2n.x, x2n.y, 1.0);
    let (aa, bb, ab) = (a.dot(&a), b.dot(&b), a.dot(&b));
    let (at, bt) = (a.dot(t), b.dot(t));
    let det = aa * bb - ab * ab;
    if !(det > 1e-14 * aa * bb) {
        return None;
    }
    let z1 = (ab * bt - at * bb) / det;
    // Depth in camera 2 of the camera-1 solution: (Z1 R x̃1 + t)_z.
    let z2 = z1 * a.z + t.z;
    (z1.is_finite() && z2.is_finite()).then_some((z1, z2))
}

/// Reprojection errors (normalized units) of a camera-1 point in both views; `None` when the
/// point is not in front of a camera.
pub fn reprojection_errors(
    r: &Matrix3<f64>,
    t: &Vector3<f64>,
    p1: &Vector3<f64>,
    x1n: &Vector2<f64>,
    x2n: &Vector2<f64>,
) -> Option<(f64, f64)> {
    let p2 = r * p1 + t;
    if p1.z <= 0.0 || p2.z <= 0.0 {
        return None;
    }
    let e1 = (Vector2::new(p1.x / p1.z, p1.y / p1.z) - x1n).norm();
    let e2 = (Vector2::new(p2.x / p2.z, p2.y / p2.z) - x2n).norm();
    Some((e1, e2))
}

/// Parallax angle (radians) at a camera-1 point between the rays from both camera centres.
pub fn parallax_angle(r: &Matrix3<f64>, t: &Vector3<f64>, p1: &Vector3<f64>) -> f64 {
    let c2 = -(r.transpose() * t);
    angle_between(p1, &(p1 - c2))
}

/// Angle (radians) between the ray of x̃2 and the rotated ray R x̃1: the rotation-compensated
/// parallax of a match (0 for every match under a pure rotation R).
pub fn rotation_compensated_angle(r: &Matrix3<f64>, x1n: &Vector2<f64>, x2n: &Vector2<f64>) -> f64 {
    angle_between(
        &(r * Vector3::new(x1n.x, x1n.y, 1.0)),
        &Vector3::new(x2n.x, x2n.y, 1.0),
    )
}

/// Angle between two vectors (robust atan2 form), 0 when either is zero.
pub fn angle_between(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let c = a.cross(b).norm();
    let d = a.dot(b);
    if c == 0.0 && d == 0.0 {
        0.0
    } else {
        c.atan2(d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    #[test]
    fn exact_dlt_and_depths() {
        let r = *Rotation3::from_euler_angles(0.05, -0.2, 0.1).matrix();
        let t = Vector3::new(0.3, -0.1, 0.05);
        for p in [
            Vector3::new(0.5, 0.2, 3.0),
            Vector3::new(-1.0, 0.4, 7.0),
            Vector3::new(0.0, 0.0, 1.5),
        ] {
            let q = r * p + t;
            let (x1, x2) = (p.xy() / p.z, q.xy() / q.z);
            let x = triangulate_normalized(&r, &t, &x1, &x2).unwrap();
            assert!((x - p).norm() < 1e-10 * p.norm(), "{x} vs {p}");
            let (z1, z2) = depths(&r, &t, &x1, &x2).unwrap();
            assert!((z1 - p.z).abs() < 1e-10 && (z2 - q.z).abs() < 1e-10);
            let (e1, e2) = reprojection_errors(&r, &t, &x, &x1, &x2).unwrap();
            assert!(e1 < 1e-12 && e2 < 1e-12);
        }
        // Parallax of a point seen from two centres 1 apart at distance 1 on the bisector.
        let a = parallax_angle(
            &Matrix3::identity(),
            &Vector3::new(-1.0, 0.0, 0.0),
            &Vector3::new(0.5, 0.0, 0.5),
        );
        assert!((a - std::f64::consts::FRAC_PI_2).abs() < 1e-12, "{a}");
    }

    #[test]
    fn parallel_rays_have_no_depth() {
        let r = Matrix3::identity();
        let t = Vector3::zeros();
        let x = Vector2::new(0.1, 0.2);
        assert!(depths(&r, &t, &x, &x).is_none());
        assert_eq!(rotation_compensated_angle(&r, &x, &x), 0.0);
    }
}
