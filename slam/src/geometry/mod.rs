//! Two-view geometry (thesis §3.4 RANSAC, §4.3.2 epipolar geometry, §5.5 E = KᵀFK).
//!
//! Conventions used throughout:
//! - two views; x1 is a point in view 1, x2 the matching point in view 2 (pixels or normalized
//!   coordinates x̃ = (X/Z, Y/Z) in the camera optical frame: x right, y down, z forward);
//! - the relative pose (R, t) maps view-1 camera coordinates to view 2: X2 = R X1 + t, so camera
//!   2's centre in view-1 coordinates is C2 = −Rᵀt;
//! - E = [t]× R, x̃2ᵀ E x̃1 = 0; F = K2⁻ᵀ E K1⁻¹, x2ᵀ F x1 = 0 on undistorted pixels;
//! - the thesis writes x̃' = R(x̃ − t) (Eq 4.83), i.e. its t is C2; ours is t = −R t_thesis, and
//!   its E = [t_thesis]×-based matrix equals ours up to sign (see [`essential`]);
//! - H maps view 1 to view 2, x2 ~ H x1; in normalized coordinates H_n ∝ R + (t/d) nᵀ for the
//!   plane nᵀX1 = d.
//!
//! Modules: [`ransac`] (generic driver, Eq 3.43–3.46), [`normalize`] (Hartley),
//! [`sampson`] (the epipolar constraint row and the Sampson distance), [`fundamental`] (8-point F), [`epipolar`] (the RANSAC problem shared by F and E), [`essential`] (E from F, correction, decomposition,
//! cheirality), [`five_point`] (Nistér/Stewénius), [`homography`] (DLT, decomposition), [`homography_refine`] (transfer-error LM),
//! [`gric`] (model selection, pure rotation), [`refine`] (Sampson LM), [`triangulate`], and [`two_view`] (the pipeline).

// `!(x > y)` is used deliberately throughout: it is true for NaN, which must be rejected.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod eigenvalues;
/// The RANSAC problem shared by the epipolar estimators, F and E (§3.4, Eq 4.91).
pub mod epipolar;
/// The essential matrix E = KᵀFK and its decomposition into R, t (§4.3.2, Eq 4.92–4.103).
pub mod essential;
/// The calibrated 5-point solver (Nistér 2004) and its RANSAC (§3.4, Eq 4.89–4.91).
pub mod five_point;
/// The fundamental matrix by the normalized 8-point algorithm, and RANSAC (§3.4, Eq 4.81–4.91).
pub mod fundamental;
/// F-or-H model selection by GRIC and pure-rotation detection (Torr et al., the thesis's ref. 52).
pub mod gric;
/// The plane-induced homography and its decomposition (§4.2, Eq 4.29–4.34).
pub mod homography;
/// Levenberg–Marquardt refinement of a homography on the transfer error (beyond the thesis).
pub mod homography_refine;
mod linalg;
/// Hartley normalization of point sets (Eq 4.29–4.34, 4.91).
pub mod normalize;
/// The generic RANSAC driver with MSAC scoring and adaptive stopping (§3.4).
pub mod ransac;
/// Levenberg–Marquardt refinement of a relative pose on the Sampson distances (beyond the thesis).
pub mod refine;
/// The epipolar constraint and the Sampson distance (Eq 4.90).
pub mod sampson;
/// Two-view triangulation (§4.3, Eq 4.104–4.107).
pub mod triangulate;
/// The two-view pipeline the visual odometry calls (§5.5, Eq 5.1).
pub mod two_view;

pub use essential::{
    correct_essential, decompose_essential, essential_from_fundamental, recover_pose, RelativePose,
};
pub use five_point::{five_point, ransac_essential};
pub use fundamental::{eight_point, enforce_rank2, ransac_fundamental};
pub use gric::{gric, gric_fundamental, gric_homography};
pub use homography::{
    decompose_homography, dlt_homography, pose_from_homography, ransac_homography,
    HomographyDecomposition, HomographyPose,
};
pub use homography_refine::refine_homography;
pub use linalg::skew;
pub use ransac::{ransac, RansacConfig, RansacProblem, RansacResult};
pub use refine::{refine_relative_pose, refine_relative_pose_robust};
pub use sampson::sampson_sq;
pub use triangulate::{triangulate_dlt, triangulate_normalized};
pub use two_view::{estimate_two_view, ModelKind, Solver, TwoViewConfig, TwoViewResult};
