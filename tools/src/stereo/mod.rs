//! The stereo harness (thesis §1.1 Figure 2, §4.3.1, §4.3.3): a scenario's stereo rig rendered by
//! the twin, rectified from the rig's known R, t and both calibrations (what a calibrated robot
//! knows — Eq 4.108–4.116), block matched (Eq 4.117–4.119), converted to depth (Eq 4.71,
//! `Z = f b / d`) and compared with ground truth.
//!
//! Frames: everything is evaluated in the *left rectified* frame (x right, y down, z forward,
//! `X_rect = r1_rect · X_left`). The renderer's ground-truth depth is z along the raw left optical
//! axis; a rectified pixel with ray `r = k_new⁻¹ (u, v, 1)` sees the raw pixel of the remap table
//! at raw depth `z`, hence rectified depth `z / (r1_rectᵀ r)_z`.
//!
//! Metrics ([`StereoSummary`]): valid fractions, the median absolute relative depth error, the
//! error against true depth in bins, and two edge measures: the fraction of valid disparities
//! wrong by more than 1 px within a few pixels of a depth discontinuity, and the foreground
//! fattening width — valid disparities on pixels that see nothing (background above the walls) per
//! pixel of object boundary.

mod metrics;
mod rig;
mod truth;

pub use metrics::{evaluate, integer_agreement, DepthBin, StereoEvaluation, StereoSummary};
pub use rig::{rectify_scenario, render_frames, StereoFrame};
pub use truth::{disparities_needed, project_world, rectified_truth, RectifiedTruth};
