//! The two-view pipeline the visual odometry calls: undistort, estimate the epipolar geometry
//! (and a homography), select the model by GRIC, recover (R, t̂) and flag pure rotations.
//!
//! Solvers: [`Solver::EightPointF`] — the thesis method (§5.5): normalized 8-point F in RANSAC on
//! undistorted pixels with a Sampson threshold (1 px), E = K2ᵀ F K1 (Eq 5.1), SV correction,
//! decomposition and cheirality; [`Solver::FivePointE`] — 5-point E in RANSAC on normalized
//! coordinates (threshold = px / mean focal); [`Solver::Gric`] — F and H both estimated, GRIC
//! picks the model, the pose comes from the winner (H decomposition for planar scenes).
//!
//! Thresholds: for the codimension-1 epipolar models the Sampson distance is compared with
//! `threshold_px`; for the codimension-2 homography the threshold is scaled by
//! √(χ²₂,₀.₉₅ / χ²₁,₀.₉₅) = √(5.99 / 3.84) so that both keep the same fraction of inliers.
//!
//! Pure rotation: when the median rotation-compensated parallax of the inliers (after the best
//! pure-rotation fit) is below `min_parallax_deg`, translation is unobservable: `pure_rotation`
//! is set, `r` is the rotation fit and `t_unit` is zero.

use nalgebra::{Matrix3, Vector2, Vector3};
use serde::{Deserialize, Serialize};

use super::essential::{
    correct_essential, count_in_front, essential_from_fundamental, recover_pose,
};
use super::five_point::EssentialProblem;
use super::fundamental::FundamentalProblem;
use super::gric::{gric_fundamental, gric_homography, median_parallax_deg, rotation_fit};
use super::homography::{pose_from_homography, transfer_error_sq, HomographyProblem};
use super::homography_refine::refine_homography;
use super::linalg::skew;
use super::ransac::{ransac, RansacConfig};
use super::refine::refine_relative_pose_robust;
use super::sampson::sampson_sq;
use super::triangulate::depths;
use crate::camera::Calibration;
use crate::error::SlamError;

/// Cauchy scale of the pose refinement, in units of the image noise σ.
const CAUCHY_SIGMAS: f64 = 1.5;

/// Which estimator to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Solver {
    /// Normalized 8-point fundamental matrix (thesis §5.5).
    EightPointF,
    /// Nistér/Stewénius 5-point essential matrix.
    FivePointE,
    /// F and H with GRIC model selection.
    Gric,
}

/// The model the pose was recovered from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ModelKind {
    /// Fundamental matrix (then E = K2ᵀFK1).
    Fundamental,
    /// Essential matrix from the 5-point solver.
    Essential,
    /// Plane homography.
    Homography,
}

/// Settings of [`estimate_two_view`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TwoViewConfig {
    /// Inlier threshold on the Sampson distance, pixels (thesis: 1 px).
    pub threshold_px: f64,
    /// RANSAC confidence p (Eq 3.46).
    pub confidence: f64,
    /// RANSAC iteration cap.
    pub max_iters: usize,
    /// RANSAC seed.
    pub seed: u64,
    /// Estimator.
    pub solver: Solver,
    /// Minimum number of inliers.
    pub min_inliers: usize,
    /// Image noise σ for GRIC, pixels.
    pub sigma_px: f64,
    /// Median parallax (degrees) below which the motion is flagged as a pure rotation.
    pub min_parallax_deg: f64,
    /// Optional plane normal (camera-1 frame, pointing from the camera towards the plane) that
    /// resolves the two-fold homography decomposition ambiguity.
    pub plane_normal_prior: Option<[f64; 3]>,
    /// Refine epipolar poses by Levenberg–Marquardt on the inliers' Sampson distances and
    /// re-classify the inliers ([`super::refine`]).
    pub refine: bool,
}

impl Default for TwoViewConfig {
    fn default() -> Self {
        TwoViewConfig {
            threshold_px: 1.0,
            confidence: 0.999,
            max_iters: 2000,
            seed: 0,
            solver: Solver::Gric,
            min_inliers: 15,
            sigma_px: 0.5,
            min_parallax_deg: 0.1,
            plane_normal_prior: None,
            refine: true,
        }
    }
}

/// The result of [`estimate_two_view`].
#[derive(Debug, Clone, PartialEq)]
pub struct TwoViewResult {
    /// Model the pose came from.
    pub model: ModelKind,
    /// Rotation view 1 → view 2 (X2 = R X1 + t).
    pub r: Matrix3<f64>,
    /// Unit translation direction; zero when `pure_rotation`.
    pub t_unit: Vector3<f64>,
    /// Inlier mask of the selected model.
    pub inliers: Vec<bool>,
    /// Number of inliers.
    pub n_inliers: usize,
    /// Matches triangulated in front of both cameras (0 for a pure rotation).
    pub n_in_front: usize,
    /// Translation unobservable (parallax below `min_parallax_deg`).
    pub pure_rotation: bool,
    /// True when a homography decomposition stayed two-fold ambiguous.
    pub ambiguous: bool,
    /// GRIC of the F model (only for [`Solver::Gric`]).
    pub gric_f: Option<f64>,
    /// GRIC of the H model (only for [`Solver::Gric`]).
    pub gric_h: Option<f64>,
    /// Median rotation-compensated parallax of the inliers, degrees.
    pub median_parallax_deg: f64,
}

fn check_points(x1: &[Vector2<f64>], x2: &[Vector2<f64>], needed: usize) -> Result<(), SlamError> {
    if x1.len() != x2.len() {
        return Err(SlamError::InvalidParameter {
            name: "x1_px/x2_px",
            reason: format!("lengths differ: {} vs {}", x1.len(), x2.len()),
        });
    }
    if x1
        .iter()
        .chain(x2)
        .any(|p| !p.x.is_finite() || !p.y.is_finite())
    {
        return Err(SlamError::NonFinite("pixel coordinates"));
    }
    if x1.len() < needed {
        return Err(SlamError::TooFewPoints {
            got: x1.len(),
            needed,
        });
    }
    for pts in [x1, x2] {
        let n = pts.len() as f64;
        let c = pts.iter().fold(Vector2::zeros(), |a, p| a + p) / n;
        let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
        for p in pts {
            let d = p - c;
            (sxx, sxy, syy) = (sxx + d.x * d.x, sxy + d.x * d.y, syy + d.y * d.y);
        }
        let tr = sxx + syy;
        let det = sxx * syy - sxy * sxy;
        if !(tr > 1e-18 * n) {
            return Err(SlamError::Degenerate("coincident points"));
        }
        // Smallest/largest eigenvalue ratio of the scatter matrix ≈ det / tr².
        if det < 1e-10 * tr * tr {
            return Err(SlamError::Degenerate("collinear points"));
        }
    }
    Ok(())
}

/// Estimates the relative pose of view 2 with respect to view 1 from pixel matches.
///
/// Errors: [`SlamError::InvalidParameter`] (bad calibration/config, mismatched lengths),
/// [`SlamError::NonFinite`] (NaN/∞ input), [`SlamError::TooFewPoints`] (fewer than 8 matches, 5
/// for [`Solver::FivePointE`]), [`SlamError::Degenerate`] (coincident or collinear points, no
/// point in front), [`SlamError::NoConsensus`] (fewer than `min_inliers` inliers).
pub fn estimate_two_view(
    x1_px: &[Vector2<f64>],
    x2_px: &[Vector2<f64>],
    cal1: &Calibration,
    cal2: &Calibration,
    cfg: &TwoViewConfig,
) -> Result<TwoViewResult, SlamError> {
    cal1.validate()?;
    cal2.validate()?;
    let needed = if cfg.solver == Solver::FivePointE {
        5
    } else {
        8
    };
    check_points(x1_px, x2_px, needed)?;
    if !(cfg.sigma_px > 0.0 && cfg.min_parallax_deg >= 0.0) {
        return Err(SlamError::InvalidParameter {
            name: "sigma_px/min_parallax_deg",
            reason: "sigma must be positive, parallax non-negative".into(),
        });
    }
    let u1: Vec<_> = x1_px.iter().map(|p| cal1.undistort_pixel(*p)).collect();
    let u2: Vec<_> = x2_px.iter().map(|p| cal2.undistort_pixel(*p)).collect();
    let n1: Vec<_> = x1_px.iter().map(|p| cal1.pixel_to_normalized(*p)).collect();
    let n2: Vec<_> = x2_px.iter().map(|p| cal2.pixel_to_normalized(*p)).collect();
    if n1
        .iter()
        .chain(&n2)
        .any(|p| !p.x.is_finite() || !p.y.is_finite())
    {
        return Err(SlamError::NonFinite("undistorted coordinates"));
    }
    let rcfg = RansacConfig {
        threshold: cfg.threshold_px,
        confidence: cfg.confidence,
        max_iters: cfg.max_iters,
        min_inliers: cfg.min_inliers,
        seed: cfg.seed,
    };
    let (k1, k2) = (cal1.k(), cal2.k());
    let mut gric_f = None;
    let mut gric_h = None;
    let (model, r, t, inliers, n_in_front, ambiguous) = match cfg.solver {
        Solver::FivePointE => {
            let f_mean = 0.25 * (cal1.fx + cal1.fy + cal2.fx + cal2.fy);
            let c = RansacConfig {
                threshold: cfg.threshold_px / f_mean,
                ..rcfg
            };
            let res = ransac(&EssentialProblem::new(&n1, &n2)?, &c)?;
            let pose = recover_pose(&res.model, &n1, &n2, Some(&res.inliers))?;
            let e = ModelKind::Essential;
            (e, pose.r, pose.t_unit, res.inliers, pose.n_in_front, false)
        }
        Solver::EightPointF | Solver::Gric => {
            let fres = ransac(&FundamentalProblem::new(&u1, &u2)?, &rcfg);
            let hres = if cfg.solver == Solver::Gric {
                let c = RansacConfig {
                    threshold: cfg.threshold_px * (5.99_f64 / 3.84).sqrt(),
                    ..rcfg
                };
                Some(ransac(&HomographyProblem::new(&u1, &u2)?, &c))
            } else {
                None
            };
            let use_h = match (&fres, &hres) {
                (Ok(f), Some(Ok(h))) => {
                    let ef: Vec<f64> = (0..u1.len())
                        .map(|i| sampson_sq(&f.model, &u1[i], &u2[i]))
                        .collect();
                    let eh: Vec<f64> = (0..u1.len())
                        .map(|i| transfer_error_sq(&h.model.0, &h.model.1, &u1[i], &u2[i]))
                        .collect();
                    let (gf, gh) = (
                        gric_fundamental(&ef, cfg.sigma_px),
                        gric_homography(&eh, cfg.sigma_px),
                    );
                    (gric_f, gric_h) = (Some(gf), Some(gh));
                    gh < gf
                }
                (Err(_), Some(Ok(_))) => true,
                _ => false,
            };
            if use_h {
                let Some(Ok(h)) = hres else {
                    return Err(SlamError::Numerical("homography result missing".into()));
                };
                let h_n = cal2.k_inv() * h.model.0 * k1;
                let h_n = if cfg.refine {
                    refine_homography(&h_n, &n1, &n2, Some(&h.inliers), 30)
                } else {
                    h_n
                };
                let prior = cfg.plane_normal_prior.map(Vector3::from);
                let hp = pose_from_homography(&h_n, &n1, &n2, Some(&h.inliers), prior.as_ref())?;
                let hk = ModelKind::Homography;
                let d = hp.decomposition;
                (hk, d.r, hp.t_unit, h.inliers, hp.n_in_front, hp.ambiguous)
            } else {
                let f = fres?;
                let e = essential_from_fundamental(&f.model, &k1, &k2);
                let e = correct_essential(&e).ok_or(SlamError::Degenerate("E has rank < 2"))?;
                let pose = recover_pose(&e, &n1, &n2, Some(&f.inliers))?;
                let fk = ModelKind::Fundamental;
                (fk, pose.r, pose.t_unit, f.inliers, pose.n_in_front, false)
            }
        }
    };
    let (r, t, inliers, n_in_front) = if cfg.refine && model != ModelKind::Homography {
        // Refine, re-classify with the refined F in undistorted pixels, refine again.
        let (k1i, k2i) = (cal1.k_inv(), cal2.k_inv());
        let th2 = cfg.threshold_px * cfg.threshold_px;
        let f_mean = 0.25 * (cal1.fx + cal1.fy + cal2.fx + cal2.fy);
        let cauchy = Some(CAUCHY_SIGMAS * cfg.sigma_px / f_mean);
        let (mut r, mut t, mut mask) = (r, t, inliers);
        for _ in 0..3 {
            (r, t) = refine_relative_pose_robust(&r, &t, &n1, &n2, Some(&mask), 50, cauchy);
            let f = k2i.transpose() * skew(&t) * r * k1i;
            // Inliers: Sampson distance within the threshold and in front of both cameras
            // (an epipolar-consistent match sliding the wrong way along its line is an outlier).
            mask = (0..u1.len())
                .map(|i| {
                    sampson_sq(&f, &u1[i], &u2[i]) <= th2
                        && matches!(depths(&r, &t, &n1[i], &n2[i]), Some((z1, z2)) if z1 > 0.0 && z2 > 0.0)
                })
                .collect();
        }
        let nf = count_in_front(&r, &t, &n1, &n2, Some(&mask));
        (r, t, mask, nf)
    } else {
        (r, t, inliers, n_in_front)
    };
    let n_inliers = inliers.iter().filter(|&&b| b).count();
    if n_inliers < cfg.min_inliers {
        return Err(SlamError::NoConsensus {
            inliers: n_inliers,
            needed: cfg.min_inliers,
        });
    }
    let r_rot = rotation_fit(&n1, &n2, Some(&inliers)).unwrap_or(r);
    let parallax = median_parallax_deg(&r_rot, &n1, &n2, Some(&inliers));
    let pure_rotation = parallax < cfg.min_parallax_deg;
    let (r, t_unit, n_in_front) = if pure_rotation {
        (r_rot, Vector3::zeros(), 0)
    } else {
        (r, t, n_in_front)
    };
    if !r.iter().chain(t_unit.iter()).all(|v| v.is_finite()) {
        return Err(SlamError::Numerical("non-finite pose".into()));
    }
    Ok(TwoViewResult {
        model,
        r,
        t_unit,
        inliers,
        n_inliers,
        n_in_front,
        pure_rotation,
        ambiguous,
        gric_f,
        gric_h,
        median_parallax_deg: parallax,
    })
}
