//! What block matching is asked and what it answers (thesis §4.3.3): the search strategy, the
//! configuration (block size S, disparity range, cost, checks) and the disparity map with its
//! validity, plus the image geometry the searches share. A leaf module: [`super::block_match`]
//! drives the searches, and [`super::exhaustive`], [`super::diamond`] and the checks read these
//! types without depending on the driver.

use super::cost::Cost;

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

    pub(crate) fn empty(width: usize, height: usize) -> Self {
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
