//! The calibrated 5-point relative pose solver (Nistér 2004, in the Gröbner-basis / action-matrix
//! form of Stewénius, Engels & Nistér 2006) and its RANSAC estimation.
//!
//! Five matches in normalized coordinates give 5 rows of the epipolar system (Eq 4.89–4.91);
//! its 4-D nullspace parametrizes E = x E₁ + y E₂ + z E₃ + E₄. The essential-matrix constraints
//! det E = 0 and 2 E Eᵀ E − tr(E Eᵀ) E = 0 give 10 cubic equations in (x, y, z), written over the
//! 20 monomials of degree ≤ 3 in graded order [x³, x²y, x²z, xy², xyz, xz², y³, y²z, yz², z³ | x²,
//! xy, xz, y², yz, z², x, y, z, 1]. Eliminating the 10 cubic monomials (10×10 solve) expresses
//! them in the quotient-ring basis b = [x², xy, xz, y², yz, z², x, y, z, 1]; multiplication by x
//! maps b to [x³, x²y, x²z, xy², xyz, xz², x², xy, xz, x], giving the 10×10 action matrix M with
//! M b = x b at every solution. Its real eigenvalues are the x of the (up to 10) real solutions;
//! y, z follow from the eigenvector (a 6×5 least-squares solve given x).
//!
//! RANSAC residual: the Sampson distance in normalized coordinates (threshold = pixels / focal);
//! refit on inliers: normalized 8-point on the inliers followed by the singular-value correction.

use nalgebra::{Matrix3, SMatrix, Vector2};

use super::eigenvalues::eigenvalues;
use super::epipolar::{EpipolarProblem, EpipolarSolver};
use super::essential::correct_essential;
use super::fundamental::epipolar_row;
use super::linalg::{mat3_from_row_major, nullspace9, smallest_eigvec};
use super::ransac::{ransac, RansacConfig, RansacResult};
use crate::error::SlamError;

type Poly = [f64; 20];

const EXP: [(usize, usize, usize); 20] = [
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

/// A linear polynomial a_x x + a_y y + a_z z + a_1 as a full polynomial.
fn lin_poly(l: &[f64; 4]) -> Poly {
    let mut p = [0.0; 20];
    p[16..20].copy_from_slice(l);
    p
}

/// p · l for p of degree ≤ 2 and l linear.
fn mul_lin(p: &Poly, l: &[f64; 4]) -> Poly {
    let mut out = [0.0; 20];
    for (i, &c) in p.iter().enumerate().skip(10) {
        if c == 0.0 {
            continue;
        }
        for v in 0..4 {
            out[LIN_MUL[i][v] as usize] += c * l[v];
        }
    }
    out
}

fn add(a: &Poly, b: &Poly, s: f64) -> Poly {
    let mut o = *a;
    for (x, y) in o.iter_mut().zip(b) {
        *x += s * y;
    }
    o
}

/// All essential matrices (unit Frobenius norm) consistent with 5 normalized matches.
pub fn five_point(x1n: &[Vector2<f64>], x2n: &[Vector2<f64>]) -> Vec<Matrix3<f64>> {
    if x1n.len() != 5 || x2n.len() != 5 {
        return Vec::new();
    }
    let rows: Vec<[f64; 9]> = (0..5)
        .map(|i| epipolar_row(x1n[i].x, x1n[i].y, x2n[i].x, x2n[i].y))
        .collect();
    match nullspace9(&rows, 4) {
        Some(basis) => solve_from_basis(&basis, 3),
        None => Vec::new(),
    }
}

/// Solves the 10 cubic constraints for the nullspace basis `b`; `polish_steps` Gauss–Newton
/// steps refine each root.
fn solve_from_basis(b: &[[f64; 9]], polish_steps: usize) -> Vec<Matrix3<f64>> {
    // E[i][j] = x b0 + y b1 + z b2 + b3 (row-major index 3i + j).
    let e: [[[f64; 4]; 3]; 3] =
        std::array::from_fn(|i| std::array::from_fn(|j| std::array::from_fn(|k| b[k][3 * i + j])));
    let ep: [[Poly; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| lin_poly(&e[i][j])));
    let mut eet = [[[0.0; 20]; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            for k in 0..3 {
                eet[i][j] = add(&eet[i][j], &mul_lin(&ep[i][k], &e[j][k]), 1.0);
            }
        }
    }
    let tr = add(&add(&eet[0][0], &eet[1][1], 1.0), &eet[2][2], 1.0);
    let mut c = SMatrix::<f64, 10, 20>::zeros();
    let minor = |a: usize, b: usize, cc: usize, d: usize| {
        add(
            &mul_lin(&ep[1][a], &e[2][b]),
            &mul_lin(&ep[1][cc], &e[2][d]),
            -1.0,
        )
    };
    let det = add(
        &add(
            &mul_lin(&minor(1, 2, 2, 1), &e[0][0]),
            &mul_lin(&minor(0, 2, 2, 0), &e[0][1]),
            -1.0,
        ),
        &mul_lin(&minor(0, 1, 1, 0), &e[0][2]),
        1.0,
    );
    for (k, v) in det.iter().enumerate() {
        c[(0, k)] = *v;
    }
    for i in 0..3 {
        for j in 0..3 {
            let mut p = mul_lin(&tr, &e[i][j]);
            for v in p.iter_mut() {
                *v = -*v;
            }
            for k in 0..3 {
                p = add(&p, &mul_lin(&eet[i][k], &e[k][j]), 2.0);
            }
            for (m, v) in p.iter().enumerate() {
                c[(1 + 3 * i + j, m)] = *v;
            }
        }
    }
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
        if let Some((x, y, z)) = solve_yz(&g, re).map(|(y, z)| polish(&c, re, y, z, polish_steps)) {
            let mut v = [0.0; 9];
            for (k, vk) in v.iter_mut().enumerate() {
                *vk = x * b[0][k] + y * b[1][k] + z * b[2][k] + b[3][k];
            }
            let em = mat3_from_row_major(&v);
            let n = em.norm();
            if n > 0.0 && n.is_finite() {
                out.push(em / n);
            }
        }
    }
    out
}

/// Gauss–Newton polish of a root (x, y, z) of the 10 cubic constraints.
fn polish(
    c: &SMatrix<f64, 10, 20>,
    mut x: f64,
    mut y: f64,
    mut z: f64,
    steps: usize,
) -> (f64, f64, f64) {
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

/// The 5-point minimal solver for E (least-squares refit: normalized 8-point on the inliers
/// followed by the singular-value correction).
#[derive(Debug, Clone, Copy, Default)]
pub struct FivePoint;

impl EpipolarSolver for FivePoint {
    const SAMPLE_SIZE: usize = 5;
    fn check(x1n: &[Vector2<f64>], x2n: &[Vector2<f64>]) -> Result<(), SlamError> {
        if x1n.len() != x2n.len() {
            return Err(SlamError::InvalidParameter {
                name: "x1n/x2n",
                reason: "lengths differ".into(),
            });
        }
        if x1n.len() < 5 {
            return Err(SlamError::TooFewPoints {
                got: x1n.len(),
                needed: 5,
            });
        }
        Ok(())
    }
    fn fit_minimal(p: &EssentialProblem, s: &[usize]) -> Vec<Matrix3<f64>> {
        let rows: Vec<[f64; 9]> = s
            .iter()
            .map(|&i| {
                let (a, b, c, d) = p.m.get(i);
                epipolar_row(a, b, c, d)
            })
            .collect();
        match nullspace9(&rows, 4) {
            Some(basis) => solve_from_basis(&basis, 0),
            None => Vec::new(),
        }
    }
    fn fit_refine(p: &EssentialProblem, idx: &[usize]) -> Option<Matrix3<f64>> {
        let e = mat3_from_row_major(&smallest_eigvec(p.normal_matrix(idx))?);
        correct_essential(&(p.t2t * e * p.t1))
    }
}

/// RANSAC problem for E with the 5-point minimal solver on normalized (undistorted, K removed)
/// matches (stored once, scrambled).
pub type EssentialProblem = EpipolarProblem<FivePoint>;

/// RANSAC essential matrix (5-point) on normalized matches; `cfg.threshold` is the Sampson
/// distance in normalized units (pixels / focal length).
pub fn ransac_essential(
    x1n: &[Vector2<f64>],
    x2n: &[Vector2<f64>],
    cfg: &RansacConfig,
) -> Result<RansacResult<Matrix3<f64>>, SlamError> {
    ransac(&EssentialProblem::new(x1n, x2n)?, cfg)
}
