//! Stereo vision (thesis §1.1 Figure 2, §4.3.1, §4.3.3): depth by triangulation, rectification
//! of a two-camera rig, block matching along rectified rows and disparity → depth / point cloud.
//!
//! Frames and sign conventions used throughout the module:
//! - Camera optical frames: x right, y down, z forward. Camera 1 is the *left* (reference)
//!   camera, camera 2 the *right* one.
//! - A rig is given as camera 2 relative to camera 1: `X2 = R X1 + t` (so camera 2's centre in
//!   camera-1 coordinates is `C2 = -Rᵀ t`). A textbook rig with camera 2 displaced by +b along
//!   camera-1 x has `R = I`, `t = (-b, 0, 0)`, i.e. `X2 = X1 - b`.
//! - After rectification both cameras share the orientation of the rectified frame, whose x axis
//!   points from camera 1 to camera 2, and a common camera matrix `k_new`. A point then appears at
//!   the same row in both images and at columns `u2 = u1 - d` with the disparity
//!   `d = f b / Z ≥ 0` (Eq 4.71 with f1 = f2, c1 = c2).
//!
//! Modules: [`triangulate`] (Eq 4.64–4.71), [`rectify`] (Eq 4.108–4.116), [`remap`]
//! (rectification look-up tables and bilinear resampling), [`essential`] (rectification of an
//! uncalibrated rig from `E = [t]× R`), [`disparity`] (the configuration and the disparity map), [`block_match`], [`cost`], [`exhaustive`] and [`diamond`]
//! (Eq 4.117–4.119, incremental box sums, diamond search of Zhu and Ma; the per-pixel checks and
//! the sub-pixel step in `checks`), [`depth`] (Z = f b / d, point clouds).

/// Block matching on rectified rows (§4.3.3, Eq 4.117–4.119).
pub mod block_match;
mod candidate;
pub(crate) mod checks;
/// Block-matching costs SAD, MAD, MSE (Eq 4.117–4.119).
pub mod cost;
/// Disparity to depth and point cloud (§4.3.1, Eq 4.71).
pub mod depth;
/// Diamond search of Zhu and Ma for block matching (§4.3.3, Figure 18).
pub mod diamond;
/// What block matching is asked and what it answers (§4.3.3).
pub mod disparity;
/// Rectification of a rig from an essential matrix (§4.3.2, Eq 4.92–4.103).
pub mod essential;
/// Exhaustive block matching with incremental box sums (§4.3.3, Eq 4.117–4.119).
pub mod exhaustive;
mod lane;
/// Rectification of a calibrated rig (§4.3.3, Eq 4.108–4.116).
pub mod rectify;
/// Rectification look-up tables and bilinear resampling (§4.3.3).
pub mod remap;
/// Depth by stereo triangulation (§4.3.1, Eq 4.64–4.71).
pub mod triangulate;

pub use block_match::match_blocks;
pub use cost::Cost;
pub use depth::{disparity_to_depth, point_cloud, DepthImage};
pub use disparity::{BlockMatchConfig, Disparity, Search};
pub use essential::{decompose_essential, rectify_from_essential};
pub use rectify::{rectify_rig, RectifiedRig, StereoSide};
pub use remap::{remap_bilinear, RemapTable};
pub use triangulate::{triangulate_depth, triangulate_point, Pinhole};
