//! Nistér's hidden-variable solution of the 10 cubic constraints (Nistér 2004, §3.2–3.3): the
//! fast solver used inside RANSAC.
//!
//! The constraint matrix is reordered over the monomials [x³, y³, x²y, xy², x²z, x², y²z, y², xyz,
//! xy | xz², xz, x, yz², yz, y, z³, z², z, 1] ([`NISTER`]) and the first 10 are eliminated
//! (Gauss–Jordan, a 10×10 solve). With rows ⟨e⟩…⟨j⟩ led by x²z, x², y²z, y², xyz, xy, the three
//! differences ⟨k⟩ = ⟨e⟩ − z⟨f⟩, ⟨l⟩ = ⟨g⟩ − z⟨h⟩, ⟨m⟩ = ⟨i⟩ − z⟨j⟩ cancel their leading
//! monomials and leave B(z) [x, y, 1]ᵀ = 0 with B a 3×3 matrix of polynomials in z of degrees
//! (3, 3, 4) by column. Hence det B(z) = 0, a polynomial of degree 10 whose real roots are found
//! by Sturm sequences ([`super::sturm`]); for each root, [x, y, 1] is the cross product of two
//! rows of B(z) (the pair with the largest cross product).

use nalgebra::{Matrix3, SMatrix};

use super::constraints::{essential_at, polish, Constraints};
use super::sturm::{real_roots, MAX_DEG};

/// NISTER[k]: index (in the graded order of [`super::constraints::EXP`]) of Nistér's k-th
/// monomial.
const NISTER: [usize; 20] = [
    0, 6, 1, 3, 2, 10, 7, 13, 4, 11, 5, 12, 16, 8, 14, 17, 9, 15, 18, 19,
];

/// A polynomial in z, ascending coefficients.
type ZPoly = [f64; MAX_DEG + 1];

fn mul(a: &ZPoly, b: &ZPoly, da: usize, db: usize) -> ZPoly {
    let mut o = [0.0; MAX_DEG + 1];
    for i in 0..=da {
        for j in 0..=db {
            o[i + j] += a[i] * b[j];
        }
    }
    o
}

fn sub(a: &ZPoly, b: &ZPoly) -> ZPoly {
    std::array::from_fn(|i| a[i] - b[i])
}

/// All real solutions, or `None` when the elimination is singular or not finite (the caller
/// then uses the action-matrix solver); `polish_steps` Gauss–Newton steps refine each root.
pub(super) fn solve_nister(
    b: &[[f64; 9]],
    c: &Constraints,
    polish_steps: usize,
) -> Option<Vec<Matrix3<f64>>> {
    let lead = SMatrix::<f64, 10, 10>::from_fn(|i, j| c[(i, NISTER[j])]);
    let tail = SMatrix::<f64, 10, 10>::from_fn(|i, j| c[(i, NISTER[10 + j])]);
    let g = lead.lu().solve(&tail)?;
    if !g.iter().all(|v| v.is_finite()) {
        return None;
    }
    // Row r of the eliminated system: lead_r + Σₖ G[r][k] tail_k = 0, tail = [xz², xz, x, yz²,
    // yz, y, z³, z², z, 1]. ⟨p⟩ − z⟨q⟩ for (p, q) ∈ {(4, 5), (6, 7), (8, 9)}: row of B.
    let mut bm = [[[0.0; MAX_DEG + 1]; 3]; 3];
    for (row, (p, q)) in [(4, 5), (6, 7), (8, 9)].into_iter().enumerate() {
        let (gp, gq) = (|k| g[(p, k)], |k| g[(q, k)]);
        for (col, k0) in [(0, 0), (1, 3)] {
            let e = &mut bm[row][col];
            e[0] = gp(k0 + 2);
            e[1] = gp(k0 + 1) - gq(k0 + 2);
            e[2] = gp(k0) - gq(k0 + 1);
            e[3] = -gq(k0);
        }
        let e = &mut bm[row][2];
        e[0] = gp(9);
        e[1] = gp(8) - gq(9);
        e[2] = gp(7) - gq(8);
        e[3] = gp(6) - gq(7);
        e[4] = -gq(6);
    }
    // det B by the first row: cofactors of degree 7 (b₀₀, b₀₁) and 6 (b₀₂).
    let cof = |r1: usize, c1: usize, r2: usize, c2: usize, d1: usize, d2: usize| {
        sub(
            &mul(&bm[r1][c1], &bm[r2][c2], d1, d2),
            &mul(&bm[r1][c2], &bm[r2][c1], d2, d1),
        )
    };
    let c00 = cof(1, 1, 2, 2, 3, 4);
    let c01 = cof(1, 0, 2, 2, 3, 4);
    let c02 = cof(1, 0, 2, 1, 3, 3);
    let det = sub(
        &mul(&bm[0][0], &c00, 3, 7),
        &sub(&mul(&bm[0][1], &c01, 3, 7), &mul(&bm[0][2], &c02, 4, 6)),
    );
    let (roots, n) = real_roots(&det)?;
    let mut out = Vec::with_capacity(n);
    for &z in &roots[..n] {
        let r: [[f64; 3]; 3] = std::array::from_fn(|i| {
            std::array::from_fn(|j| bm[i][j].iter().rev().fold(0.0, |a, &cf| a * z + cf))
        });
        let cross = |a: &[f64; 3], b: &[f64; 3]| {
            [
                a[1] * b[2] - a[2] * b[1],
                a[2] * b[0] - a[0] * b[2],
                a[0] * b[1] - a[1] * b[0],
            ]
        };
        let v = [
            cross(&r[0], &r[1]),
            cross(&r[0], &r[2]),
            cross(&r[1], &r[2]),
        ]
        .into_iter()
        .max_by(|a, b| a[2].abs().total_cmp(&b[2].abs()))?;
        if !(v[2].abs() > 0.0) {
            continue;
        }
        let root = polish(c, (v[0] / v[2], v[1] / v[2], z), polish_steps);
        out.extend(essential_at(b, root));
    }
    Some(out)
}
