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
pub mod epipolar;
pub mod essential;
pub mod five_point;
pub mod fundamental;
pub mod gric;
pub mod homography;
pub mod homography_refine;
mod linalg;
pub mod normalize;
pub mod ransac;
pub mod refine;
pub mod sampson;
pub mod triangulate;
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
