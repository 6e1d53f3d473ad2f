//! The Gröbner-basis / action-matrix solution of the 10 cubic constraints (Stewénius, Engels &
//! Nistér 2006): the reference solver, and the fallback of the polynomial solver
//! ([`super::nister`]) when its elimination is singular.
//!
//! Eliminating the 10 cubic monomials from the constraint matrix C (10×10 solve, G = C₃⁻¹ C₂)
//! expresses them in the quotient-ring basis b = [x², xy, xz, y², yz, z², x, y, z, 1];
//! multiplication by x maps b to [x³, x²y, x²z, xy², xyz, xz², x², xy, xz, x], giving the 10×10
//! action matrix M with M b = x b at every solution. Its real eigenvalues ([`eigenvalues`]) are
//! the x of the (up to 10) real solutions; y, z follow from the eigenvector equations (a 6×5
//! least-squares solve given x).

use nalgebra::{Matrix3, SMatrix};

use super::constraints::{essential_at, polish, Constraints};
use crate::geometry::eigenvalues::eigenvalues;

/// All real solutions for the nullspace basis `b` with constraint matrix `c`; `polish_steps`
/// Gauss–Newton steps refine each root.
pub(super) fn solve_groebner(
    b: &[[f64; 9]],
    c: &Constraints,
    polish_steps: usize,
) -> Vec<Matrix3<f64>> {
    let c3: SMatrix<f64, 10, 10> = c.fixed_columns::<10>(0).into_owned();
    let c2: SMatrix<f64, 10, 10> = c.fixed_columns::<10>(10).into_owned();
    let Some(g) = c3.lu().solve(&c2) else {
        return Vec::new();
    };
    if !g.iter().all(|v| v.is_finite()) {
        return Vec::new();
    }
    let mut m = [[0.0; 10]; 10];
    for (i, row) in m.iter_mut().take(6).enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = -g[(i, j)];
        }
    }
    m[6][0] = 1.0;
    m[7][1] = 1.0;
    m[8][2] = 1.0;
    m[9][6] = 1.0;
    let Some(eig) = eigenvalues(m) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for &(re, im) in eig.iter() {
        if im.abs() > 1e-8 * (1.0 + re.abs()) {
            continue;
        }
        if let Some(root) = solve_yz(&g, re).map(|(y, z)| polish(c, (re, y, z), polish_steps)) {
            out.extend(essential_at(b, root));
        }
    }
    out
}

/// Given an eigenvalue x, solves the eigenvector equations x·bᵢ + Σⱼ Gᵢⱼ bⱼ = 0 (i = 0..5) for
/// w = (y², yz, z², y, z) by least squares; returns (y, z).
fn solve_yz(g: &SMatrix<f64, 10, 10>, x: f64) -> Option<(f64, f64)> {
    let mut a = SMatrix::<f64, 6, 5>::zeros();
    let mut rhs = SMatrix::<f64, 6, 1>::zeros();
    for i in 0..6 {
        let d = |k: usize| if i == k { 1.0 } else { 0.0 };
        a[(i, 0)] = g[(i, 3)] + x * d(3);
        a[(i, 1)] = g[(i, 4)] + x * d(4);
        a[(i, 2)] = g[(i, 5)] + x * d(5);
        a[(i, 3)] = g[(i, 7)] + x * g[(i, 1)] + x * x * d(1);
        a[(i, 4)] = g[(i, 8)] + x * g[(i, 2)] + x * x * d(2);
        rhs[i] = -(g[(i, 0)] * x * x + g[(i, 6)] * x + g[(i, 9)] + x * x * x * d(0));
    }
    let ata = a.transpose() * a;
    let w = ata.lu().solve(&(a.transpose() * rhs))?;
    (w[3].is_finite() && w[4].is_finite()).then_some((w[3], w[4]))
}
