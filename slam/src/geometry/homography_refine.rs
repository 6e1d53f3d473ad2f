//! Non-linear refinement of a homography by Levenberg–Marquardt on the symmetric transfer error
//! (Hartley & Zisserman §4.2.2), used before decomposing a planar-scene homography.
//!
//! H (normalized camera coordinates, x2 ~ H x1) is scaled to h₂₂ = 1 and its other 8 entries are
//! the parameters. Residuals of match i (4 per match, halved so that Σ‖r‖² matches
//! [`super::homography::transfer_error_sq`]): r_f = (x2 − π(H x1))/2 and r_b = (x1 − π(H⁻¹ x2))/2,
//! π(y) = (y₁/y₃, y₂/y₃). Jacobians: for entry (i, j), ∂(H x1) = eᵢ x1ⱼ and
//! ∂(H⁻¹ x2) = −H⁻¹ eᵢ (H⁻¹ x2)ⱼ; ∂π = (∂y₁₂ − π ∂y₃) / y₃.

use nalgebra::{Matrix3, SMatrix, SVector, Vector2, Vector3};

/// The four residuals of a match and their 4×8 Jacobian w.r.t. h₀…h₇ (row-major, h₂₂ fixed).
pub(crate) fn transfer_residuals(
    h: &Matrix3<f64>,
    x1: &Vector2<f64>,
    x2: &Vector2<f64>,
) -> Option<(SVector<f64, 4>, SMatrix<f64, 4, 8>)> {
    let g = h.try_inverse()?;
    let a = Vector3::new(x1.x, x1.y, 1.0);
    let b = Vector3::new(x2.x, x2.y, 1.0);
    let y = h * a;
    let w = g * b;
    if y.z.abs() < 1e-12 || w.z.abs() < 1e-12 {
        return None;
    }
    let p = y.xy() / y.z;
    let q = w.xy() / w.z;
    let res = SVector::<f64, 4>::new(
        0.5 * (x2.x - p.x),
        0.5 * (x2.y - p.y),
        0.5 * (x1.x - q.x),
        0.5 * (x1.y - q.y),
    );
    let mut jac = SMatrix::<f64, 4, 8>::zeros();
    for k in 0..8 {
        let (i, j) = (k / 3, k % 3);
        let mut dy = Vector3::zeros();
        dy[i] = a[j];
        let dp = (dy.xy() - p * dy.z) / y.z;
        let dw: Vector3<f64> = -(g.column(i) * w[j]);
        let dq = (dw.xy() - q * dw.z) / w.z;
        jac[(0, k)] = -0.5 * dp.x;
        jac[(1, k)] = -0.5 * dp.y;
        jac[(2, k)] = -0.5 * dq.x;
        jac[(3, k)] = -0.5 * dq.y;
    }
    Some((res, jac))
}

fn cost(h: &Matrix3<f64>, x1: &[Vector2<f64>], x2: &[Vector2<f64>], idx: &[usize]) -> f64 {
    idx.iter()
        .map(|&i| {
            transfer_residuals(h, &x1[i], &x2[i])
                .map(|(r, _)| r.norm_squared())
                .unwrap_or(f64::INFINITY)
        })
        .sum()
}

/// Refines H (normalized coordinates) on the masked matches; returns the input when |h₂₂| is
/// too small to fix the scale, or nothing improves.
pub fn refine_homography(
    h0: &Matrix3<f64>,
    x1n: &[Vector2<f64>],
    x2n: &[Vector2<f64>],
    mask: Option<&[bool]>,
    max_iters: usize,
) -> Matrix3<f64> {
    let idx: Vec<usize> = (0..x1n.len().min(x2n.len()))
        .filter(|&i| mask.is_none_or(|m| m.get(i).copied().unwrap_or(false)))
        .collect();
    if idx.len() < 5 || !(h0[(2, 2)].abs() > 1e-3 * h0.norm()) {
        return *h0;
    }
    let mut h = h0 / h0[(2, 2)];
    let mut c = cost(&h, x1n, x2n, &idx);
    if !c.is_finite() {
        return *h0;
    }
    let mut lambda = 1e-3;
    for _ in 0..max_iters {
        let mut jtj = SMatrix::<f64, 8, 8>::zeros();
        let mut jtr = SVector::<f64, 8>::zeros();
        for &i in &idx {
            if let Some((r, j)) = transfer_residuals(&h, &x1n[i], &x2n[i]) {
                jtj += j.transpose() * j;
                jtr += j.transpose() * r;
            }
        }
        let mut improved = false;
        for _ in 0..8 {
            let mut a = jtj;
            for k in 0..8 {
                a[(k, k)] += lambda * jtj[(k, k)].max(1e-12);
            }
            let Some(step) = a.cholesky().map(|ch| ch.solve(&(-jtr))) else {
                lambda *= 10.0;
                continue;
            };
            let mut hn = h;
            for k in 0..8 {
                hn[(k / 3, k % 3)] += step[k];
            }
            let cn = cost(&hn, x1n, x2n, &idx);
            if cn < c {
                improved = (c - cn) > 1e-12 * c;
                (h, c) = (hn, cn);
                lambda = (lambda * 0.3).max(1e-9);
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transfer_jacobian_matches_finite_differences() {
        let h = Matrix3::new(1.02, 0.03, 0.1, -0.02, 0.98, -0.05, 0.01, 0.02, 1.0);
        let (x1, x2) = (Vector2::new(0.2, -0.1), Vector2::new(0.31, -0.07));
        let (_, j) = transfer_residuals(&h, &x1, &x2).unwrap();
        // The residuals as a function of the first eight entries of H (row-major, h33 = 1).
        let f = |p: &SVector<f64, 8>| {
            let mut hp = h;
            for k in 0..8 {
                hp[(k / 3, k % 3)] = p[k];
            }
            transfer_residuals(&hp, &x1, &x2).unwrap().0
        };
        let p0 = SVector::<f64, 8>::from_fn(|k, _| h[(k / 3, k % 3)]);
        let fd = crate::filter::numerical_jacobian(f, &p0, 1e-7);
        for k in 0..8 {
            for r in 0..4 {
                assert!(
                    (fd[(r, k)] - j[(r, k)]).abs() < 1e-7,
                    "entry {k} row {r}: {} vs {}",
                    fd[(r, k)],
                    j[(r, k)]
                );
            }
        }
    }
}
