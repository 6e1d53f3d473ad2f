//! Small dense linear-algebra helpers shared by the two-view estimators: skew matrices,
//! exact nullspaces of k×9 systems by Gaussian elimination (minimal solvers), and the
//! least-squares nullspace of a stacked system through the eigen-decomposition of AᵀA
//! (over-determined refits).

use nalgebra::{Matrix3, SMatrix, SymmetricEigen, Vector3};

/// 9×9 matrix (normal equations of the 8-point / DLT systems).
pub(crate) type Matrix9 = SMatrix<f64, 9, 9>;

/// The cross-product matrix [v]× with [v]× w = v × w (thesis Eq 4.85).
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Exact nullspace of a k×9 system (k ≤ 9) by Gauss–Jordan elimination with full pivoting.
///
/// Returns an orthonormal basis of the nullspace when the system has rank exactly `9 − dim`,
/// `None` when it is rank deficient (a degenerate sample) or not finite.
pub(crate) fn nullspace9(rows: &[[f64; 9]], dim: usize) -> Option<Vec<[f64; 9]>> {
    let k = rows.len();
    let rank = 9 - dim;
    if k < rank {
        return None;
    }
    let mut a: Vec<[f64; 9]> = rows.to_vec();
    let mut cols: [usize; 9] = [0, 1, 2, 3, 4, 5, 6, 7, 8];
    let scale = a
        .iter()
        .flat_map(|r| r.iter())
        .fold(0.0_f64, |m, v| m.max(v.abs()));
    if !scale.is_finite() || scale == 0.0 {
        return None;
    }
    let tol = 1e-11 * scale;
    for p in 0..rank {
        // Full pivot search over the remaining block.
        let (mut pr, mut pc, mut best) = (p, p, 0.0);
        for (r, row) in a.iter().enumerate().skip(p) {
            for (c, &col) in cols.iter().enumerate().skip(p) {
                let v = row[col].abs();
                if v > best {
                    (pr, pc, best) = (r, c, v);
                }
            }
        }
        if best <= tol {
            return None;
        }
        a.swap(p, pr);
        cols.swap(p, pc);
        let piv = a[p][cols[p]];
        let prow = a[p];
        for (r, row) in a.iter_mut().enumerate() {
            if r == p {
                continue;
            }
            let f = row[cols[p]] / piv;
            if f != 0.0 {
                for c in 0..9 {
                    row[c] -= f * prow[c];
                }
            }
        }
    }
    // Rank must not exceed `rank`: remaining rows should be ~0.
    for row in a.iter().skip(rank) {
        if cols.iter().skip(rank).any(|&c| row[c].abs() > 1e3 * tol) {
            return None;
        }
    }
    // Each free column gives one nullspace vector: x_free = e_j, x_pivot = -a[p][free]/a[p][pivot].
    let mut basis: Vec<[f64; 9]> = Vec::with_capacity(dim);
    for j in rank..9 {
        let mut v = [0.0; 9];
        v[cols[j]] = 1.0;
        for p in 0..rank {
            v[cols[p]] = -a[p][cols[j]] / a[p][cols[p]];
        }
        // Gram–Schmidt against the previous vectors.
        for b in &basis {
            let d: f64 = v.iter().zip(b.iter()).map(|(x, y)| x * y).sum();
            for c in 0..9 {
                v[c] -= d * b[c];
            }
        }
        let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        if !(n > 0.0) || !n.is_finite() {
            return None;
        }
        for x in v.iter_mut() {
            *x /= n;
        }
        basis.push(v);
    }
    Some(basis)
}

/// Adds the outer product r rᵀ to the (upper triangle of the) normal matrix.
#[inline]
pub(crate) fn accumulate(ata: &mut Matrix9, r: &[f64; 9]) {
    for i in 0..9 {
        let ri = r[i];
        for j in i..9 {
            ata[(i, j)] += ri * r[j];
        }
    }
}

/// Unit eigenvector of the smallest eigenvalue of a symmetric 9×9 matrix given by its upper
/// triangle: the least-squares solution of A x = 0, ‖x‖ = 1.
pub(crate) fn smallest_eigvec(mut ata: Matrix9) -> Option<[f64; 9]> {
    for i in 0..9 {
        for j in 0..i {
            ata[(i, j)] = ata[(j, i)];
        }
    }
    if !ata.iter().all(|v| v.is_finite()) {
        return None;
    }
    let eig = SymmetricEigen::try_new(ata, 1e-15, 1000)?;
    let (imin, _) = eig
        .eigenvalues
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))?;
    let v = eig.eigenvectors.column(imin);
    let mut out = [0.0; 9];
    for (o, x) in out.iter_mut().zip(v.iter()) {
        *o = *x;
    }
    Some(out)
}

/// Row-major 9-vector → 3×3 matrix.
pub(crate) fn mat3_from_row_major(v: &[f64; 9]) -> Matrix3<f64> {
    Matrix3::new(v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8])
}

/// Scales a matrix to unit Frobenius norm (keeps it when the norm is zero or not finite).
pub(crate) fn unit_frobenius(m: Matrix3<f64>) -> Matrix3<f64> {
    let n = m.norm();
    if n > 0.0 && n.is_finite() {
        m / n
    } else {
        m
    }
}

/// Median of a slice (sorted copy); 0 when empty.
pub(crate) fn median(values: &[f64]) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    let mut v = values.to_vec();
    v.sort_by(|a, b| a.total_cmp(b));
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    }
}
