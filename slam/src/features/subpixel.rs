//! Sub-pixel corner refinement (as OpenCV's `cornerSubPix`), used for checkerboard corners.
//!
//! For a corner `q` every point `p` of a window around it satisfies `∇I(p) · (q − p) = 0`: on a
//! flat area the gradient vanishes, on an edge through `q` the gradient is orthogonal to
//! `q − p`. Weighting by a Gaussian window `m(p) = exp(−|p − c|² / r²)` (r = window half-size,
//! c = current estimate) and summing gives the 2×2 least-squares system
//! `(Σ m ∇I ∇Iᵀ) q = Σ m ∇I ∇Iᵀ p`, solved repeatedly with the window re-centred on the new
//! estimate until the step is below `epsilon_px` or `max_iters` is reached. Two variants:
//!
//! * [`SubPixMethod::Resample`] — exactly OpenCV's `cornerSubPix` (zero zone off): the window is
//!   resampled bilinearly around the estimate and differentiated by central differences.
//!   Cross-checked against OpenCV 5.1 to 1e-5 px. Bilinear resampling biases sharp edges.
//! * [`SubPixMethod::PixelGrid`] (default) — the same equations on the original pixel grid
//!   (central-difference gradients at integer pixels, mask centred on the estimate, pixels
//!   within `r + ½` of it), which avoids the resampling bias: on blurred checkerboard corners it
//!   is 3–5× more accurate.
//!
//! Pixel centres are at integer coordinates (x right, y down).

use crate::{GrayImage, SlamError};

/// Refinement settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SubPixConfig {
    /// Window half-size in pixels (window side `2 r + 1`).
    pub half_window: usize,
    /// Maximum number of iterations.
    pub max_iters: usize,
    /// Stop when the update step is shorter than this (pixels).
    pub epsilon_px: f64,
    /// Where the gradients are taken.
    pub method: SubPixMethod,
}

/// Gradient sampling of the refinement (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum SubPixMethod {
    /// OpenCV `cornerSubPix`: bilinear resampling around the estimate.
    Resample,
    /// Gradients at the original pixels (more accurate).
    PixelGrid,
}

impl Default for SubPixConfig {
    fn default() -> Self {
        SubPixConfig {
            half_window: 5,
            max_iters: 40,
            epsilon_px: 1e-3,
            method: SubPixMethod::PixelGrid,
        }
    }
}

/// Result of refining one corner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Refined {
    /// Refined x (pixels).
    pub x: f64,
    /// Refined y (pixels).
    pub y: f64,
    /// Iterations used.
    pub iterations: usize,
    /// True when the step fell below `epsilon_px`. False when the iteration limit was hit (the
    /// last estimate is returned, as OpenCV does) or when the system was singular or the estimate
    /// left the image or moved more than the window half-size (then the input point is returned).
    pub converged: bool,
}

/// Refines one corner starting from `(x0, y0)`.
///
/// Errors: non-finite start, start outside the image, zero window, or an image smaller than the
/// window.
pub fn refine_corner(
    img: &GrayImage,
    x0: f64,
    y0: f64,
    cfg: &SubPixConfig,
) -> Result<Refined, SlamError> {
    if !x0.is_finite() || !y0.is_finite() {
        return Err(SlamError::NonFinite("corner start"));
    }
    if cfg.half_window == 0 {
        return Err(SlamError::InvalidParameter {
            name: "half_window",
            reason: "must be at least 1".into(),
        });
    }
    let min = 2 * cfg.half_window + 3;
    super::fast::check_size(img, min)?;
    let (w, h) = (img.width() as f64, img.height() as f64);
    if x0 < 0.0 || y0 < 0.0 || x0 > w - 1.0 || y0 > h - 1.0 {
        return Err(SlamError::InvalidParameter {
            name: "corner",
            reason: format!("({x0}, {y0}) outside the image"),
        });
    }
    let r = cfg.half_window as isize;
    let n = (2 * r + 3) as usize; // window plus one-pixel rim for the central differences
    let inv_r2 = 1.0 / (r * r) as f64;
    let mask: Vec<f64> = (-r..=r).map(|i| (-(i * i) as f64 * inv_r2).exp()).collect();
    let eps2 = cfg.epsilon_px * cfg.epsilon_px;
    let (mut cx, mut cy) = (x0, y0);
    let mut buf = vec![0.0; n * n];
    let mut converged = false;
    let mut failed = false;
    let mut iterations = 0;
    while iterations < cfg.max_iters {
        iterations += 1;
        let (a, b, c, bb1, bb2) = match cfg.method {
            SubPixMethod::Resample => {
                for (j, row) in buf.chunks_mut(n).enumerate() {
                    let sy = cy + j as f64 - (r + 1) as f64;
                    for (i, v) in row.iter_mut().enumerate() {
                        *v = img.sample_bilinear(cx + i as f64 - (r + 1) as f64, sy);
                    }
                }
                let (mut a, mut b, mut c, mut bb1, mut bb2) = (0.0, 0.0, 0.0, 0.0, 0.0);
                for py in -r..=r {
                    let j = (py + r + 1) as usize;
                    for px in -r..=r {
                        let i = (px + r + 1) as usize;
                        let m = mask[(py + r) as usize] * mask[(px + r) as usize];
                        let gx = buf[j * n + i + 1] - buf[j * n + i - 1];
                        let gy = buf[(j + 1) * n + i] - buf[(j - 1) * n + i];
                        let (gxx, gxy, gyy) = (gx * gx * m, gx * gy * m, gy * gy * m);
                        a += gxx;
                        b += gxy;
                        c += gyy;
                        bb1 += gxx * px as f64 + gxy * py as f64;
                        bb2 += gxy * px as f64 + gyy * py as f64;
                    }
                }
                (a, b, c, bb1, bb2)
            }
            SubPixMethod::PixelGrid => grid_system(img, cx, cy, r),
        };
        let det = a * c - b * b;
        if det.abs() <= 1e-12 * (a + c).max(1.0).powi(2) {
            failed = true;
            break;
        }
        let dx = (c * bb1 - b * bb2) / det;
        let dy = (a * bb2 - b * bb1) / det;
        cx += dx;
        cy += dy;
        if !(cx >= 0.0 && cy >= 0.0 && cx <= w - 1.0 && cy <= h - 1.0) {
            failed = true;
            break;
        }
        if dx * dx + dy * dy <= eps2 {
            converged = true;
            break;
        }
    }
    let rw = cfg.half_window as f64;
    if failed || (cx - x0).abs() > rw || (cy - y0).abs() > rw {
        return Ok(Refined {
            x: x0,
            y: y0,
            iterations,
            converged: false,
        });
    }
    Ok(Refined {
        x: cx,
        y: cy,
        iterations,
        converged,
    })
}

/// Normal equations on the pixel grid, in coordinates relative to (cx, cy).
fn grid_system(img: &GrayImage, cx: f64, cy: f64, r: isize) -> (f64, f64, f64, f64, f64) {
    let (w, h) = (img.width() as isize, img.height() as isize);
    let (xi, yi) = (cx.round() as isize, cy.round() as isize);
    let lim = r as f64 + 0.5;
    let inv_r2 = 1.0 / (r * r) as f64;
    let (mut a, mut b, mut c, mut bb1, mut bb2) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for y in (yi - r - 1).max(1)..=(yi + r + 1).min(h - 2) {
        let py = y as f64 - cy;
        if py.abs() > lim {
            continue;
        }
        for x in (xi - r - 1).max(1)..=(xi + r + 1).min(w - 2) {
            let px = x as f64 - cx;
            if px.abs() > lim {
                continue;
            }
            let (xu, yu) = (x as usize, y as usize);
            let m = (-(px * px + py * py) * inv_r2).exp();
            let gx = img.get(xu + 1, yu) as f64 - img.get(xu - 1, yu) as f64;
            let gy = img.get(xu, yu + 1) as f64 - img.get(xu, yu - 1) as f64;
            let (gxx, gxy, gyy) = (gx * gx * m, gx * gy * m, gy * gy * m);
            a += gxx;
            b += gxy;
            c += gyy;
            bb1 += gxx * px + gxy * py;
            bb2 += gxy * px + gyy * py;
        }
    }
    (a, b, c, bb1, bb2)
}

/// Refines many corners; see [`refine_corner`].
pub fn refine_corners(
    img: &GrayImage,
    corners: &[(f64, f64)],
    cfg: &SubPixConfig,
) -> Result<Vec<Refined>, SlamError> {
    corners
        .iter()
        .map(|&(x, y)| refine_corner(img, x, y, cfg))
        .collect()
}
