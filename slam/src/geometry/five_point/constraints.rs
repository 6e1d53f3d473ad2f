//! The 10 cubic essential-matrix constraints of the 5-point problem (Nistér 2004, Eq 2–3;
//! thesis §4.3.2 for E itself) and the Gauss–Newton polish of a root.
//!
//! With E = x E₁ + y E₂ + z E₃ + E₄ (the 4-D nullspace of the 5 epipolar rows, Eq 4.89–4.91),
//! det E = 0 and 2 E Eᵀ E − tr(E Eᵀ) E = 0 are 10 cubics in (x, y, z), stored as the rows of a
//! 10×20 matrix over the monomials in graded order [`EXP`]: [x³, x²y, x²z, xy², xyz, xz², y³,
//! y²z, yz², z³ | x², xy, xz, y², yz, z², x, y, z, 1].

use nalgebra::{Matrix3, SMatrix};

use crate::geometry::linalg::mat3_from_row_major;

/// A polynomial of degree ≤ 3 in (x, y, z), coefficients over [`EXP`].
type Poly = [f64; 20];

/// The 10×20 constraint matrix: C · m(x, y, z) = 0 at every solution.
pub(super) type Constraints = SMatrix<f64, 10, 20>;

/// Exponents (of x, y, z) of the 20 monomials, graded order.
pub(super) const EXP: [(usize, usize, usize); 20] = [
    (3, 0, 0),
    (2, 1, 0),
    (2, 0, 1),
    (1, 2, 0),
    (1, 1, 1),
    (1, 0, 2),
    (0, 3, 0),
    (0, 2, 1),
    (0, 1, 2),
    (0, 0, 3),
    (2, 0, 0),
    (1, 1, 0),
    (1, 0, 1),
    (0, 2, 0),
    (0, 1, 1),
    (0, 0, 2),
    (1, 0, 0),
    (0, 1, 0),
    (0, 0, 1),
    (0, 0, 0),
];

/// LIN_MUL[i][v]: index of monomial i times variable v (x, y, z, 1); 255 when degree > 3.
const LIN_MUL: [[u8; 4]; 20] = build_lin_mul();

const fn build_lin_mul() -> [[u8; 4]; 20] {
    let mut t = [[255u8; 4]; 20];
    let mut i = 0;
    while i < 20 {
        let (a, b, c) = EXP[i];
        let targets = [(a + 1, b, c), (a, b + 1, c), (a, b, c + 1), (a, b, c)];
        let mut v = 0;
        while v < 4 {
            let (ta, tb, tc) = targets[v];
            let mut k = 0;
            while k < 20 {
                let (ea, eb, ec) = EXP[k];
                if ea == ta && eb == tb && ec == tc {
                    t[i][v] = k as u8;
                }
                k += 1;
            }
            v += 1;
        }
        i += 1;
    }
    t
}

/// A linear polynomial [a_x, a_y, a_z, a_1].
type Lin = [f64; 4];
/// A polynomial of degree ≤ 2, coefficients over the last 10 monomials of [`EXP`].
type Quad = [f64; 10];

/// l · m.
#[inline(always)]
fn mul_ll(l: &Lin, m: &Lin) -> Quad {
    [
        l[0] * m[0],
        l[0] * m[1] + l[1] * m[0],
        l[0] * m[2] + l[2] * m[0],
        l[1] * m[1],
        l[1] * m[2] + l[2] * m[1],
        l[2] * m[2],
        l[0] * m[3] + l[3] * m[0],
        l[1] * m[3] + l[3] * m[1],
        l[2] * m[3] + l[3] * m[2],
        l[3] * m[3],
    ]
}

/// out += s · q · l.
#[inline(always)]
fn add_ql(out: &mut Poly, q: &Quad, l: &Lin, s: f64) {
    for (k, &qk) in q.iter().enumerate() {
        let c = s * qk;
        for v in 0..4 {
            out[LIN_MUL[10 + k][v] as usize] += c * l[v];
        }
    }
}

/// The 10 cubic constraints for the nullspace basis `b` (E = x b₀ + y b₁ + z b₂ + b₃, each
/// row-major): row 0 is det E, rows 1 + 3i + j the entries (i, j) of 2 E Eᵀ E − tr(E Eᵀ) E,
/// computed as Σₖ (2 (E Eᵀ)ᵢₖ − δᵢₖ tr(E Eᵀ)) Eₖⱼ.
pub(super) fn constraints(b: &[[f64; 9]]) -> Constraints {
    // E[i][j] = x b0 + y b1 + z b2 + b3 (row-major index 3i + j).
    let e: [[Lin; 3]; 3] =
        std::array::from_fn(|i| std::array::from_fn(|j| std::array::from_fn(|k| b[k][3 * i + j])));
    let mut eet = [[[0.0; 10]; 3]; 3];
    for i in 0..3 {
        for j in i..3 {
            let mut q = [0.0; 10];
            for (eik, ejk) in e[i].iter().zip(&e[j]) {
                let p = mul_ll(eik, ejk);
                q.iter_mut().zip(&p).for_each(|(a, b)| *a += b);
            }
            eet[i][j] = q;
            eet[j][i] = q;
        }
    }
    let tr: Quad = std::array::from_fn(|m| eet[0][0][m] + eet[1][1][m] + eet[2][2][m]);
    let a: [[Quad; 3]; 3] = std::array::from_fn(|i| {
        std::array::from_fn(|k| {
            std::array::from_fn(|m| 2.0 * eet[i][k][m] - if i == k { tr[m] } else { 0.0 })
        })
    });
    let mut c = Constraints::zeros();
    let mut det = [0.0; 20];
    let minor = |j0: usize, j1: usize| -> Quad {
        let (p, q) = (mul_ll(&e[1][j0], &e[2][j1]), mul_ll(&e[1][j1], &e[2][j0]));
        std::array::from_fn(|m| p[m] - q[m])
    };
    add_ql(&mut det, &minor(1, 2), &e[0][0], 1.0);
    add_ql(&mut det, &minor(0, 2), &e[0][1], -1.0);
    add_ql(&mut det, &minor(0, 1), &e[0][2], 1.0);
    for (k, v) in det.iter().enumerate() {
        c[(0, k)] = *v;
    }
    for i in 0..3 {
        for j in 0..3 {
            let mut p = [0.0; 20];
            for k in 0..3 {
                add_ql(&mut p, &a[i][k], &e[k][j], 1.0);
            }
            for (m, v) in p.iter().enumerate() {
                c[(1 + 3 * i + j, m)] = *v;
            }
        }
    }
    c
}

/// Gauss–Newton polish of a root (x, y, z) of the 10 cubic constraints.
pub(super) fn polish(c: &Constraints, root: (f64, f64, f64), steps: usize) -> (f64, f64, f64) {
    let (mut x, mut y, mut z) = root;
    for _ in 0..steps {
        let pw = |v: f64, e: usize| -> f64 { (0..e).fold(1.0, |a, _| a * v) };
        let mut m = SMatrix::<f64, 20, 1>::zeros();
        let mut dm = SMatrix::<f64, 20, 3>::zeros();
        for (k, &(a, b, cc)) in EXP.iter().enumerate() {
            m[k] = pw(x, a) * pw(y, b) * pw(z, cc);
            if a > 0 {
                dm[(k, 0)] = a as f64 * pw(x, a - 1) * pw(y, b) * pw(z, cc);
            }
            if b > 0 {
                dm[(k, 1)] = b as f64 * pw(x, a) * pw(y, b - 1) * pw(z, cc);
            }
            if cc > 0 {
                dm[(k, 2)] = cc as f64 * pw(x, a) * pw(y, b) * pw(z, cc - 1);
            }
        }
        let r = c * m;
        let j = c * dm;
        let Some(step) = (j.transpose() * j).lu().solve(&(j.transpose() * r)) else {
            break;
        };
        if !step.iter().all(|v| v.is_finite()) {
            break;
        }
        (x, y, z) = (x - step[0], y - step[1], z - step[2]);
        if step.norm() < 1e-15 * (1.0 + x.abs() + y.abs() + z.abs()) {
            break;
        }
    }
    (x, y, z)
}

/// E = x b₀ + y b₁ + z b₂ + b₃ scaled to unit Frobenius norm (`None` when zero or not finite).
pub(super) fn essential_at(b: &[[f64; 9]], (x, y, z): (f64, f64, f64)) -> Option<Matrix3<f64>> {
    let mut v = [0.0; 9];
    for (k, vk) in v.iter_mut().enumerate() {
        *vk = x * b[0][k] + y * b[1][k] + z * b[2][k] + b[3][k];
    }
    let em = mat3_from_row_major(&v);
    let n = em.norm();
    (n > 0.0 && n.is_finite()).then(|| em / n)
}
