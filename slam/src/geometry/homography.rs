//! Plane-induced homography: normalized DLT (thesis Eq 4.29–4.34 with Hartley normalization),
//! RANSAC with the symmetric transfer error, and decomposition into (R, t/d, n) (Faugeras &
//! Lustman 1988, SVD method) disambiguated by cheirality.
//!
//! x2 ~ H x1. Each match gives the two rows of L h = 0 (Eq 4.34) with (X, Y) = x1, (u, v) = x2:
//! [X, Y, 1, 0, 0, 0, −uX, −uY, −u] and [0, 0, 0, X, Y, 1, −vX, −vY, −v]; 4 matches give the
//! exact nullspace, more the least-squares one; H = T2⁻¹ Ĥ T1.
//!
//! Residual: e² = (‖x2 − H x1‖² + ‖x1 − H⁻¹ x2‖²) / 4 (pixels²), which for small noise σ in both
//! images is ≈ σ²·χ²₂, the squared 4-D distance to the homography manifold (what GRIC needs).
//!
//! Decomposition: in normalized coordinates H_n = K2⁻¹ H K1 ∝ R + (t/d) nᵀ for the plane
//! nᵀ X1 = d (camera-1 frame, ‖n‖ = 1, d > 0) and X2 = R X1 + t. With H_n = U diag(d1, d2, d3) Vᵀ
//! the Faugeras cases d' = ±d2 give 8 candidates; t/d follows from t/d = (λ H_n − R) n with the
//! scale λ = ±1/d2 that makes the residual vanish. Positive depth of the matches in both views
//! leaves (generically) one or two; a remaining pair is resolved by a plane-normal prior when one
//! is given, otherwise by the smaller reprojection error, and flagged `ambiguous`.

use nalgebra::{Matrix3, Vector2, Vector3};

use super::linalg::{accumulate, mat3_from_row_major, nullspace9, smallest_eigvec, Matrix9};
use super::normalize::hartley;
use super::ransac::{ransac, RansacConfig, RansacProblem, RansacResult};
use super::triangulate::{depths, reprojection_errors, triangulate_normalized};
use crate::error::SlamError;

fn dlt_rows(x: f64, y: f64, u: f64, v: f64) -> [[f64; 9]; 2] {
    [
        [x, y, 1.0, 0.0, 0.0, 0.0, -u * x, -u * y, -u],
        [0.0, 0.0, 0.0, x, y, 1.0, -v * x, -v * y, -v],
    ]
}

/// Symmetric transfer residual e² = (‖x2 − H x1‖² + ‖x1 − H⁻¹ x2‖²)/4; +∞ on the line at infinity.
#[inline]
pub fn transfer_error_sq(
    h: &Matrix3<f64>,
    h_inv: &Matrix3<f64>,
    x1: &Vector2<f64>,
    x2: &Vector2<f64>,
) -> f64 {
    let f = h * Vector3::new(x1.x, x1.y, 1.0);
    let b = h_inv * Vector3::new(x2.x, x2.y, 1.0);
    if f.z.abs() < 1e-300 || b.z.abs() < 1e-300 {
        return f64::INFINITY;
    }
    let e = (f.xy() / f.z - x2).norm_squared() + (b.xy() / b.z - x1).norm_squared();
    if e.is_finite() {
        0.25 * e
    } else {
        f64::INFINITY
    }
}

/// Normalized DLT homography from n ≥ 4 matches (least squares for n > 4), scaled to ‖H‖_F = 1.
pub fn dlt_homography(x1: &[Vector2<f64>], x2: &[Vector2<f64>]) -> Result<Matrix3<f64>, SlamError> {
    HomographyProblem::new(x1, x2)?
        .fit_refine(&(0..x1.len()).collect::<Vec<_>>())
        .map(|m| m.0)
        .ok_or(SlamError::Degenerate("homography DLT is rank deficient"))
}

/// RANSAC problem for H: Hartley-normalized points for fitting, pixels for residuals.
pub struct HomographyProblem {
    norm1: Vec<Vector2<f64>>,
    norm2: Vec<Vector2<f64>>,
    px1: Vec<Vector2<f64>>,
    px2: Vec<Vector2<f64>>,
    t1: Matrix3<f64>,
    t2_inv: Matrix3<f64>,
}

impl HomographyProblem {
    /// Prepares the problem (normalizes once).
    pub fn new(x1: &[Vector2<f64>], x2: &[Vector2<f64>]) -> Result<Self, SlamError> {
        if x1.len() != x2.len() {
            return Err(SlamError::InvalidParameter {
                name: "x1/x2",
                reason: "lengths differ".into(),
            });
        }
        if x1.len() < 4 {
            return Err(SlamError::TooFewPoints {
                got: x1.len(),
                needed: 4,
            });
        }
        let (a, b) = (hartley(x1)?, hartley(x2)?);
        Ok(HomographyProblem {
            norm1: x1.iter().map(|p| a.apply(p)).collect(),
            norm2: x2.iter().map(|p| b.apply(p)).collect(),
            px1: x1.to_vec(),
            px2: x2.to_vec(),
            t1: a.matrix(),
            t2_inv: b.inverse_matrix(),
        })
    }

    fn finish(&self, h: &[f64; 9]) -> Option<(Matrix3<f64>, Matrix3<f64>)> {
        let h = self.t2_inv * mat3_from_row_major(h) * self.t1;
        let h = h / h.norm();
        let hi = h.try_inverse()?;
        (h.iter().chain(hi.iter()).all(|v| v.is_finite())).then_some((h, hi))
    }
}

fn collinear(a: &Vector2<f64>, b: &Vector2<f64>, c: &Vector2<f64>) -> bool {
    let (u, v) = (b - a, c - a);
    (u.x * v.y - u.y * v.x).abs() <= 1e-9 * (u.norm_squared() + v.norm_squared()).max(1e-300)
}

impl RansacProblem for HomographyProblem {
    type Model = (Matrix3<f64>, Matrix3<f64>);
    fn sample_size(&self) -> usize {
        4
    }
    fn num_data(&self) -> usize {
        self.px1.len()
    }
    fn is_degenerate(&self, s: &[usize]) -> bool {
        [&self.norm1, &self.norm2].iter().any(|p| {
            [(0, 1, 2), (0, 1, 3), (0, 2, 3), (1, 2, 3)]
                .iter()
                .any(|&(i, j, k)| collinear(&p[s[i]], &p[s[j]], &p[s[k]]))
        })
    }
    fn fit_minimal(&self, s: &[usize]) -> Vec<Self::Model> {
        let mut rows = Vec::with_capacity(8);
        for &i in s {
            let (a, b) = (self.norm1[i], self.norm2[i]);
            rows.extend(dlt_rows(a.x, a.y, b.x, b.y));
        }
        nullspace9(&rows, 1)
            .and_then(|b| self.finish(&b[0]))
            .into_iter()
            .collect()
    }
    fn fit_refine(&self, idx: &[usize]) -> Option<Self::Model> {
        let mut ata = Matrix9::zeros();
        for &i in idx {
            let (a, b) = (self.norm1[i], self.norm2[i]);
            for r in dlt_rows(a.x, a.y, b.x, b.y) {
                accumulate(&mut ata, &r);
            }
        }
        self.finish(&smallest_eigvec(ata)?)
    }
    fn residual_sq(&self, m: &Self::Model, i: usize) -> f64 {
        transfer_error_sq(&m.0, &m.1, &self.px1[i], &self.px2[i])
    }
}

/// RANSAC homography on (undistorted) pixel matches; `cfg.threshold` applies to e (pixels).
pub fn ransac_homography(
    x1: &[Vector2<f64>],
    x2: &[Vector2<f64>],
    cfg: &RansacConfig,
) -> Result<RansacResult<Matrix3<f64>>, SlamError> {
    let r = ransac(&HomographyProblem::new(x1, x2)?, cfg)?;
    Ok(RansacResult {
        model: r.model.0,
        inliers: r.inliers,
        n_inliers: r.n_inliers,
        iterations: r.iterations,
    })
}

/// One decomposition H_n ∝ R + (t/d) nᵀ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HomographyDecomposition {
    /// Rotation view 1 → view 2.
    pub r: Matrix3<f64>,
    /// Translation divided by the plane distance d (camera-1 frame plane nᵀX = d).
    pub t_over_d: Vector3<f64>,
    /// Unit plane normal in camera-1 coordinates.
    pub n: Vector3<f64>,
}

/// All candidate decompositions of a normalized-coordinate homography (up to 8; a single one
/// with t = 0 when H_n is a scaled rotation).
pub fn decompose_homography(h_n: &Matrix3<f64>) -> Vec<HomographyDecomposition> {
    if !h_n.iter().all(|v| v.is_finite()) {
        return Vec::new();
    }
    let svd = h_n.svd(true, true);
    let (Some(u), Some(vt)) = (svd.u, svd.v_t) else {
        return Vec::new();
    };
    let (d1, d2, d3) = (
        svd.singular_values[0],
        svd.singular_values[1],
        svd.singular_values[2],
    );
    if !(d3 > 1e-12 * d1) {
        return Vec::new();
    }
    let s = u.determinant() * vt.determinant();
    let v = vt.transpose();
    if (d1 - d3) < 1e-10 * d2 {
        return vec![HomographyDecomposition {
            r: u * vt * s.signum(),
            t_over_d: Vector3::zeros(),
            n: Vector3::z(),
        }];
    }
    let (q1, q2, q3) = (d1 * d1, d2 * d2, d3 * d3);
    let aux1 = ((q1 - q2) / (q1 - q3)).max(0.0).sqrt();
    let aux3 = ((q2 - q3) / (q1 - q3)).max(0.0).sqrt();
    let x1s = [aux1, aux1, -aux1, -aux1];
    let x3s = [aux3, -aux3, aux3, -aux3];
    let root = ((q1 - q2) * (q2 - q3)).max(0.0).sqrt();
    let (st, ct) = (root / ((d1 + d3) * d2), (q2 + d1 * d3) / ((d1 + d3) * d2));
    let (sp, cp) = (root / ((d1 - d3) * d2), (d1 * d3 - q2) / ((d1 - d3) * d2));
    let signs = [1.0, -1.0, -1.0, 1.0];
    let mut out = Vec::with_capacity(8);
    for i in 0..8 {
        let k = i % 4;
        let rp = if i < 4 {
            let sn = st * signs[k];
            Matrix3::new(ct, 0.0, -sn, 0.0, 1.0, 0.0, sn, 0.0, ct)
        } else {
            let sn = sp * signs[k];
            Matrix3::new(cp, 0.0, sn, 0.0, -1.0, 0.0, sn, 0.0, -cp)
        };
        let r = u * rp * vt * s;
        let n = (v * Vector3::new(x1s[k], 0.0, x3s[k])).normalize();
        // t/d from the scale λ = ±1/d2 that makes λ H_n − R rank one along n.
        let mut best: Option<(f64, Vector3<f64>)> = None;
        for lam in [1.0 / d2, -1.0 / d2] {
            let a = h_n * lam - r;
            let t = a * n;
            let res = (a - t * n.transpose()).norm();
            if best.is_none_or(|(b, _)| res < b) {
                best = Some((res, t));
            }
        }
        if let Some((res, t)) = best {
            if res < 1e-6 && t.iter().all(|x| x.is_finite()) {
                out.push(HomographyDecomposition { r, t_over_d: t, n });
            }
        }
    }
    out
}

/// The pose chosen from a homography.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HomographyPose {
    /// The selected decomposition.
    pub decomposition: HomographyDecomposition,
    /// Unit translation direction (zero for a pure rotation).
    pub t_unit: Vector3<f64>,
    /// Masked matches with positive depth in both views.
    pub n_in_front: usize,
    /// True when two physically valid decompositions remained and no prior resolved them.
    pub ambiguous: bool,
}

/// Selects the physical decomposition of `h_n` (normalized coordinates) by cheirality on the
/// masked normalized matches; `normal_prior` (camera-1 frame) resolves a remaining two-fold
/// ambiguity. Errors: [`SlamError::Degenerate`] when nothing decomposes or no match is in front.
pub fn pose_from_homography(
    h_n: &Matrix3<f64>,
    x1n: &[Vector2<f64>],
    x2n: &[Vector2<f64>],
    mask: Option<&[bool]>,
    normal_prior: Option<&Vector3<f64>>,
) -> Result<HomographyPose, SlamError> {
    let cands = decompose_homography(h_n);
    if cands.is_empty() {
        return Err(SlamError::Degenerate("homography cannot be decomposed"));
    }
    let idx: Vec<usize> = (0..x1n.len().min(x2n.len()))
        .filter(|&i| mask.is_none_or(|m| m.get(i).copied().unwrap_or(false)))
        .collect();
    // (count in front, mean reprojection error) per candidate.
    let scored: Vec<(usize, f64)> = cands
        .iter()
        .map(|c| {
            let (mut n, mut err) = (0usize, 0.0);
            for &i in &idx {
                if c.t_over_d.norm() == 0.0 {
                    n += 1;
                    continue;
                }
                if let Some((z1, z2)) = depths(&c.r, &c.t_over_d, &x1n[i], &x2n[i]) {
                    if z1 > 0.0 && z2 > 0.0 {
                        n += 1;
                        if let Some(p) = triangulate_normalized(&c.r, &c.t_over_d, &x1n[i], &x2n[i])
                        {
                            if let Some((e1, e2)) =
                                reprojection_errors(&c.r, &c.t_over_d, &p, &x1n[i], &x2n[i])
                            {
                                err += e1 + e2;
                            }
                        }
                    }
                }
            }
            (n, if n > 0 { err / n as f64 } else { f64::INFINITY })
        })
        .collect();
    let best_n = scored.iter().map(|s| s.0).max().unwrap_or(0);
    if best_n == 0 {
        return Err(SlamError::Degenerate("no point in front of both cameras"));
    }
    let near: Vec<usize> = (0..cands.len())
        .filter(|&k| scored[k].0 as f64 >= 0.9 * best_n as f64)
        .collect();
    let distinct = near.iter().any(|&k| {
        near.iter().any(|&j| {
            (cands[k].r - cands[j].r).norm() > 1e-6
                || (cands[k].t_over_d.normalize() - cands[j].t_over_d.normalize()).norm() > 1e-6
        })
    });
    let by_err = |a: &&usize, b: &&usize| scored[**a].1.total_cmp(&scored[**b].1);
    let (pick, ambiguous) = match (distinct, normal_prior) {
        (false, _) => (near[0], false),
        (true, Some(p)) => {
            let pick = near
                .iter()
                .max_by(|a, b| cands[**a].n.dot(p).total_cmp(&cands[**b].n.dot(p)))
                .copied()
                .unwrap_or(near[0]);
            (pick, false)
        }
        (true, None) => (near.iter().min_by(by_err).copied().unwrap_or(near[0]), true),
    };
    let c = cands[pick];
    let tn = c.t_over_d.norm();
    Ok(HomographyPose {
        decomposition: c,
        t_unit: if tn > 0.0 {
            c.t_over_d / tn
        } else {
            Vector3::zeros()
        },
        n_in_front: scored[pick].0,
        ambiguous,
    })
}
