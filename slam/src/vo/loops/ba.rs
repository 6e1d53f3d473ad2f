//! Loop window refinement: a small bundle adjustment of a loop's metric measurement.
//!
//! Keyframe i holds landmarks triangulated against partner keyframes p (i ± 1, i + span); the
//! current keyframe j sees them. Unknowns: the loop motion `u` (body i → body j), the motion
//! `v_p` of every partner (body i → body p), and each landmark's distance `d_k` along its ray
//! from camera i (the ray itself is fixed by the observation in i). Cost, with the keypoint σ
//! and the odometry prior `N(v̄_p, Σ_p)` on each partner:
//!
//! `Σ_k ρ(‖π(X_j(u, d_k r_k)) − n_jk‖²/σ²) + ρ(‖π(X_p(v_p, d_k r_k)) − n_pk‖²/σ²)
//!  + Σ_p (v_p − v̄_p)ᵀ Σ_p⁻¹ (v_p − v̄_p)`
//!
//! with ρ the Huber loss, `X_j(u, X)` the landmark moved into camera j (the planar model of
//! [`super::pnp`]) and π the pinhole projection. The distances are eliminated by their
//! Schur complement each Gauss–Newton iteration, leaving a (3 + 3P)² system.
//!
//! Why the partners are free: triangulating from a forward-moving pair with the odometry's
//! relative pose turns a 0.3° heading error of that pose into a depth error that grows across
//! the image (a tilted wall), and PnP against a tilted wall is biased along the lateral/rotation
//! direction that one wall in view cannot resolve. The images fix the partner's rotation and
//! translation direction far better than the odometry does; the odometry still fixes the scale.
//! The marginal covariance of `u` (the u block of the inverse reduced system, times the
//! variance factor when above one) then carries the structure's and the partners' uncertainty.

use std::ops::AddAssign;

use nalgebra::{DMatrix, DVector, Matrix3, Vector2, Vector3};

use super::pnp::Model;
use crate::vo::extrinsics::CameraMount;

/// Odometry prior on a partner keyframe's motion from keyframe i.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PartnerPrior {
    /// Body motion (dx, dy, dθ) from keyframe i to the partner, in body-i coordinates.
    pub motion: Vector3<f64>,
    /// Its covariance (from the odometry chain).
    pub cov: Matrix3<f64>,
}

/// A landmark of keyframe i seen by the current keyframe j and by one partner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindowPoint {
    /// Unit ray in camera i.
    pub ray_i: Vector3<f64>,
    /// Initial distance along the ray, metres.
    pub distance_m: f64,
    /// Observation in camera j (ideal normalized coordinates).
    pub obs_j: Vector2<f64>,
    /// Index of its partner in the partner list.
    pub partner: usize,
    /// Observation in the partner camera (ideal normalized coordinates).
    pub obs_p: Vector2<f64>,
}

/// The refined window.
#[derive(Debug, Clone, PartialEq)]
pub struct WindowFit {
    /// Loop motion (dx, dy, dθ) from keyframe i to keyframe j, body-i coordinates.
    pub motion: Vector3<f64>,
    /// Its marginal covariance.
    pub cov: Matrix3<f64>,
    /// Refined partner motions, in the order of the priors.
    pub partners: Vec<Vector3<f64>>,
    /// Refined landmark distances, metres, in the order of the points.
    pub distances_m: Vec<f64>,
    /// χ² of the reprojection residuals over its degrees of freedom (1 when the keypoint σ is
    /// right).
    pub variance_factor: f64,
    /// First-order change of the motion per unit amplitude (normalized units) of each
    /// systematic error field of [`systematic_fields`], applied to the loop view's observations
    /// (the first 7) and, independently, to the partner views' (the last 7).
    pub sensitivities: Vec<Vector3<f64>>,
}

impl WindowFit {
    /// The motion's covariance with systematic image-model errors added to the noise
    /// covariance: each field independent with σ `sigma_sys` (normalized units),
    /// `Σ + σ_sys² Σ_f δu_f δu_fᵀ`.
    pub fn covariance_with_model_error(&self, sigma_sys: f64) -> Matrix3<f64> {
        self.sensitivities.iter().fold(self.cov, |c, s| {
            c + s * s.transpose() * (sigma_sys * sigma_sys)
        })
    }
}

/// Half extents of the normalized image used to scale the error fields (about ±0.39 × ±0.3 for
/// the thesis camera).
const FIELD_X: f64 = 0.4;
const FIELD_Y: f64 = 0.3;

/// Smooth systematic error fields over the image (unit amplitude at the image edge, normalized
/// units): uniform shifts, scales, and the quadratic terms that separate a rotation from a
/// lateral translation in front of a plane — the terms a small principal-point, focal-length or
/// distortion error, or a keypoint detector bias, would produce. Their sensitivities give the
/// solution's exposure to whatever the noise model misses (on the thesis square: errors of the
/// triangulated structure, which act through the same poorly observed direction).
pub fn systematic_fields(n: &Vector2<f64>) -> [Vector2<f64>; 7] {
    let (x, y) = (n.x / FIELD_X, n.y / FIELD_Y);
    [
        Vector2::new(1.0, 0.0),
        Vector2::new(0.0, 1.0),
        Vector2::new(x, 0.0),
        Vector2::new(0.0, y),
        Vector2::new(x * x, 0.0),
        Vector2::new(x * y, 0.0),
        Vector2::new(0.0, x * y),
    ]
}

/// Huber threshold on a residual's norm, in keypoint σ.
const HUBER_K: f64 = 2.5;

fn huber_weight(r: &Vector2<f64>, sigma: f64) -> f64 {
    let e = r.norm() / sigma;
    if e <= HUBER_K {
        1.0
    } else {
        HUBER_K / e
    }
}

/// Runs the refinement of the module docs from the loop motion `u0`, the partners' prior means
/// and the points' initial distances. `sigma` is the keypoint σ in normalized units. Returns
/// `None` with fewer than 3 points, a point behind a camera, a partner index out of range, a
/// singular system or a non-finite result.
pub fn refine_window(
    mount: &CameraMount,
    u0: &Vector3<f64>,
    partners: &[PartnerPrior],
    pts: &[WindowPoint],
    sigma: f64,
) -> Option<WindowFit> {
    if pts.len() < 3 || pts.iter().any(|p| p.partner >= partners.len()) || !(sigma > 0.0) {
        return None;
    }
    let infos: Vec<Matrix3<f64>> = partners
        .iter()
        .map(|p| {
            let c = (p.cov + p.cov.transpose()) * 0.5;
            c.cholesky().map(|ch| {
                let i = ch.inverse();
                (i + i.transpose()) * 0.5
            })
        })
        .collect::<Option<_>>()?;
    let prob = Window {
        model: Model::new(mount),
        partners,
        infos,
        pts,
        sigma,
    };
    let mut st = State {
        u: *u0,
        v: partners.iter().map(|p| p.motion).collect(),
        d: pts.iter().map(|p| p.distance_m).collect(),
    };
    let mut lin = prob.linearize(&st)?;
    // Levenberg–Marquardt on the reduced system: a step is kept only when it lowers the cost.
    let mut lambda = 1e-9;
    for _ in 0..30 {
        let mut damped = lin.s.clone();
        for c in 0..damped.nrows() {
            damped[(c, c)] += lambda * lin.s[(c, c)].max(1e-12);
        }
        let Some(ch) = damped.cholesky() else {
            lambda *= 10.0;
            continue;
        };
        let step = ch.solve(&(-&lin.rhs));
        let next = prob.apply(&st, &lin, &step);
        match prob.linearize(&next) {
            Some(l) if l.cost < lin.cost => {
                let small = step.norm() < 1e-12 || lin.cost - l.cost < 1e-12 * lin.cost;
                st = next;
                lin = l;
                lambda = (lambda * 0.1).max(1e-12);
                if small {
                    break;
                }
            }
            _ => {
                lambda *= 10.0;
                if lambda > 1e6 {
                    break;
                }
            }
        }
    }
    let ch = lin.s.clone().cholesky()?;
    // First-order sensitivity to each error field: δstate = −S⁻¹ ∂rhs/∂ε.
    let eps = 1e-7;
    let mut sensitivities = Vec::with_capacity(14);
    for view in [View::Loop, View::Partner] {
        for f in 0..7 {
            let moved: Vec<WindowPoint> = pts
                .iter()
                .map(|p| {
                    let mut q = *p;
                    match view {
                        View::Loop => q.obs_j += systematic_fields(&p.obs_j)[f] * eps,
                        View::Partner => q.obs_p += systematic_fields(&p.obs_p)[f] * eps,
                    }
                    q
                })
                .collect();
            let l2 = prob.linearize_with(&st, &moved)?;
            let d = ch.solve(&(-(&l2.rhs - &lin.rhs) / eps));
            sensitivities.push(Vector3::new(d[0], d[1], d[2]));
        }
    }
    let inv = ch.inverse();
    let dof = (3 * pts.len()).saturating_sub(3).max(1) as f64;
    let variance_factor = lin.chi2 / dof;
    let cov: Matrix3<f64> = inv.fixed_view::<3, 3>(0, 0).into_owned() * variance_factor.max(1.0);
    let finite = st.u.iter().chain(cov.iter()).all(|x| x.is_finite());
    finite.then_some(WindowFit {
        motion: st.u,
        cov,
        partners: st.v,
        distances_m: st.d,
        variance_factor,
        sensitivities,
    })
}

#[derive(Clone, Copy)]
enum View {
    Loop,
    Partner,
}

struct Window<'a> {
    model: Model,
    partners: &'a [PartnerPrior],
    infos: Vec<Matrix3<f64>>,
    pts: &'a [WindowPoint],
    sigma: f64,
}

#[derive(Clone)]
struct State {
    u: Vector3<f64>,
    v: Vec<Vector3<f64>>,
    d: Vec<f64>,
}

/// Per point: H_dd, H_ud, H_vd and b_d, kept to back-substitute the distances.
type PointBlock = (f64, Vector3<f64>, Vector3<f64>, f64);

struct Linearized {
    s: DMatrix<f64>,
    rhs: DVector<f64>,
    per: Vec<PointBlock>,
    /// Robust cost (Huber) plus the priors.
    cost: f64,
    /// Plain χ² of the reprojection residuals.
    chi2: f64,
}

impl Window<'_> {
    fn linearize(&self, st: &State) -> Option<Linearized> {
        self.linearize_with(st, self.pts)
    }

    fn linearize_with(&self, st: &State, pts: &[WindowPoint]) -> Option<Linearized> {
        let m = 3 + 3 * self.partners.len();
        let w0 = 1.0 / (self.sigma * self.sigma);
        let mut s = DMatrix::<f64>::zeros(m, m);
        let mut rhs = DVector::<f64>::zeros(m);
        let mut cost = 0.0;
        for (p, info) in self.infos.iter().enumerate() {
            let o = 3 + 3 * p;
            let e = st.v[p] - self.partners[p].motion;
            cost += (e.transpose() * info * e)[0];
            s.view_mut((o, o), (3, 3)).add_assign(info);
            rhs.rows_mut(o, 3).add_assign(&(info * e));
        }
        let mut per = Vec::with_capacity(pts.len());
        let mut chi2 = 0.0;
        for (k, pt) in pts.iter().enumerate() {
            let x = pt.ray_i * st.d[k];
            let p = pt.partner;
            let (rj, ju, xj) = self.model.residual_full(&st.u, &x, &pt.obs_j)?;
            let (rp, jv, xp) = self.model.residual_full(&st.v[p], &x, &pt.obs_p)?;
            chi2 += (rj.norm_squared() + rp.norm_squared()) * w0;
            cost += huber_cost(&rj, self.sigma) + huber_cost(&rp, self.sigma);
            let wj = w0 * huber_weight(&rj, self.sigma);
            let wp = w0 * huber_weight(&rp, self.sigma);
            let (aj, ap) = (xj * pt.ray_i, xp * pt.ray_i);
            let hdd = wj * aj.norm_squared() + wp * ap.norm_squared();
            if !(hdd > 0.0) {
                return None;
            }
            let gu = ju.transpose() * aj * wj;
            let gv = jv.transpose() * ap * wp;
            let bd = wj * aj.dot(&rj) + wp * ap.dot(&rp);
            let o = 3 + 3 * p;
            let huu = ju.transpose() * ju * wj - gu * gu.transpose() / hdd;
            let hvv = jv.transpose() * jv * wp - gv * gv.transpose() / hdd;
            let huv = -(gu * gv.transpose()) / hdd;
            s.view_mut((0, 0), (3, 3)).add_assign(&huu);
            s.view_mut((o, o), (3, 3)).add_assign(&hvv);
            s.view_mut((0, o), (3, 3)).add_assign(&huv);
            s.view_mut((o, 0), (3, 3)).add_assign(&huv.transpose());
            let ru = ju.transpose() * rj * wj - gu * (bd / hdd);
            let rv = jv.transpose() * rp * wp - gv * (bd / hdd);
            rhs.rows_mut(0, 3).add_assign(&ru);
            rhs.rows_mut(o, 3).add_assign(&rv);
            per.push((hdd, gu, gv, bd));
        }
        let s = (&s + s.transpose()) * 0.5;
        Some(Linearized {
            s,
            rhs,
            per,
            cost,
            chi2,
        })
    }

    /// The state after a reduced-system step, distances back-substituted.
    fn apply(&self, st: &State, lin: &Linearized, step: &DVector<f64>) -> State {
        let mut next = st.clone();
        let du = step.fixed_rows::<3>(0).into_owned();
        next.u += du;
        for (p, vp) in next.v.iter_mut().enumerate() {
            *vp += step.fixed_rows::<3>(3 + 3 * p);
        }
        for (k, (hdd, gu, gv, bd)) in lin.per.iter().enumerate() {
            let dv = step.fixed_rows::<3>(3 + 3 * self.pts[k].partner);
            next.d[k] = (st.d[k] - (bd + gu.dot(&du) + gv.dot(&dv)) / hdd).max(1e-3);
        }
        next
    }
}

/// Huber cost of a residual in units of σ² (the squared norm inside the threshold).
fn huber_cost(r: &Vector2<f64>, sigma: f64) -> f64 {
    let e = r.norm() / sigma;
    if e <= HUBER_K {
        e * e
    } else {
        2.0 * HUBER_K * e - HUBER_K * HUBER_K
    }
}

#[cfg(test)]
#[path = "ba_tests.rs"]
mod tests;
