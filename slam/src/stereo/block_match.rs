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
use super::diamond::match_diamond;
use super::disparity::Geometry;
pub use super::disparity::{BlockMatchConfig, Disparity, Search};
use super::exhaustive::exhaustive;
use crate::error::SlamError;
use crate::image::GrayImage;

/// Checks the pair and the configuration; the evaluable rectangle and disparity range.
pub(crate) fn validate(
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
