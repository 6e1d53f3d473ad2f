//! Checkerboard detection (thesis §5.3: Harris rather than FAST, since a checkerboard corner is
//! the intersection of two edges): Harris response with non-maximum suppression, an X-junction
//! test that keeps only saddle points (four alternating light/dark sectors on a circle around the
//! candidate; the L-shaped corners at the board's outer edge have two), sub-pixel refinement, and
//! ordering into the grid ([`super::grid`]). A view whose board is not fully found is rejected
//! with the reason.

use nalgebra::Vector2;

use super::grid::order_grid;
use super::{CalibError, Pattern};
use crate::features::harris::{response_image, ResponseKind, Window};
use crate::features::subpixel::{refine_corner, SubPixConfig};
use crate::image::GrayImage;

/// Number of light/dark transitions on a circle of `radius` px around (x, y), and the contrast.
fn ring_transitions(img: &GrayImage, x: f64, y: f64, radius: f64) -> (usize, f64) {
    const N: usize = 32;
    let samples: Vec<f64> = (0..N)
        .map(|k| {
            let a = k as f64 / N as f64 * std::f64::consts::TAU;
            img.sample_bilinear(x + radius * a.cos(), y + radius * a.sin())
        })
        .collect();
    let (lo, hi) = samples
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
            (l.min(v), h.max(v))
        });
    let mid = 0.5 * (lo + hi);
    let bits: Vec<bool> = samples.iter().map(|&v| v > mid).collect();
    let transitions = (0..N).filter(|&k| bits[k] != bits[(k + 1) % N]).count();
    (transitions, hi - lo)
}

/// Finds the pattern's inner corners in an image, ordered as [`Pattern::board_points`].
pub fn detect_checkerboard(
    img: &GrayImage,
    pattern: &Pattern,
) -> Result<Vec<Vector2<f64>>, CalibError> {
    let resp = response_image(
        img,
        &Window::Gaussian {
            sigma_px: 1.5,
            radius: 4,
        },
        ResponseKind::Harris { k: 0.04 },
    )
    .map_err(|e| CalibError::Input(format!("image: {e}")))?;
    let max = resp.data.iter().cloned().fold(0.0f64, f64::max);
    if !(max > 0.0) {
        return Err(CalibError::Input(
            "board not found: no corners in the image".into(),
        ));
    }
    let (w, h) = (resp.width, resp.height);
    let thr = 0.02 * max;
    let nms = 4isize;
    let border = 8usize;
    let mut cands = Vec::new();
    for y in border..h.saturating_sub(border) {
        for x in border..w.saturating_sub(border) {
            let v = resp.get(x, y);
            if v <= thr {
                continue;
            }
            let mut is_max = true;
            'n: for dy in -nms..=nms {
                for dx in -nms..=nms {
                    if dx == 0 && dy == 0 {
                        continue;
                    }
                    let o = resp.get((x as isize + dx) as usize, (y as isize + dy) as usize);
                    let earlier = dy < 0 || (dy == 0 && dx < 0);
                    if (earlier && o >= v) || (!earlier && o > v) {
                        is_max = false;
                        break 'n;
                    }
                }
            }
            if !is_max {
                continue;
            }
            let (t, contrast) = ring_transitions(img, x as f64, y as f64, 5.0);
            if t == 4 && contrast > 40.0 {
                cands.push((x as f64, y as f64));
            }
        }
    }
    let cfg = SubPixConfig::default();
    let mut refined: Vec<Vector2<f64>> = Vec::with_capacity(cands.len());
    for (x, y) in cands {
        let Ok(r) = refine_corner(img, x, y, &cfg) else {
            continue;
        };
        if !r.converged || (r.x - x).abs() > 3.0 || (r.y - y).abs() > 3.0 {
            continue;
        }
        let p = Vector2::new(r.x, r.y);
        if refined.iter().all(|q| (q - p).norm() > 2.0) {
            refined.push(p);
        }
    }
    order_grid(&refined, pattern)
}
