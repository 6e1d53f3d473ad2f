//! The stereo metrics ([`StereoSummary`]): one frame rectified, block matched (Eq 4.117–4.119),
//! converted to depth (Eq 4.71, `Z = f b / d`) and compared with the rectified ground truth.

use anyhow::Result;
use serde::Serialize;
use slam::stereo::{
    disparity_to_depth, match_blocks, BlockMatchConfig, DepthImage, Disparity, RectifiedRig,
};
use slam::GrayImage;

use super::rig::StereoFrame;
use super::truth::{rectified_truth, RectifiedTruth, EDGE_JUMP};

/// Distance from a discontinuity within which a pixel counts as "near an edge", pixels.
const EDGE_BAND_PX: usize = 8;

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
    let (rect_left, rect_right) = rect.rectify_images(
        &crate::bridge::gray(&frame.left)?,
        &crate::bridge::gray(&frame.right)?,
    )?;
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
