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

use anyhow::{anyhow, Context, Result};
use nalgebra::{Isometry3, Point3, Vector2, Vector3};
use serde::Serialize;
use sim::camera_model::CameraModel;
use sim::render::{RenderedFrame, Renderer};
use sim::scenario::Scenario;
use sim::stereo_rig::StereoRig;
use slam::stereo::{
    disparity_to_depth, match_blocks, rectify_rig, BlockMatchConfig, DepthImage, Disparity,
    RectifiedRig,
};
use slam::GrayImage;

pub use crate::bridge::{rig_calibration, vo_stereo_scale, RigCalibration};
use crate::twin::Twin;

/// Minimum world height of a ground-truth point to count as a wall (not the floor), metres.
const WALL_MIN_Z_M: f64 = 0.02;
/// Relative depth jump between 4-neighbours that marks a discontinuity.
const EDGE_JUMP: f32 = 0.05;
/// Distance from a discontinuity within which a pixel counts as "near an edge", pixels.
const EDGE_BAND_PX: usize = 8;

/// Rectifies a scenario's rig (Eq 4.108–4.116).
pub fn rectify_scenario(s: &Scenario) -> Result<RectifiedRig> {
    let c = rig_calibration(s)?;
    rectify_rig(&c.left, &c.right, &c.r, &c.t).context("rectifying the rig")
}

/// One rendered stereo frame with its ground truth.
#[derive(Debug, Clone)]
pub struct StereoFrame {
    /// Frame index.
    pub index: u64,
    /// Pose of the left optical frame in the world (truth).
    pub w_t_cl: Isometry3<f64>,
    /// Left image and depth.
    pub left: RenderedFrame,
    /// Right image and depth.
    pub right: RenderedFrame,
}

/// The two renderers of a rig.
pub struct StereoRenderer {
    /// The rig.
    pub rig: StereoRig,
    /// Left camera renderer (the scenario's camera, its usual noise seed).
    pub left: Renderer,
    /// Right camera renderer (independent noise seed).
    pub right: Renderer,
}

impl StereoRenderer {
    /// Builds both renderers of a scenario with a rig.
    pub fn new(s: &Scenario) -> Result<Self> {
        let rig = StereoRig::of(&s.camera)
            .ok_or_else(|| anyhow!("{}: the scenario has no camera.stereo rig", s.origin))?;
        let left =
            Renderer::new(&s.world, &s.camera, &s.base_dir, s.seed).context("left renderer")?;
        let right = rig
            .renderer(&s.world, &s.base_dir, s.seed)
            .context("right renderer")?;
        Ok(StereoRenderer { rig, left, right })
    }

    /// Renders the pair seen from left camera pose `w_t_cl`.
    pub fn render(&self, w_t_cl: &Isometry3<f64>, index: u64) -> StereoFrame {
        let (left, right) =
            sim::stereo_rig::render_pair(&self.rig, &self.left, &self.right, w_t_cl, index);
        StereoFrame {
            index,
            w_t_cl: *w_t_cl,
            left,
            right,
        }
    }
}

/// Simulates the scenario (physics only) and renders the stereo pairs of the requested frames
/// (sorted, unique); errors for a frame past the end of the motion.
pub fn render_frames(s: &Scenario, frames: &[u64]) -> Result<Vec<StereoFrame>> {
    let renderer = StereoRenderer::new(s)?;
    let mut wanted: Vec<u64> = frames.to_vec();
    wanted.sort_unstable();
    wanted.dedup();
    let mut twin = Twin::new(s.clone(), false)?;
    let mut out = Vec::new();
    for &n in &wanted {
        let f = loop {
            let f = twin
                .next_frame()?
                .ok_or_else(|| anyhow!("frame {n} is past the end of the scenario"))?;
            if f.tick.index == n {
                break f;
            }
        };
        out.push(renderer.render(&f.w_t_c, n));
    }
    Ok(out)
}

/// Pixel of world point `p_w` in a simulated camera at pose `w_t_c` (distortion applied).
pub fn project_world(
    cam: &sim::camera::CameraSpec,
    w_t_c: &Isometry3<f64>,
    p_w: &Point3<f64>,
) -> Option<Vector2<f64>> {
    let model = CameraModel::from_spec(cam).ok()?;
    model.project(&(w_t_c.inverse() * p_w).coords)
}

/// Ground truth resampled into the left rectified frame.
#[derive(Debug, Clone)]
pub struct RectifiedTruth {
    /// Rectified depth per pixel, metres (0 = no ground truth).
    pub depth_m: Vec<f32>,
    /// Whether the pixel sees a wall (world height above the floor) rather than the floor.
    pub wall: Vec<bool>,
}

fn sample_depth(frame: &RenderedFrame, x: f32, y: f32) -> f32 {
    let (w, h) = (frame.width as usize, frame.height as usize);
    let (xn, yn) = (x.round(), y.round());
    if xn < 0.0 || yn < 0.0 || xn as usize >= w || yn as usize >= h {
        return 0.0;
    }
    let nearest = frame.depth_m[yn as usize * w + xn as usize];
    let (x0, y0) = (x.floor(), y.floor());
    if x0 < 0.0 || y0 < 0.0 || x0 as usize + 1 >= w || y0 as usize + 1 >= h {
        return nearest;
    }
    let (i, j) = (x0 as usize, y0 as usize);
    let q = [
        frame.depth_m[j * w + i],
        frame.depth_m[j * w + i + 1],
        frame.depth_m[(j + 1) * w + i],
        frame.depth_m[(j + 1) * w + i + 1],
    ];
    let (lo, hi) = q
        .iter()
        .fold((f32::MAX, 0f32), |(a, b), &v| (a.min(v), b.max(v)));
    if lo <= 0.0 || hi > lo * (1.0 + EDGE_JUMP) {
        return nearest; // a discontinuity: do not blend two surfaces
    }
    let (fx, fy) = (x - x0, y - y0);
    (q[0] * (1.0 - fx) + q[1] * fx) * (1.0 - fy) + (q[2] * (1.0 - fx) + q[3] * fx) * fy
}

/// Warps the left ground-truth depth into the rectified left frame (see the module docs).
pub fn rectified_truth(rect: &RectifiedRig, frame: &StereoFrame) -> RectifiedTruth {
    let (w, h) = (rect.width, rect.height);
    let (f, cx, cy) = (rect.k_new[(0, 0)], rect.k_new[(0, 2)], rect.k_new[(1, 2)]);
    let fy = rect.k_new[(1, 1)];
    let back = rect.r1_rect.inverse();
    let mut depth_m = vec![0f32; w * h];
    let mut wall = vec![false; w * h];
    for v in 0..h {
        for u in 0..w {
            let i = v * w + u;
            if !rect.map_left.valid[i] {
                continue;
            }
            let [x, y] = rect.map_left.src[i];
            let z_raw = sample_depth(&frame.left, x, y);
            if z_raw <= 0.0 {
                continue;
            }
            let ray_rect = Vector3::new((u as f64 - cx) / f, (v as f64 - cy) / fy, 1.0);
            let ray_raw = back * ray_rect;
            let p_raw = ray_raw * (z_raw as f64 / ray_raw.z);
            depth_m[i] = (z_raw as f64 / ray_raw.z) as f32;
            let p_w = frame.w_t_cl * Point3::from(p_raw);
            wall[i] = p_w.z > WALL_MIN_Z_M;
        }
    }
    RectifiedTruth { depth_m, wall }
}

/// The disparity range a frame needs: `ceil(f·b / Z_near) + 1` disparities for the nearest wall
/// depth `Z_near` (the 1st percentile of the true wall depths, so that a few stray pixels do not
/// decide), with that depth; `None` when the frame sees no wall.
pub fn disparities_needed(rect: &RectifiedRig, truth: &RectifiedTruth) -> Option<(i32, f64)> {
    let mut z: Vec<f32> = truth
        .depth_m
        .iter()
        .zip(&truth.wall)
        .filter(|(d, w)| **w && **d > 0.0)
        .map(|(d, _)| *d)
        .collect();
    if z.is_empty() {
        return None;
    }
    let k = z.len() / 100;
    let (_, near, _) = z.select_nth_unstable_by(k, f32::total_cmp);
    let near = f64::from(*near);
    let d = (rect.focal_px() * rect.baseline_m / near).ceil() + 1.0;
    Some((d.min(f64::from(i32::MAX)) as i32, near))
}

/// One bin of the error-against-depth curve.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct DepthBin {
    /// Lower edge of the bin (true depth), metres.
    pub depth_lo_m: f64,
    /// Upper edge, metres.
    pub depth_hi_m: f64,
    /// Evaluable wall pixels in the bin.
    pub pixels: usize,
    /// Fraction of them with a valid disparity.
    pub valid_fraction: f64,
    /// Median absolute relative depth error of the valid ones, percent.
    pub median_abs_err_pct: f64,
}

/// The evaluation of one frame.
#[derive(Debug, Clone, Serialize)]
pub struct StereoSummary {
    /// Frame index.
    pub frame: u64,
    /// Block side S.
    pub block: usize,
    /// Rectified focal length, pixels.
    pub focal_px: f64,
    /// Baseline, metres.
    pub baseline_m: f64,
    /// Fraction of all rectified pixels with a valid disparity.
    pub valid_fraction: f64,
    /// Evaluable textured-wall pixels (interior of a wall, true disparity in range, seen by both).
    pub wall_pixels: usize,
    /// Fraction of them with a valid disparity.
    pub wall_valid_fraction: f64,
    /// Median absolute relative depth error on valid wall pixels with true depth ≤ 3 m, percent.
    pub median_abs_depth_err_pct: f64,
    /// Fraction of valid wall pixels whose disparity is off by more than 1 px.
    pub wall_bad1_fraction: f64,
    /// Error against true depth.
    pub curve: Vec<DepthBin>,
    /// Valid disparities within `EDGE_BAND_PX` of a depth discontinuity (pixels with truth).
    pub edge_pixels: usize,
    /// Fraction of those off by more than 1 px.
    pub edge_bad1_fraction: f64,
    /// Valid disparities on pixels that see nothing, per boundary pixel between surface and
    /// nothing: the mean width (px) by which foreground blocks spill over their boundary.
    pub fattening_px: f64,
}

/// A full evaluation: the rectified pair, the disparity, the depth, the truth and the summary.
#[derive(Debug, Clone)]
pub struct StereoEvaluation {
    /// Rectified left image.
    pub rect_left: GrayImage,
    /// Rectified right image.
    pub rect_right: GrayImage,
    /// Disparity.
    pub disparity: Disparity,
    /// Depth from disparity.
    pub depth: DepthImage,
    /// Ground truth in the rectified frame.
    pub truth: RectifiedTruth,
    /// Absolute relative depth error per pixel (valid disparity and truth), else negative.
    pub rel_err: Vec<f32>,
    /// The numbers.
    pub summary: StereoSummary,
}

fn to_gray(f: &RenderedFrame) -> Result<GrayImage> {
    Ok(GrayImage::new(
        f.width as usize,
        f.height as usize,
        f.gray.clone(),
    )?)
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// Rectifies, matches and evaluates one stereo frame.
pub fn evaluate(
    rect: &RectifiedRig,
    frame: &StereoFrame,
    cfg: &BlockMatchConfig,
) -> Result<StereoEvaluation> {
    let (rect_left, rect_right) =
        rect.rectify_images(&to_gray(&frame.left)?, &to_gray(&frame.right)?)?;
    let disparity = match_blocks(&rect_left, &rect_right, cfg)?;
    let f = rect.focal_px();
    let b = rect.baseline_m;
    let depth = disparity_to_depth(&disparity, f, b)?;
    let truth = rectified_truth(rect, frame);
    let (w, h) = (rect.width, rect.height);
    let r = cfg.block / 2;
    let n = w * h;
    let has = |i: usize| truth.depth_m[i] > 0.0;
    // Discontinuities: a 4-neighbour pair with a relative jump, or truth next to no truth.
    let mut edge = vec![false; n];
    let mut boundary = 0usize;
    for v in 0..h {
        for u in 0..w {
            let i = v * w + u;
            for j in [(u + 1 < w).then_some(i + 1), (v + 1 < h).then_some(i + w)]
                .into_iter()
                .flatten()
            {
                let (a, c) = (truth.depth_m[i], truth.depth_m[j]);
                let jump = match (a > 0.0, c > 0.0) {
                    (true, true) => (a - c).abs() > EDGE_JUMP * a.min(c),
                    (false, false) => false,
                    _ => {
                        if rect.map_left.valid[i] && rect.map_left.valid[j] {
                            boundary += 1;
                        }
                        true
                    }
                };
                if jump {
                    edge[i] = true;
                    edge[j] = true;
                }
            }
        }
    }
    let near_edge = dilate(&edge, w, h, EDGE_BAND_PX);
    let near_block_edge = dilate(&edge, w, h, r + 1);
    let mut rel_err = vec![-1f32; n];
    let (mut valid_all, mut wall_px, mut wall_valid, mut wall_bad) = (0usize, 0usize, 0usize, 0);
    let (mut edge_px, mut edge_bad, mut spill) = (0usize, 0usize, 0usize);
    let mut errs = Vec::new();
    let nbins = 12;
    let (lo, step) = (0.5, 0.25);
    let mut bins: Vec<(usize, usize, Vec<f64>)> = vec![(0, 0, Vec::new()); nbins];
    for v in 0..h {
        for u in 0..w {
            let i = v * w + u;
            let dv = disparity.valid[i];
            valid_all += usize::from(dv);
            if !has(i) {
                if dv && rect.map_left.valid[i] {
                    spill += 1;
                }
                continue;
            }
            let z = truth.depth_m[i] as f64;
            let d_true = f * b / z;
            let err_d = (disparity.values[i] as f64 - d_true).abs();
            if dv && depth.valid[i] {
                rel_err[i] = ((depth.depth_m[i] as f64 - z).abs() / z) as f32;
            }
            if dv && near_edge[i] {
                edge_px += 1;
                edge_bad += usize::from(err_d > 1.0);
            }
            // Evaluable textured-wall pixel: interior of a wall, matching window inside the
            // image, true disparity strictly inside the searched range, right pixel seen.
            let ur = u as f64 - d_true;
            let evaluable = truth.wall[i]
                && !near_block_edge[i]
                && u >= r + cfg.max_disp.max(0) as usize
                && u + r < w
                && v >= r
                && v + r < h
                && d_true > (cfg.min_disp + 1) as f64
                && d_true < (cfg.max_disp - 2) as f64
                && ur >= r as f64
                && rect.map_right.valid[v * w + ur.round() as usize];
            if !evaluable {
                continue;
            }
            wall_px += 1;
            let bin = ((z - lo) / step).floor();
            let bin = (bin >= 0.0 && (bin as usize) < nbins).then_some(bin as usize);
            if let Some(k) = bin {
                bins[k].0 += 1;
            }
            if dv && depth.valid[i] {
                wall_valid += 1;
                wall_bad += usize::from(err_d > 1.0);
                let e = 100.0 * rel_err[i] as f64;
                if z <= 3.0 {
                    errs.push(e);
                }
                if let Some(k) = bin {
                    bins[k].1 += 1;
                    bins[k].2.push(e);
                }
            }
        }
    }
    let frac = |a: usize, b: usize| if b == 0 { 0.0 } else { a as f64 / b as f64 };
    let curve = bins
        .into_iter()
        .enumerate()
        .filter(|(_, b)| b.0 > 0)
        .map(|(k, (px, val, e))| DepthBin {
            depth_lo_m: lo + k as f64 * step,
            depth_hi_m: lo + (k + 1) as f64 * step,
            pixels: px,
            valid_fraction: frac(val, px),
            median_abs_err_pct: median(e),
        })
        .collect();
    let summary = StereoSummary {
        frame: frame.index,
        block: cfg.block,
        focal_px: f,
        baseline_m: b,
        valid_fraction: frac(valid_all, n),
        wall_pixels: wall_px,
        wall_valid_fraction: frac(wall_valid, wall_px),
        median_abs_depth_err_pct: median(errs),
        wall_bad1_fraction: frac(wall_bad, wall_valid),
        curve,
        edge_pixels: edge_px,
        edge_bad1_fraction: frac(edge_bad, edge_px),
        fattening_px: frac(spill, boundary),
    };
    Ok(StereoEvaluation {
        rect_left,
        rect_right,
        disparity,
        depth,
        truth,
        rel_err,
        summary,
    })
}

/// Marks every pixel within Chebyshev distance `k` of a marked pixel (separable max filter).
fn dilate(mask: &[bool], w: usize, h: usize, k: usize) -> Vec<bool> {
    let mut tmp = vec![false; w * h];
    for v in 0..h {
        for u in 0..w {
            if mask[v * w + u] {
                for x in u.saturating_sub(k)..(u + k + 1).min(w) {
                    tmp[v * w + x] = true;
                }
            }
        }
    }
    let mut out = vec![false; w * h];
    for v in 0..h {
        for u in 0..w {
            if tmp[v * w + u] {
                for y in v.saturating_sub(k)..(v + k + 1).min(h) {
                    out[y * w + u] = true;
                }
            }
        }
    }
    out
}

/// Fraction of pixels valid in both disparities whose integer disparities (rounded) agree.
pub fn integer_agreement(a: &Disparity, b: &Disparity) -> (usize, f64) {
    let mut both = 0usize;
    let mut same = 0usize;
    for i in 0..a.valid.len().min(b.valid.len()) {
        if a.valid[i] && b.valid[i] {
            both += 1;
            same += usize::from(a.values[i].round() == b.values[i].round());
        }
    }
    (
        both,
        if both == 0 {
            0.0
        } else {
            same as f64 / both as f64
        },
    )
}
