//! Non-linear refinement of a relative pose (R, t̂) by Levenberg–Marquardt on the Sampson
//! distances of the inliers (the first-order gold-standard cost, Hartley & Zisserman §11.4.3).
//!
//! E(R, t) = [t]× R with X2 = R X1 + t. Parameters: a left rotation increment ω
//! (R ← exp([ω]×) R) and a 2-D increment δ of t on the unit sphere (t ← normalize(t + B δ),
//! B = two unit vectors orthogonal to t). Residual of match i: rᵢ = eᵢ / √Dᵢ with
//! eᵢ = x̃2ᵀ E x̃1 and Dᵢ = (E x̃1)₁² + (E x̃1)₂² + (Eᵀ x̃2)₁² + (Eᵀ x̃2)₂². Analytic derivatives:
//! ∂E/∂ωₖ = [t]× [gₖ]× R, ∂E/∂δⱼ = [bⱼ]× R, ∂r = ∂e/√D − e ∂D / (2 D^{3/2}).
//! Optionally the Cauchy loss ρ(r²) = c² ln(1 + r²/c²) replaces r² (IRLS weights).
//! Linear algebra methods such as the 8-point F are biased by the algebraic cost; this step
//! brings the estimate close to the maximum-likelihood one.

use nalgebra::{Matrix3, Rotation3, SMatrix, SVector, Vector2, Vector3};

use super::linalg::skew;

/// Sampson residual and its gradient with respect to the 5 pose parameters.
pub(crate) fn residual_and_jacobian(
    r: &Matrix3<f64>,
    t: &Vector3<f64>,
    basis: &[Vector3<f64>; 2],
    x1: &Vector2<f64>,
    x2: &Vector2<f64>,
) -> Option<(f64, SVector<f64, 5>)> {
    let e = skew(t) * r;
    let a = Vector3::new(x1.x, x1.y, 1.0);
    let b = Vector3::new(x2.x, x2.y, 1.0);
    let ea = e * a;
    let etb = e.transpose() * b;
    let ev = b.dot(&ea);
    let d = ea.x * ea.x + ea.y * ea.y + etb.x * etb.x + etb.y * etb.y;
    if !(d > 0.0) {
        return None;
    }
    let sd = d.sqrt();
    let mut g = SVector::<f64, 5>::zeros();
    let tx = skew(t);
    for k in 0..5 {
        let de = if k < 3 {
            tx * skew(&Vector3::ith(k, 1.0)) * r
        } else {
            skew(&basis[k - 3]) * r
        };
        let dea = de * a;
        let detb = de.transpose() * b;
        let dev = b.dot(&dea);
        let dd = 2.0 * (ea.x * dea.x + ea.y * dea.y + etb.x * detb.x + etb.y * detb.y);
        g[k] = dev / sd - ev * dd / (2.0 * d * sd);
    }
    Some((ev / sd, g))
}

/// Two unit vectors completing t̂ to an orthonormal basis.
pub(crate) fn tangent_basis(t: &Vector3<f64>) -> [Vector3<f64>; 2] {
    let helper = if t.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let b1 = t.cross(&helper).normalize();
    [b1, t.cross(&b1).normalize()]
}

/// Robust cost Σ ρ(rᵢ²): ρ(s) = s (least squares) or the Cauchy ρ(s) = c² ln(1 + s / c²).
fn cost(
    r: &Matrix3<f64>,
    t: &Vector3<f64>,
    x1: &[Vector2<f64>],
    x2: &[Vector2<f64>],
    idx: &[usize],
    c2: Option<f64>,
) -> f64 {
    let e = skew(t) * r;
    idx.iter()
        .map(|&i| super::sampson::sampson_sq(&e, &x1[i], &x2[i]))
        .map(|v| if v.is_finite() { rho(v, c2) } else { 0.0 })
        .sum()
}

#[inline]
fn rho(s: f64, c2: Option<f64>) -> f64 {
    match c2 {
        Some(c2) => c2 * (s / c2).ln_1p(),
        None => s,
    }
}

/// Refines (R, t̂) on the masked normalized matches by least squares; returns the refined pose
/// (unit t) — the input when nothing improves. At most `max_iters` Levenberg–Marquardt steps.
pub fn refine_relative_pose(
    r0: &Matrix3<f64>,
    t0: &Vector3<f64>,
    x1n: &[Vector2<f64>],
    x2n: &[Vector2<f64>],
    mask: Option<&[bool]>,
    max_iters: usize,
) -> (Matrix3<f64>, Vector3<f64>) {
    refine_relative_pose_robust(r0, t0, x1n, x2n, mask, max_iters, None)
}

/// As [`refine_relative_pose`], with an optional Cauchy loss of scale `cauchy_scale`
/// (normalized units; iteratively reweighted, wᵢ = 1 / (1 + rᵢ² / c²)) that down-weights the
/// few outliers that pass the inlier threshold.
pub fn refine_relative_pose_robust(
    r0: &Matrix3<f64>,
    t0: &Vector3<f64>,
    x1n: &[Vector2<f64>],
    x2n: &[Vector2<f64>],
    mask: Option<&[bool]>,
    max_iters: usize,
    cauchy_scale: Option<f64>,
) -> (Matrix3<f64>, Vector3<f64>) {
    let idx: Vec<usize> = (0..x1n.len().min(x2n.len()))
        .filter(|&i| mask.is_none_or(|m| m.get(i).copied().unwrap_or(false)))
        .collect();
    let tn = t0.norm();
    if idx.len() < 6 || !(tn > 0.0) || !r0.iter().chain(t0.iter()).all(|v| v.is_finite()) {
        return (*r0, *t0);
    }
    let c2 = cauchy_scale
        .filter(|c| *c > 0.0 && c.is_finite())
        .map(|c| c * c);
    let (mut r, mut t) = (*r0, t0 / tn);
    let mut c = cost(&r, &t, x1n, x2n, &idx, c2);
    let mut lambda = 1e-3;
    for _ in 0..max_iters {
        let basis = tangent_basis(&t);
        let mut jtj = SMatrix::<f64, 5, 5>::zeros();
        let mut jtr = SVector::<f64, 5>::zeros();
        for &i in &idx {
            if let Some((res, g)) = residual_and_jacobian(&r, &t, &basis, &x1n[i], &x2n[i]) {
                let w = c2.map_or(1.0, |c2| 1.0 / (1.0 + res * res / c2));
                jtj += g * g.transpose() * w;
                jtr += g * (res * w);
            }
        }
        let mut improved = false;
        for _ in 0..8 {
            let mut a = jtj;
            for k in 0..5 {
                a[(k, k)] += lambda * jtj[(k, k)].max(1e-12);
            }
            let Some(step) = a.cholesky().map(|ch| ch.solve(&(-jtr))) else {
                lambda *= 10.0;
                continue;
            };
            let w = Vector3::new(step[0], step[1], step[2]);
            let r_new = Rotation3::new(w).matrix() * r;
            let t_new = (t + basis[0] * step[3] + basis[1] * step[4]).normalize();
            let c_new = cost(&r_new, &t_new, x1n, x2n, &idx, c2);
            if c_new < c && c_new.is_finite() {
                let rel = (c - c_new) / c.max(1e-300);
                (r, t, c) = (r_new, t_new, c_new);
                lambda = (lambda * 0.3).max(1e-9);
                improved = rel > 1e-10;
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    // Re-orthonormalize against drift.
    let r = Rotation3::from_matrix(&r).into_inner();
    (r, t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn analytic_jacobian_matches_finite_differences() {
        let r = *Rotation3::from_euler_angles(0.1, -0.2, 0.3).matrix();
        let t = Vector3::new(0.3, 0.1, 0.9).normalize();
        let basis = tangent_basis(&t);
        let (x1, x2) = (Vector2::new(0.1, -0.2), Vector2::new(0.15, -0.1));
        let (_, g) = residual_and_jacobian(&r, &t, &basis, &x1, &x2).unwrap();
        // The residual as a function of the rotation (3) and tangent translation (2) increments.
        let eval = |p: &SVector<f64, 5>| {
            let rr = Rotation3::new(Vector3::new(p[0], p[1], p[2])).matrix() * r;
            let tt = t + basis[0] * p[3] + basis[1] * p[4];
            nalgebra::Vector1::new(residual_and_jacobian(&rr, &tt, &basis, &x1, &x2).unwrap().0)
        };
        let num = crate::filter::numerical_jacobian(eval, &SVector::zeros(), 1e-6);
        for k in 0..5 {
            let fd = num[k];
            assert!(
                (fd - g[k]).abs() < 1e-7 * (1.0 + fd.abs()),
                "param {k}: {fd} vs {}",
                g[k]
            );
        }
    }
}
