//! Metric loop verification by planar PnP: the body motion `u = (dx, dy, dθ)` from an old
//! keyframe i to the current keyframe j, from old landmarks (3D, camera-i frame, see
//! [`crate::vo::landmarks`]) matched to current keypoints (ideal normalized coordinates).
//!
//! Model (frames as in `landmarks`): a landmark `X_i` is `Y = R_bc X_i + p_bc` in body i; in
//! camera j it is `X_j = R_bcᵀ (R_z(θ)ᵀ (Y − t) − p_bc)` with `t = (dx, dy, 0)`; the residual is
//! `π(X_j) − n_j`, π(X) = (X/Z, Y/Z). The ground robot's 3 DOF need two points; with θ fixed
//! (from the two-view rotation) `X_j` is affine in (dx, dy), so one point gives two linear
//! equations: a 1-point RANSAC. The winner is refined by Gauss–Newton on all three parameters
//! (analytic Jacobian, checked against finite differences), inliers re-selected, refined again.
//!
//! Covariance. Each point's residual has covariance `σ²I + g gᵀ σ_d²` (keypoint noise plus the
//! landmark's depth noise mapped into camera j, `g = ∂r/∂d`), whose inverse W weights the
//! Gauss–Newton; to first order the motion's covariance is `H⁻¹ = (Σ JᵀWJ)⁻¹`, scaled up by the
//! variance factor χ²/(2n − 3) when the residuals are larger than modelled. That first order is
//! not enough for the landmarks this verifies: J, W and r are all evaluated at the *noisy*
//! landmark, so the score `Σ JᵀWr` has a nonzero mean of second order in the depth noise,
//! `b = ½ Σ_k σ_d,k² ∂²(J_kᵀW_k r_k)/∂d_k²` (an errors-in-variables bias). It is the same sign for
//! every point, so it adds up over n points while the random part grows as √n: with 120
//! landmarks at 5 % depth noise the bias `β = H⁻¹ b` is about 2σ, and `H⁻¹` alone gives a mean
//! NEES of 6.9 where 3 is consistent. The reported covariance is the mean squared error
//! `H⁻¹ + ββᵀ` (β from central differences along each ray); `depth_noise_is_in_the_covariance`
//! checks its NEES against the χ² band.

use nalgebra::{Matrix2, Matrix2x3, Matrix3, Vector2, Vector3};

use crate::vo::extrinsics::CameraMount;

/// A metric relative pose from PnP.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanarPnp {
    /// Body motion (dx, dy, dθ) from keyframe i to keyframe j, in body-i coordinates.
    pub motion: Vector3<f64>,
    /// Its covariance from the reprojection residuals.
    pub cov: Matrix3<f64>,
    /// Inlier count.
    pub inliers: usize,
    /// RMS reprojection residual of the inliers (normalized units).
    pub rms: f64,
    /// Indices of the inlier correspondences.
    pub inlier_set: Vec<usize>,
}

pub(crate) struct Model {
    r_bc: Matrix3<f64>,
    p_bc: Vector3<f64>,
}

impl Model {
    pub(crate) fn new(mount: &CameraMount) -> Self {
        let b_t_c = mount.b_t_c();
        Model {
            r_bc: b_t_c.rotation.to_rotation_matrix().into_inner(),
            p_bc: b_t_c.translation.vector,
        }
    }

    fn rz(theta: f64) -> Matrix3<f64> {
        let (s, c) = theta.sin_cos();
        Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
    }

    /// The landmark in camera j, and its derivative with respect to (dx, dy, θ).
    fn point_in_j(&self, u: &Vector3<f64>, x_i: &Vector3<f64>) -> (Vector3<f64>, Matrix3<f64>) {
        let y = self.r_bc * x_i + self.p_bc - Vector3::new(u.x, u.y, 0.0);
        let rzt = Self::rz(u.z).transpose();
        let x_j = self.r_bc.transpose() * (rzt * y - self.p_bc);
        let (s, c) = u.z.sin_cos();
        // d(R_z(θ)ᵀ)/dθ
        let drzt = Matrix3::new(-s, c, 0.0, -c, -s, 0.0, 0.0, 0.0, 0.0);
        let a = self.r_bc.transpose() * rzt;
        let mut d = Matrix3::zeros();
        d.set_column(0, &(-a.column(0)));
        d.set_column(1, &(-a.column(1)));
        d.set_column(2, &(self.r_bc.transpose() * drzt * y));
        (x_j, d)
    }

    /// Residual π(X_j) − n and its 2×3 Jacobian; `None` behind the camera.
    pub(crate) fn residual(
        &self,
        u: &Vector3<f64>,
        x_i: &Vector3<f64>,
        n: &Vector2<f64>,
    ) -> Option<(Vector2<f64>, Matrix2x3<f64>)> {
        self.residual_full(u, x_i, n).map(|(r, j, _)| (r, j))
    }

    /// Residual π(X_j) − n with its Jacobians with respect to the motion u (2×3) and to the
    /// landmark X_i (2×3); `None` behind the camera.
    pub(crate) fn residual_full(
        &self,
        u: &Vector3<f64>,
        x_i: &Vector3<f64>,
        n: &Vector2<f64>,
    ) -> Option<(Vector2<f64>, Matrix2x3<f64>, Matrix2x3<f64>)> {
        let (p, d) = self.point_in_j(u, x_i);
        if p.z <= 1e-6 {
            return None;
        }
        let iz = 1.0 / p.z;
        let r = Vector2::new(p.x * iz, p.y * iz) - n;
        let dpi = Matrix2x3::new(iz, 0.0, -p.x * iz * iz, 0.0, iz, -p.y * iz * iz);
        let dx = self.r_bc.transpose() * Self::rz(u.z).transpose() * self.r_bc;
        Some((r, dpi * d, dpi * dx))
    }

    /// (dx, dy) from one correspondence with θ fixed.
    fn one_point(&self, theta: f64, x_i: &Vector3<f64>, n: &Vector2<f64>) -> Option<Vector2<f64>> {
        let (c, d) = self.point_in_j(&Vector3::new(0.0, 0.0, theta), x_i);
        // X_j = c + D₂ (dx, dy): rows u·Z − X = 0 and v·Z − Y = 0.
        let m = Matrix2::new(
            n.x * d[(2, 0)] - d[(0, 0)],
            n.x * d[(2, 1)] - d[(0, 1)],
            n.y * d[(2, 0)] - d[(1, 0)],
            n.y * d[(2, 1)] - d[(1, 1)],
        );
        let b = Vector2::new(c.x - n.x * c.z, c.y - n.y * c.z);
        m.try_inverse().map(|mi| mi * b)
    }
}

/// One 2D–3D correspondence: a landmark of keyframe i with its depth uncertainty, and where
/// keyframe j sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PnpPoint {
    /// The landmark in camera i, metres.
    pub p_c: Vector3<f64>,
    /// σ of its distance along the ray of camera i, metres.
    pub sigma_depth_m: f64,
    /// Its observation in camera j (ideal normalized coordinates).
    pub obs: Vector2<f64>,
}

impl Model {
    /// Residual, its Jacobian, and its information matrix: the inverse of σ²I plus the landmark
    /// depth uncertainty mapped into camera j (`g gᵀ σ_d²`, g = ∂r/∂depth).
    fn weighted(
        &self,
        u: &Vector3<f64>,
        pt: &PnpPoint,
        sigma: f64,
    ) -> Option<(Vector2<f64>, Matrix2x3<f64>, Matrix2<f64>)> {
        let (r, j) = self.residual(u, &pt.p_c, &pt.obs)?;
        let (p, _) = self.point_in_j(u, &pt.p_c);
        let a = self.r_bc.transpose() * Self::rz(u.z).transpose() * self.r_bc;
        let ray = a * pt.p_c.normalize();
        let iz = 1.0 / p.z;
        let g = Vector2::new(
            iz * ray.x - p.x * iz * iz * ray.z,
            iz * ray.y - p.y * iz * iz * ray.z,
        );
        let cov =
            Matrix2::identity() * (sigma * sigma) + g * g.transpose() * pt.sigma_depth_m.powi(2);
        Some((r, j, cov.try_inverse()?))
    }
}

fn inliers(model: &Model, u: &Vector3<f64>, pts: &[PnpPoint], sigma: f64, chi2: f64) -> Vec<usize> {
    (0..pts.len())
        .filter(|&k| {
            model
                .weighted(u, &pts[k], sigma)
                .is_some_and(|(r, _, w)| (r.transpose() * w * r)[0] <= chi2)
        })
        .collect()
}

/// Weighted Gauss–Newton; returns the pose, the information JᵀWJ and Σ rᵀWr.
fn gauss_newton(
    model: &Model,
    mut u: Vector3<f64>,
    pts: &[PnpPoint],
    set: &[usize],
    sigma: f64,
) -> Option<(Vector3<f64>, Matrix3<f64>, f64)> {
    for _ in 0..10 {
        let mut h = Matrix3::zeros();
        let mut g = Vector3::zeros();
        for &k in set {
            let (r, j, w) = model.weighted(&u, &pts[k], sigma)?;
            h += j.transpose() * w * j;
            g += j.transpose() * w * r;
        }
        let step = h.cholesky()?.solve(&(-g));
        u += step;
        if step.norm() < 1e-12 {
            break;
        }
    }
    let mut h = Matrix3::zeros();
    let mut cost = 0.0;
    for &k in set {
        let (r, j, w) = model.weighted(&u, &pts[k], sigma)?;
        h += j.transpose() * w * j;
        cost += (r.transpose() * w * r)[0];
    }
    Some((u, h, cost))
}

/// The expected score `E[Σ_k J_kᵀ W_k r_k]` at the estimate that the landmarks' depth noise
/// causes (second order, `½ Σ_k σ_d,k² ∂²s_k/∂d²`, by central differences along each ray);
/// `H⁻¹` of it is the estimate's errors-in-variables bias (see the module docs).
fn depth_bias_score(
    model: &Model,
    u: &Vector3<f64>,
    pts: &[PnpPoint],
    set: &[usize],
    sigma: f64,
) -> Option<Vector3<f64>> {
    let mut b = Vector3::zeros();
    for &k in set {
        let pt = &pts[k];
        if !(pt.sigma_depth_m > 0.0) {
            continue;
        }
        let b_k = second_difference_along_ray(pt, 1e-3, |q| {
            model
                .weighted(u, q, sigma)
                .map(|(r, j, w)| j.transpose() * w * r)
        })?;
        b += b_k * (0.5 * pt.sigma_depth_m * pt.sigma_depth_m);
    }
    Some(b)
}

/// Central second difference of `f` with respect to the landmark's distance along its ray, step
/// `rel_step` of the distance.
fn second_difference_along_ray(
    pt: &PnpPoint,
    rel_step: f64,
    f: impl Fn(&PnpPoint) -> Option<Vector3<f64>>,
) -> Option<Vector3<f64>> {
    let d = pt.p_c.norm();
    let h = rel_step * d;
    let at = |dl: f64| {
        let mut q = *pt;
        q.p_c = pt.p_c * ((d + dl) / d);
        f(&q)
    };
    Some((at(h)? + at(-h)? - at(0.0)? * 2.0) / (h * h))
}

/// Planar PnP with a 1-point RANSAC at heading `theta0` (see module docs). `sigma` is the
/// keypoint σ (normalized units) and `chi2` the inlier bound on the Mahalanobis residual
/// (2 DOF; 9.21 is 99 %). The covariance is (JᵀWJ)⁻¹, scaled up by the variance factor when
/// the residuals are larger than modelled, plus ββᵀ for the depth-noise bias β (module docs). Returns `None` with fewer than 3 correspondences or when
/// no hypothesis has 3 inliers.
pub fn planar_pnp(
    mount: &CameraMount,
    pts: &[PnpPoint],
    theta0: f64,
    sigma: f64,
    chi2: f64,
) -> Option<PlanarPnp> {
    let n = pts.len();
    if n < 3 {
        return None;
    }
    let model = Model::new(mount);
    // Deterministic hypotheses: every point when few, an even spread of 200 otherwise.
    let stride = n.div_ceil(200).max(1);
    let mut best: Vec<usize> = Vec::new();
    let mut best_u = Vector3::zeros();
    for k in (0..n).step_by(stride) {
        let Some(t) = model.one_point(theta0, &pts[k].p_c, &pts[k].obs) else {
            continue;
        };
        let u = Vector3::new(t.x, t.y, theta0);
        let set = inliers(&model, &u, pts, sigma, chi2);
        if set.len() > best.len() {
            best = set;
            best_u = u;
        }
    }
    if best.len() < 3 {
        return None;
    }
    let (u, _, _) = gauss_newton(&model, best_u, pts, &best, sigma)?;
    let set = inliers(&model, &u, pts, sigma, chi2);
    if set.len() < 4 {
        return None;
    }
    let (u, h, cost) = gauss_newton(&model, u, pts, &set, sigma)?;
    let variance_factor = (cost / (2 * set.len() - 3) as f64).max(1.0);
    let h_inv = h.try_inverse()?;
    let beta = h_inv * depth_bias_score(&model, &u, pts, &set, sigma)?;
    let cov = h_inv * variance_factor + beta * beta.transpose();
    let set = inliers(&model, &u, pts, sigma, chi2);
    let rms = (cost / set.len().max(1) as f64).sqrt() * sigma;
    (u.iter().all(|v| v.is_finite()) && cov.iter().all(|v| v.is_finite())).then_some(PlanarPnp {
        motion: u,
        cov,
        inliers: set.len(),
        rms,
        inlier_set: set,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vo::landmarks::camera_motion;
    use rand::{RngExt, SeedableRng};

    fn points(pts: &[Vector3<f64>], obs: &[Vector2<f64>], sd: f64) -> Vec<PnpPoint> {
        pts.iter()
            .zip(obs)
            .map(|(p, o)| PnpPoint {
                p_c: *p,
                sigma_depth_m: sd,
                obs: *o,
            })
            .collect()
    }

    fn scene(u: &Vector3<f64>, n: usize) -> (Vec<Vector3<f64>>, Vec<Vector2<f64>>) {
        let mount = CameraMount::default();
        let c_i_t_c_j = camera_motion(&mount, u);
        let mut pts = Vec::new();
        let mut obs = Vec::new();
        for k in 0..n {
            let f = k as f64 / n as f64;
            let p = Vector3::new(
                -0.9 + 1.8 * f,
                0.25 * (f * 17.0).sin(),
                1.6 + 0.3 * (f * 7.0).cos(),
            );
            let q = c_i_t_c_j.inverse_transform_point(&p.into()).coords;
            pts.push(p);
            obs.push(Vector2::new(q.x / q.z, q.y / q.z));
        }
        (pts, obs)
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let model = Model::new(&CameraMount::default());
        let u = Vector3::new(0.1, -0.05, 0.2);
        let x = Vector3::new(0.3, -0.1, 1.7);
        let n = Vector2::new(0.05, 0.02);
        let (_, j) = model.residual(&u, &x, &n).expect("in front");
        let f = |v: &Vector3<f64>| model.residual(v, &x, &n).expect("in front").0;
        let worst = (crate::filter::numerical_jacobian(f, &u, 1e-6) - j)
            .abs()
            .max();
        assert!(worst < 1e-8, "Jacobian vs finite differences: {worst}");
    }

    /// The depth-bias curvature: exact on a cubic in the distance, and on the real score the
    /// step 10⁻³ d agrees with 4× smaller and 4× larger steps (truncation and rounding both
    /// small).
    #[test]
    fn depth_curvature_is_step_independent() {
        let pt = PnpPoint {
            p_c: Vector3::new(0.3, -0.1, 1.7),
            sigma_depth_m: 0.08,
            obs: Vector2::new(0.05, 0.02),
        };
        let d0 = pt.p_c.norm();
        let cubic = |q: &PnpPoint| {
            let d = q.p_c.norm();
            Some(Vector3::new(d * d, d * d * d, 1.0))
        };
        let c = second_difference_along_ray(&pt, 1e-3, cubic).expect("finite");
        assert!(
            (c - Vector3::new(2.0, 6.0 * d0, 0.0)).norm() < 1e-5,
            "{c:?}"
        );
        let model = Model::new(&CameraMount::default());
        let u = Vector3::new(0.1, -0.05, 0.2);
        let score = |q: &PnpPoint| {
            model
                .weighted(&u, q, 0.5 / 816.0)
                .map(|(r, j, w)| j.transpose() * w * r)
        };
        let s = second_difference_along_ray(&pt, 1e-3, score).expect("finite");
        for step in [2.5e-4, 4e-3] {
            let t = second_difference_along_ray(&pt, step, score).expect("finite");
            assert!(
                (t - s).norm() < 1e-3 * s.norm(),
                "step {step}: {t:?} vs {s:?}"
            );
        }
    }

    #[test]
    fn exact_data_recovers_motion() {
        let u = Vector3::new(0.04, -0.03, 0.35);
        let (pts, obs) = scene(&u, 80);
        // Start the heading 2° off: Gauss–Newton must still land on the truth.
        let pp = points(&pts, &obs, 0.0);
        let r = planar_pnp(&CameraMount::default(), &pp, u.z + 0.035, 1e-3, 9.21).expect("pnp");
        assert!((r.motion - u).norm() < 1e-10, "{:?} vs {u:?}", r.motion);
        assert_eq!(r.inliers, 80);
    }

    #[test]
    fn noisy_data_with_outliers_meets_tolerance() {
        let u = Vector3::new(0.12, 0.05, -0.2);
        let (pts, mut obs) = scene(&u, 150);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let sigma = 0.5 / 816.0;
        for (k, o) in obs.iter_mut().enumerate() {
            if k % 4 == 0 {
                // 25 % gross outliers
                *o = Vector2::new(rng.random_range(-0.4..0.4), rng.random_range(-0.3..0.3));
            } else {
                let a: f64 = rng.random_range(-1.0..1.0);
                let b: f64 = rng.random_range(-1.0..1.0);
                *o += Vector2::new(a, b) * sigma * 3f64.sqrt();
            }
        }
        let pp = points(&pts, &obs, 0.0);
        let r = planar_pnp(&CameraMount::default(), &pp, u.z + 0.02, sigma, 16.0).expect("pnp");
        let dt = (r.motion.xy() - u.xy()).norm();
        let dth = (r.motion.z - u.z).abs().to_degrees();
        assert!(dt < 0.003, "translation error {dt} m");
        assert!(dth < 0.05, "heading error {dth}°");
        assert!(
            r.inliers >= 105 && r.inliers <= 115,
            "inliers {}",
            r.inliers
        );
        // The reported σ is honest: the errors are within 4σ.
        let z = (r.motion - u).component_div(&r.cov.diagonal().map(f64::sqrt));
        assert!(z.abs().max() < 4.0, "normalized errors {z:?}");
    }

    /// Landmarks with 5 % depth noise (the triangulation's), declared as such: the pose error
    /// measured against the reported covariance over 40 trials. A consistent covariance gives a
    /// mean NEES inside the two-sided 95 % χ² band for 40 × 3 DOF ([2.29, 3.80]). The
    /// first-order `H⁻¹` alone measured 6.6 here (6.9 over 400 trials); with the depth-noise bias
    /// term ββᵀ it measures 3.24.
    #[test]
    fn depth_noise_is_in_the_covariance() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(21);
        let sigma = 0.5 / 816.0;
        let mut nees = 0.0;
        let trials = 40;
        for t in 0..trials {
            let u = Vector3::new(
                0.03 * (t as f64).cos(),
                0.05 * (t as f64).sin(),
                0.3 - 0.015 * t as f64,
            );
            let (pts, obs) = scene(&u, 120);
            let gauss = |rng: &mut rand_chacha::ChaCha8Rng| -> f64 {
                (0..12).map(|_| rng.random_range(0.0..1.0)).sum::<f64>() - 6.0
            };
            let pp: Vec<PnpPoint> = pts
                .iter()
                .zip(&obs)
                .map(|(p, o)| {
                    let sd = 0.05 * p.norm();
                    let noisy = p + p.normalize() * (sd * gauss(&mut rng));
                    let o = o + Vector2::new(gauss(&mut rng), gauss(&mut rng)) * sigma;
                    PnpPoint {
                        p_c: noisy,
                        sigma_depth_m: sd,
                        obs: o,
                    }
                })
                .collect();
            let r = planar_pnp(&CameraMount::default(), &pp, u.z, sigma, 16.0).expect("pnp");
            let e = r.motion - u;
            nees += (e.transpose() * r.cov.try_inverse().expect("cov") * e)[0];
        }
        let mean = nees / trials as f64;
        let (lo, hi) = crate::filter::mean_nees_bounds(3, trials, 0.95).expect("band");
        println!("mean NEES {mean:.3}, 95 % band [{lo:.3}, {hi:.3}]");
        assert!(
            mean > lo && mean < hi,
            "mean NEES {mean} outside [{lo}, {hi}]"
        );
    }
}
