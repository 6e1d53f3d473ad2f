//! Block matching on rectified rows (thesis §4.3.3, Eq 4.117–4.119): for every left pixel, the
//! S×S block is compared with right blocks shifted by the disparity d ∈ [min_disp, max_disp)
//! (right pixel `x − d` on the same row) and the cheapest shift is kept.
//!
//! Two searches share the same cost and the same checks:
//! - [`Search::Exhaustive`]: every disparity, with incremental box sums — per disparity a running
//!   column sum over the S rows (one add and one subtract per new row) and a running horizontal
//!   sum over S columns, so a cost costs O(1) per (pixel, disparity) whatever S.
//! - [`Search::Diamond`]: the diamond search of Zhu and Ma, see [`super::diamond`].
//!
//! Checks (a pixel failing any of them is marked invalid — never guessed):
//! 1. texture: the mean absolute horizontal gradient `|L(x+1,y) − L(x−1,y)|` over the block must
//!    reach `min_texture` (gray levels), rejecting flat blocks;
//! 2. range: the whole disparity range must be evaluable (the right block inside the image), and
//!    the minimum must not lie on the first or last disparity (no proof of a local minimum);
//! 3. uniqueness: the best cost C1 and the best cost C2 among disparities at least 2 away must
//!    satisfy `C2 > (1 + uniqueness) · C1 + uniqueness_floor · S²` (ambiguous minima are
//!    rejected; the absolute floor matters when C1 ≈ 0, e.g. on exactly repeated texture);
//! 4. left–right consistency: searching from the matched right pixel back into the left image
//!    gives `d_RL` with `|d_LR − d_RL| ≤ 1`.
//!
//! Sub-pixel refinement fits a parabola through the costs at d − 1, d, d + 1:
//! `d* = d + (C₋ − C₊) / (2 (C₋ − 2C + C₊))`, clamped to ±0.5.

use super::checks::Texture;
use super::cost::Cost;
use super::diamond::match_diamond;
use super::exhaustive::exhaustive;
use crate::error::SlamError;
use crate::image::GrayImage;

/// The search strategy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Search {
    /// All disparities of the range (incremental box sums).
    Exhaustive,
    /// Diamond search of Zhu and Ma over (d, dy) with |dy| ≤ `max_dy` (0 or 1; 0 = rectified
    /// rows only, the pattern then degenerates to ±2 / ±1 steps along the row).
    Diamond {
        /// Largest vertical offset searched (allowance for residual misrectification): 0 or 1.
        max_dy: usize,
    },
}

/// Block-matching parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlockMatchConfig {
    /// Block side S in pixels: odd, ≥ 3, ≤ 255.
    pub block: usize,
    /// Smallest disparity searched (inclusive), pixels.
    pub min_disp: i32,
    /// Largest disparity searched (exclusive), pixels.
    pub max_disp: i32,
    /// Cost function.
    pub cost: Cost,
    /// Search strategy.
    pub search: Search,
    /// Minimum mean absolute horizontal gradient in the block (gray levels); 0 disables.
    pub min_texture: f32,
    /// Uniqueness margin u: require C2 > (1 + u) C1 + floor · S².
    pub uniqueness: f32,
    /// Absolute uniqueness margin per block pixel, in per-pixel cost units (gray levels for
    /// SAD/MAD, squared gray levels for MSE).
    pub uniqueness_floor: f32,
    /// Parabola sub-pixel refinement.
    pub subpixel: bool,
    /// Left–right consistency check (|d_LR − d_RL| ≤ 1).
    pub lr_check: bool,
}

impl Default for BlockMatchConfig {
    /// Block 9, disparities [0, 64), SAD, exhaustive, texture 2, uniqueness 0.05 with floor 1,
    /// sub-pixel, LR.
    fn default() -> Self {
        BlockMatchConfig {
            block: 9,
            min_disp: 0,
            max_disp: 64,
            cost: Cost::Sad,
            search: Search::Exhaustive,
            min_texture: 2.0,
            uniqueness: 0.05,
            uniqueness_floor: 1.0,
            subpixel: true,
            lr_check: true,
        }
    }
}

/// A disparity image: right pixel = (x − d, y + dy). Invalid pixels have `valid = false` and
/// `values = 0`; no NaN anywhere.
#[derive(Debug, Clone, PartialEq)]
pub struct Disparity {
    /// Width, pixels.
    pub width: usize,
    /// Height, pixels.
    pub height: usize,
    /// Disparity (sub-pixel when enabled) per pixel, row-major.
    pub values: Vec<f32>,
    /// Validity mask.
    pub valid: Vec<bool>,
    /// Normalized cost (Eq 4.117–4.119) of the chosen match, 0 when invalid.
    pub cost: Vec<f32>,
    /// Vertical offset of the chosen match (always 0 except for a band diamond search).
    pub dy: Vec<i8>,
    /// Number of block costs computed (exhaustive: every (pixel, disparity); diamond: distinct
    /// (pixel, candidate) costs computed, both directions of the LR check included — a cost
    /// needed by several searches is computed once).
    pub evaluations: u64,
    /// Of the diamond's evaluations, those obtained incrementally from the same candidate's
    /// exact cost at the pixel above (one block row in, one out) or, for blocks wider than 16,
    /// at the previous pixel of the row (one column in, one out); 0 for exhaustive.
    pub shifted: u64,
}

impl Disparity {
    /// Disparity at (x, y) when valid.
    pub fn get(&self, x: usize, y: usize) -> Option<f32> {
        let i = y * self.width + x;
        (x < self.width && y < self.height && self.valid[i]).then(|| self.values[i])
    }

    /// Number of valid pixels.
    pub fn valid_count(&self) -> usize {
        self.valid.iter().filter(|&&v| v).count()
    }

    fn empty(width: usize, height: usize) -> Self {
        let n = width * height;
        Disparity {
            width,
            height,
            values: vec![0.0; n],
            valid: vec![false; n],
            cost: vec![0.0; n],
            dy: vec![0; n],
            evaluations: 0,
            shifted: 0,
        }
    }
}

/// Image geometry of a matching run: the evaluable pixel rectangle and the disparity range.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Geometry {
    pub w: usize,
    pub r: usize,
    pub x_lo: usize,
    pub x_hi: usize,
    pub y_lo: usize,
    pub y_hi: usize,
    pub dmin: i32,
    pub dmax: i32,
}

fn validate(
    left: &GrayImage,
    right: &GrayImage,
    cfg: &BlockMatchConfig,
) -> Result<Geometry, SlamError> {
    if left.width() != right.width() || left.height() != right.height() {
        return Err(SlamError::InvalidParameter {
            name: "right",
            reason: format!(
                "left image is {}x{} but right image is {}x{}",
                left.width(),
                left.height(),
                right.width(),
                right.height()
            ),
        });
    }
    if cfg.block.is_multiple_of(2) || cfg.block < 3 || cfg.block > 255 {
        return Err(SlamError::InvalidParameter {
            name: "block",
            reason: format!("block size must be odd and in [3, 255], got {}", cfg.block),
        });
    }
    if cfg.min_disp >= cfg.max_disp {
        return Err(SlamError::InvalidParameter {
            name: "disparity range",
            reason: format!("empty range [{}, {})", cfg.min_disp, cfg.max_disp),
        });
    }
    let finite = [cfg.min_texture, cfg.uniqueness, cfg.uniqueness_floor];
    if !finite.iter().all(|v| v.is_finite()) {
        return Err(SlamError::NonFinite(
            "min_texture / uniqueness / uniqueness_floor",
        ));
    }
    if finite.iter().any(|&v| v < 0.0) {
        return Err(SlamError::InvalidParameter {
            name: "min_texture / uniqueness / uniqueness_floor",
            reason: "must be non-negative".into(),
        });
    }
    let max_dy = match cfg.search {
        Search::Exhaustive => 0,
        Search::Diamond { max_dy } if max_dy <= 1 => max_dy,
        Search::Diamond { max_dy } => {
            return Err(SlamError::InvalidParameter {
                name: "max_dy",
                reason: format!("must be 0 or 1, got {max_dy}"),
            })
        }
    };
    let (w, h) = (left.width(), left.height());
    let r = cfg.block / 2;
    let x_lo = r + cfg.max_disp.saturating_sub(1).max(0) as usize;
    let right_margin = r + cfg.min_disp.saturating_neg().max(0) as usize;
    let v_margin = r + max_dy;
    if w <= x_lo + right_margin || h <= 2 * v_margin {
        let needed_w = x_lo + right_margin + 1;
        return Err(SlamError::ImageTooSmall {
            width: w,
            height: h,
            min: needed_w.max(2 * v_margin + 1),
        });
    }
    Ok(Geometry {
        w,
        r,
        x_lo,
        x_hi: w - right_margin,
        y_lo: v_margin,
        y_hi: h - v_margin,
        dmin: cfg.min_disp,
        dmax: cfg.max_disp,
    })
}

/// Computes the disparity of every left pixel (see the module docs for the checks).
///
/// Errors: images of different sizes, an even / too small / too large block, an empty
/// disparity range, `max_dy > 1`, negative or non-finite thresholds, or an image too small to
/// hold one block plus the disparity range.
pub fn match_blocks(
    left: &GrayImage,
    right: &GrayImage,
    cfg: &BlockMatchConfig,
) -> Result<Disparity, SlamError> {
    let geo = validate(left, right, cfg)?;
    let tex = Texture::new(left, cfg.block, cfg.min_texture);
    let mut out = Disparity::empty(left.width(), left.height());
    match (cfg.search, cfg.cost.squared()) {
        (Search::Exhaustive, false) => exhaustive::<false>(left, right, cfg, &geo, &tex, &mut out),
        (Search::Exhaustive, true) => exhaustive::<true>(left, right, cfg, &geo, &tex, &mut out),
        (Search::Diamond { max_dy }, false) => {
            match_diamond::<false>(left, right, cfg, &geo, &tex, max_dy as i32, &mut out)
        }
        (Search::Diamond { max_dy }, true) => {
            match_diamond::<true>(left, right, cfg, &geo, &tex, max_dy as i32, &mut out)
        }
    }
    Ok(out)
}
