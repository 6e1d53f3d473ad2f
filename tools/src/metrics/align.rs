//! Least-squares alignment of an estimated trajectory to ground truth on associated positions.
//!
//! Finds `y ≈ s R x + t` minimising `Σ ‖y_i − (s R x_i + t)‖²`:
//! * SE(3)/Sim(3): Umeyama (1991). With means `μ_x, μ_y`, `Σ = 1/n Σ (y_i − μ_y)(x_i − μ_x)ᵀ
//!   = U D Vᵀ`, `S = diag(1, 1, sign(det U det V))`, `R = U S Vᵀ`, `s = tr(D S)/σ_x²` (Sim(3)
//!   only, else 1), `t = μ_y − s R μ_x`.
//! * Origin: `T = G₀ E₀⁻¹` from the first pose pair ([`align_origin`]).
//! * SE(2): rotation about z by `φ = atan2(Σ x'×y', Σ x'·y')` on the centred x–y coordinates,
//!   translation `(t_x, t_y, 0)`.

use super::{Alignment, MetricsError};
use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// The transform applied to estimate points: `p ↦ scale · R · p + t` (stored as plain arrays so
/// that results serialise without nalgebra's serde feature).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AlignmentTransform {
    /// The alignment that produced it.
    pub alignment: Alignment,
    /// Rotation matrix `R`, row-major.
    pub rotation_rows: [[f64; 3]; 3],
    /// Translation `t` (m).
    pub translation_m: [f64; 3],
    /// Scale (1 unless [`Alignment::Sim3`]).
    pub scale: f64,
}

impl AlignmentTransform {
    /// The identity (used for [`Alignment::None`]).
    pub fn identity() -> Self {
        Self::new(Alignment::None, Matrix3::identity(), Vector3::zeros(), 1.0)
    }

    /// From nalgebra parts.
    pub fn new(
        alignment: Alignment,
        rotation: Matrix3<f64>,
        translation: Vector3<f64>,
        scale: f64,
    ) -> Self {
        let r = |i: usize| [rotation[(i, 0)], rotation[(i, 1)], rotation[(i, 2)]];
        Self {
            alignment,
            rotation_rows: [r(0), r(1), r(2)],
            translation_m: [translation[0], translation[1], translation[2]],
            scale,
        }
    }

    /// Rotation `R`.
    pub fn rotation(&self) -> Matrix3<f64> {
        let r = &self.rotation_rows;
        Matrix3::new(
            r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2],
        )
    }

    /// Translation `t` (m).
    pub fn translation(&self) -> Vector3<f64> {
        Vector3::from(self.translation_m)
    }

    /// Applies the transform to a point.
    pub fn apply(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation() * p * self.scale + self.translation()
    }

    /// Applies the transform to a pose `w_T_b`: rotation `R · R_b`, position `s R p + t`.
    pub fn apply_pose(&self, pose: &Isometry3<f64>) -> Isometry3<f64> {
        let r = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
            self.rotation(),
        ));
        Isometry3::from_parts(
            Translation3::from(self.apply(&pose.translation.vector)),
            r * pose.rotation,
        )
    }
}

fn min_points(alignment: Alignment) -> usize {
    match alignment {
        Alignment::None | Alignment::Origin => 1,
        Alignment::Se2 => 2,
        Alignment::Se3 | Alignment::Sim3 => 3,
    }
}

/// Aligns `src` (estimate) onto `dst` (ground truth), point `i` to point `i`.
pub fn align_points(
    src: &[Vector3<f64>],
    dst: &[Vector3<f64>],
    alignment: Alignment,
) -> Result<AlignmentTransform, MetricsError> {
    if src.len() != dst.len() {
        return Err(MetricsError::InvalidParameter(format!(
            "point lists differ in length: {} vs {}",
            src.len(),
            dst.len()
        )));
    }
    let needed = min_points(alignment);
    if src.len() < needed {
        return Err(MetricsError::TooFewPoses {
            got: src.len(),
            needed,
        });
    }
    if !src
        .iter()
        .chain(dst)
        .all(|p| p.iter().all(|v| v.is_finite()))
    {
        return Err(MetricsError::InvalidParameter("non-finite point".into()));
    }
    if alignment == Alignment::None {
        return Ok(AlignmentTransform::identity());
    }
    if alignment == Alignment::Origin {
        return Err(MetricsError::InvalidParameter(
            "origin alignment needs poses, not points (align_origin)".into(),
        ));
    }
    let n = src.len() as f64;
    let mu_x = src.iter().sum::<Vector3<f64>>() / n;
    let mu_y = dst.iter().sum::<Vector3<f64>>() / n;
    let scale_ref = 1.0 + mu_x.norm() + mu_y.norm();
    if alignment == Alignment::Se2 {
        let (mut sin_sum, mut cos_sum) = (0.0, 0.0);
        for (x, y) in src.iter().zip(dst) {
            let a = x - mu_x;
            let b = y - mu_y;
            sin_sum += a[0] * b[1] - a[1] * b[0];
            cos_sum += a[0] * b[0] + a[1] * b[1];
        }
        if sin_sum.hypot(cos_sum) < 1e-24 * scale_ref * scale_ref * n {
            return Err(MetricsError::Degenerate("SE(2) alignment: points coincide"));
        }
        let phi = sin_sum.atan2(cos_sum);
        let rotation = *Rotation3::from_axis_angle(&Vector3::z_axis(), phi).matrix();
        let mut translation = mu_y - rotation * mu_x;
        translation[2] = 0.0;
        return Ok(AlignmentTransform::new(
            alignment,
            rotation,
            translation,
            1.0,
        ));
    }
    let mut sigma = Matrix3::zeros();
    let mut var_x = 0.0;
    for (x, y) in src.iter().zip(dst) {
        let a = x - mu_x;
        sigma += (y - mu_y) * a.transpose();
        var_x += a.norm_squared();
    }
    sigma /= n;
    var_x /= n;
    let svd = sigma.svd(true, true);
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
        return Err(MetricsError::Degenerate("SVD failed"));
    };
    let d = svd.singular_values;
    let (i_min, _) = d.argmin();
    let mut sorted = [d[0], d[1], d[2]];
    sorted.sort_by(|a, b| b.total_cmp(a));
    if sorted[0] <= 0.0 || sorted[1] < 1e-12 * sorted[0] {
        return Err(MetricsError::Degenerate(
            "Umeyama: points are collinear or coincident",
        ));
    }
    let mut s = Vector3::new(1.0, 1.0, 1.0);
    if u.determinant() * v_t.determinant() < 0.0 {
        s[i_min] = -1.0;
    }
    let rotation = u * Matrix3::from_diagonal(&s) * v_t;
    let scale = if alignment == Alignment::Sim3 {
        if var_x <= 0.0 {
            return Err(MetricsError::Degenerate("Sim(3): source points coincide"));
        }
        d.component_mul(&s).sum() / var_x
    } else {
        1.0
    };
    let translation = mu_y - rotation * mu_x * scale;
    Ok(AlignmentTransform::new(
        alignment,
        rotation,
        translation,
        scale,
    ))
}

/// The rigid transform `T = G₀ E₀⁻¹` that moves the estimate's first pose `E₀` exactly onto the
/// truth's first pose `G₀` (evo's `--align_origin`).
pub fn align_origin(est0: &Isometry3<f64>, gt0: &Isometry3<f64>) -> AlignmentTransform {
    let t = gt0 * est0.inverse();
    AlignmentTransform::new(
        Alignment::Origin,
        *t.rotation.to_rotation_matrix().matrix(),
        t.translation.vector,
        1.0,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cloud() -> Vec<Vector3<f64>> {
        (0..20)
            .map(|i| {
                let t = i as f64 * 0.37;
                Vector3::new(
                    t.cos() * 2.0 + 0.1 * t,
                    t.sin() * 1.5,
                    0.3 * (1.7 * t).sin(),
                )
            })
            .collect()
    }

    #[test]
    fn umeyama_recovers_exact_rigid_and_similarity_transforms() {
        let r = Rotation3::from_euler_angles(0.3, -0.7, 2.1);
        let t = Vector3::new(1.5, -2.0, 0.7);
        let src = cloud();
        let dst: Vec<_> = src.iter().map(|p| r * p + t).collect();
        let a = align_points(&src, &dst, Alignment::Se3).unwrap();
        assert!((a.rotation() - r.matrix()).abs().max() < 1e-12);
        assert!((a.translation() - t).abs().max() < 1e-12);
        assert_eq!(a.scale, 1.0);
        let dst_s: Vec<_> = src.iter().map(|p| r * p * 0.8 + t).collect();
        let b = align_points(&src, &dst_s, Alignment::Sim3).unwrap();
        assert!((b.scale - 0.8).abs() < 1e-12);
        assert!((b.rotation() - r.matrix()).abs().max() < 1e-12);
        assert!((b.translation() - t).abs().max() < 1e-12);
    }

    #[test]
    fn sim3_of_a_noisy_cloud_matches_the_closed_form() {
        // Umeyama's closed form, computed here independently: scale = Σ⟨R a_i, b_i⟩ / Σ‖a_i‖²
        // for the recovered rotation, translation = μ_y − s R μ_x; and the recovered transform
        // must be the least-squares optimum (no small perturbation lowers the residual).
        let r = Rotation3::from_euler_angles(0.1, 0.2, -1.3);
        let t = Vector3::new(-0.4, 2.0, 0.1);
        let src = cloud();
        let dst: Vec<_> = src
            .iter()
            .enumerate()
            .map(|(i, p)| {
                r * p * 2.5 + t + Vector3::new(0.01, -0.02, 0.015) * ((i % 5) as f64 - 2.0)
            })
            .collect();
        let a = align_points(&src, &dst, Alignment::Sim3).unwrap();
        let n = src.len() as f64;
        let mx = src.iter().sum::<Vector3<f64>>() / n;
        let my = dst.iter().sum::<Vector3<f64>>() / n;
        let ra = a.rotation();
        let num: f64 = src
            .iter()
            .zip(&dst)
            .map(|(x, y)| (ra * (x - mx)).dot(&(y - my)))
            .sum();
        let den: f64 = src.iter().map(|x| (x - mx).norm_squared()).sum();
        assert!(
            (a.scale - num / den).abs() < 1e-12,
            "{} vs {}",
            a.scale,
            num / den
        );
        assert!((a.translation() - (my - ra * mx * a.scale)).norm() < 1e-12);
        assert!((a.scale - 2.5).abs() < 0.01);
        let cost = |s: f64, rot: Matrix3<f64>, tr: Vector3<f64>| -> f64 {
            src.iter()
                .zip(&dst)
                .map(|(x, y)| (y - (rot * x * s + tr)).norm_squared())
                .sum()
        };
        let best = cost(a.scale, ra, a.translation());
        for d in [1e-4, -1e-4] {
            let dr = *Rotation3::from_euler_angles(d, -d, d).matrix();
            assert!(cost(a.scale + d, ra, a.translation()) > best);
            assert!(cost(a.scale, dr * ra, a.translation()) > best);
            assert!(cost(a.scale, ra, a.translation() + Vector3::new(d, d, 0.0)) > best);
        }
    }

    #[test]
    fn origin_alignment_moves_the_first_pose_onto_the_truth() {
        let e0 = Isometry3::new(Vector3::new(1.0, 2.0, 0.5), Vector3::new(0.1, -0.2, 0.7));
        let g0 = Isometry3::new(Vector3::new(-3.0, 0.5, 0.0), Vector3::new(0.0, 0.0, -1.1));
        let a = align_origin(&e0, &g0);
        let moved = a.apply_pose(&e0);
        assert!((moved.translation.vector - g0.translation.vector).norm() < 1e-12);
        assert!(moved.rotation.angle_to(&g0.rotation) < 1e-7);
        assert_eq!((a.alignment, a.scale), (Alignment::Origin, 1.0));
        let id = align_origin(&Isometry3::identity(), &Isometry3::identity());
        assert_eq!(id.rotation(), Matrix3::identity());
        assert_eq!(id.translation(), Vector3::zeros());
        assert!(align_points(&[Vector3::zeros()], &[Vector3::zeros()], Alignment::Origin).is_err());
    }

    #[test]
    fn planar_points_and_reflection_guard() {
        // Planar (z = 0) trajectory: rank-2 covariance, Umeyama still returns a proper rotation.
        let src: Vec<_> = cloud()
            .iter()
            .map(|p| Vector3::new(p[0], p[1], 0.0))
            .collect();
        let r = Rotation3::from_axis_angle(&Vector3::z_axis(), 0.9);
        let t = Vector3::new(0.2, 0.3, 0.0);
        let dst: Vec<_> = src.iter().map(|p| r * p + t).collect();
        let a = align_points(&src, &dst, Alignment::Se3).unwrap();
        assert!((a.rotation().determinant() - 1.0).abs() < 1e-12);
        assert!((a.rotation() - r.matrix()).abs().max() < 1e-12);
        let b = align_points(&src, &dst, Alignment::Se2).unwrap();
        assert!((b.rotation() - r.matrix()).abs().max() < 1e-12);
        assert!((b.translation() - t).abs().max() < 1e-12);
    }

    #[test]
    fn degenerate_inputs_error() {
        let p = vec![Vector3::new(1.0, 1.0, 1.0); 5];
        assert!(matches!(
            align_points(&p, &p, Alignment::Se3),
            Err(MetricsError::Degenerate(_))
        ));
        assert!(matches!(
            align_points(&p, &p, Alignment::Se2),
            Err(MetricsError::Degenerate(_))
        ));
        let line: Vec<_> = (0..5).map(|i| Vector3::new(i as f64, 0.0, 0.0)).collect();
        assert!(align_points(&line, &line, Alignment::Se3).is_err());
        assert!(matches!(
            align_points(&p[..2], &p[..2], Alignment::Se3),
            Err(MetricsError::TooFewPoses { .. })
        ));
        assert!(align_points(&p[..2], &p[..3], Alignment::None).is_err());
    }

    #[test]
    fn similarity_applies_scale_to_points_and_rotation_to_poses() {
        // R = Rz(90°), t = (1, 2, 3), s = 2: (1, 0, 0) ↦ 2 (0, 1, 0) + t = (1, 4, 3).
        let rz =
            *Rotation3::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2).matrix();
        let a = AlignmentTransform::new(Alignment::Sim3, rz, Vector3::new(1.0, 2.0, 3.0), 2.0);
        assert!((a.apply(&Vector3::x()) - Vector3::new(1.0, 4.0, 3.0)).norm() < 1e-15);
        let body = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.4);
        let pose = a.apply_pose(&Isometry3::from_parts(
            Translation3::new(1.0, 0.0, 0.0),
            body,
        ));
        assert!((pose.translation.vector - Vector3::new(1.0, 4.0, 3.0)).norm() < 1e-15);
        let want =
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2) * body;
        assert!(pose.rotation.angle_to(&want) < 1e-7);
    }

    #[test]
    fn the_fewest_points_each_alignment_accepts() {
        // SE(2) from 2 points, SE(3) and Sim(3) from 3 non-collinear ones, recovered exactly.
        let r = Rotation3::from_axis_angle(&Vector3::z_axis(), 0.9);
        let t = Vector3::new(0.2, 0.3, 0.0);
        let src = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(1.0, 0.5, 0.0),
            Vector3::new(-0.3, 1.0, 0.2),
        ];
        let dst: Vec<_> = src.iter().map(|p| r * p + t).collect();
        let a = align_points(&src[..2], &dst[..2], Alignment::Se2).unwrap();
        assert!((a.rotation() - r.matrix()).abs().max() < 1e-12);
        assert!((a.translation() - t).abs().max() < 1e-12);
        assert_eq!(
            align_points(&src[..1], &dst[..1], Alignment::Se2),
            Err(MetricsError::TooFewPoses { got: 1, needed: 2 })
        );
        for al in [Alignment::Se3, Alignment::Sim3] {
            let b = align_points(&src, &dst, al).unwrap();
            assert!((b.rotation() - r.matrix()).abs().max() < 1e-12, "{al:?}");
            assert!((b.translation() - t).abs().max() < 1e-12, "{al:?}");
            assert!((b.scale - 1.0).abs() < 1e-12, "{al:?}");
        }
    }

    #[test]
    fn degeneracy_is_relative_to_the_size_of_the_coordinates() {
        // SE(2): 100 points within 1e-13 m of the origin, or within 1e-7 m of (1e6, 1e6) m
        // (below rounding relative to the coordinates), do not determine a rotation; a 1 m cloud
        // at (1e6, 1e6) m does.
        let ring = |c: f64, r: f64| -> Vec<Vector3<f64>> {
            (0..50)
                .flat_map(|i| {
                    let a = i as f64 * 0.3;
                    let v = Vector3::new(a.cos(), a.sin(), 0.0) * r;
                    [Vector3::new(c, c, 0.0) + v, Vector3::new(c, c, 0.0) - v]
                })
                .collect()
        };
        for (c, r) in [(0.0, 1e-13), (1e6, 1e-7)] {
            let p = ring(c, r);
            assert!(
                matches!(
                    align_points(&p, &p, Alignment::Se2),
                    Err(MetricsError::Degenerate(_))
                ),
                "{c} {r}"
            );
        }
        let src = ring(1e6, 1.0);
        let rz = Rotation3::from_axis_angle(&Vector3::z_axis(), 0.9);
        let dst: Vec<_> = src.iter().map(|p| rz * p).collect();
        let a = align_points(&src, &dst, Alignment::Se2).unwrap();
        assert!((a.rotation() - rz.matrix()).abs().max() < 1e-9);
        // Umeyama: a line 1 km long and 0.1 mm thick, or 1 m long and 0.1 µm thick (the same
        // shape: singular values 1e-14 of the largest), is collinear.
        for (len, w) in [(1000.0, 1e-4), (1.0, 1e-7)] {
            let line: Vec<_> = (0..20)
                .map(|i| {
                    let u = i as f64 / 19.0 - 0.5;
                    Vector3::new(u * len, w * (i % 2) as f64, w * (i % 3) as f64)
                })
                .collect();
            assert!(
                matches!(
                    align_points(&line, &line, Alignment::Se3),
                    Err(MetricsError::Degenerate(_))
                ),
                "{len} {w}"
            );
        }
    }
}
