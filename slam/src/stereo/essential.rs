//! Rectification of an uncalibrated-baseline rig from an essential matrix (thesis §4.3.2,
//! Eq 4.92–4.103, used by §4.3.3 when the rig pose is not measured).
//!
//! Convention: `E = [t]× R` for `X2 = R X1 + t`, so that normalized correspondences satisfy
//! `x2ᵀ E x1 = 0`. Decomposition (Eq 4.96–4.102): `E = U Σ Vᵀ` with U, V made proper rotations
//! (a sign flip of E does not change it); `W = [[0,-1,0],[1,0,0],[0,0,1]]` (Eq 4.97); the four
//! candidates are `R ∈ {U W Vᵀ, U Wᵀ Vᵀ}`, `t = ±u3` (the left singular vector of the zero singular
//! value, Eq 4.103). Cheirality picks the candidate that puts the most given correspondences in
//! front of both cameras (depths from the 3×2 least-squares system `z2 x2 - z1 R x1 = t`).
//! The scale is unknown, so `|t| = 1` and the rectified baseline is one unit.
//!
//! Written here, independently of the general geometry module, on purpose.

use nalgebra::{Matrix3, Matrix3x2, Rotation3, Vector2, Vector3};

use super::rectify::{rectify_rig, RectifiedRig};
use crate::camera::Calibration;
use crate::error::SlamError;

/// Depths (z1, z2) of a correspondence under a candidate pose, or `None` if the rays are parallel.
fn depths(
    r: &Matrix3<f64>,
    t: &Vector3<f64>,
    x1: &Vector3<f64>,
    x2: &Vector3<f64>,
) -> Option<(f64, f64)> {
    // z2 x2 - z1 R x1 = t  →  A [z1, z2]ᵀ = t with A = [-R x1, x2].
    let rx1 = r * x1;
    let a = Matrix3x2::from_columns(&[-rx1, *x2]);
    let ata = a.transpose() * a;
    let inv = ata.try_inverse()?;
    let z = inv * (a.transpose() * t);
    let cond = ata.determinant() / (ata.norm_squared() + 1e-300);
    (cond > 1e-12).then_some((z.x, z.y))
}

/// Decomposes `E = [t]× R` into the rotation and unit translation that put the most of the given
/// normalized correspondences (`x1n[i] ↔ x2n[i]`, undistorted, K removed) in front of both cameras.
///
/// Errors: mismatched or empty point lists, non-finite input, E not of rank 2 with equal
/// non-zero singular values (ratio s2/s1 < 0.5 is rejected as not an essential matrix), or no
/// candidate with a point in front of both cameras.
pub fn decompose_essential(
    e: &Matrix3<f64>,
    x1n: &[Vector2<f64>],
    x2n: &[Vector2<f64>],
) -> Result<(Rotation3<f64>, Vector3<f64>), SlamError> {
    if x1n.len() != x2n.len() {
        return Err(SlamError::InvalidParameter {
            name: "correspondences",
            reason: format!("{} left points but {} right points", x1n.len(), x2n.len()),
        });
    }
    if x1n.is_empty() {
        return Err(SlamError::TooFewPoints { got: 0, needed: 1 });
    }
    let finite = e.iter().all(|v| v.is_finite())
        && x1n
            .iter()
            .chain(x2n.iter())
            .all(|p| p.iter().all(|v| v.is_finite()));
    if !finite {
        return Err(SlamError::NonFinite("essential matrix or correspondences"));
    }
    let svd = e.svd(true, true);
    let (Some(mut u), Some(mut v_t)) = (svd.u, svd.v_t) else {
        return Err(SlamError::Numerical("SVD of E failed".into()));
    };
    let s = svd.singular_values;
    // nalgebra sorts singular values in decreasing order; keep the check robust anyway.
    if !(s[0] >= s[1] && s[1] >= s[2]) {
        return Err(SlamError::Numerical("unsorted singular values".into()));
    }
    if s[0] <= 0.0 || s[1] / s[0] < 0.5 {
        return Err(SlamError::Degenerate("matrix is not an essential matrix"));
    }
    if u.determinant() < 0.0 {
        u = -u;
    }
    if v_t.determinant() < 0.0 {
        v_t = -v_t;
    }
    let w = Matrix3::new(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0);
    let t0: Vector3<f64> = u.column(2).into_owned();
    let candidates = [
        (u * w * v_t, t0),
        (u * w * v_t, -t0),
        (u * w.transpose() * v_t, t0),
        (u * w.transpose() * v_t, -t0),
    ];
    let mut best: Option<(usize, Matrix3<f64>, Vector3<f64>)> = None;
    for (r, t) in candidates {
        let count = x1n
            .iter()
            .zip(x2n)
            .filter(|(a, b)| {
                let x1 = Vector3::new(a.x, a.y, 1.0);
                let x2 = Vector3::new(b.x, b.y, 1.0);
                matches!(depths(&r, &t, &x1, &x2), Some((z1, z2)) if z1 > 0.0 && z2 > 0.0)
            })
            .count();
        if count > 0 && best.as_ref().is_none_or(|(c, _, _)| count > *c) {
            best = Some((count, r, t));
        }
    }
    let Some((_, r, t)) = best else {
        return Err(SlamError::Degenerate(
            "no decomposition puts a point in front of both cameras",
        ));
    };
    Ok((Rotation3::from_matrix(&r), t.normalize()))
}

/// Rectifies a rig whose pose is only known through an essential matrix `E = [t]× R`
/// (`X2 = R X1 + t`): the correspondences are original (distorted) pixels of the left and right
/// image, used only for the cheirality test. The baseline is one unit (`baseline_m = 1`): depths
/// computed from this rig are up to the unknown scale.
pub fn rectify_from_essential(
    cal_left: &Calibration,
    cal_right: &Calibration,
    e: &Matrix3<f64>,
    pts_left_px: &[Vector2<f64>],
    pts_right_px: &[Vector2<f64>],
) -> Result<RectifiedRig, SlamError> {
    cal_left.validate()?;
    cal_right.validate()?;
    let x1n: Vec<_> = pts_left_px
        .iter()
        .map(|p| cal_left.pixel_to_normalized(*p))
        .collect();
    let x2n: Vec<_> = pts_right_px
        .iter()
        .map(|p| cal_right.pixel_to_normalized(*p))
        .collect();
    let (r, t) = decompose_essential(e, &x1n, &x2n)?;
    rectify_rig(cal_left, cal_right, &r, &t)
}
