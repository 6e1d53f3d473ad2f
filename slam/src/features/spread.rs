//! Spreading FAST corners over the image: grid bucketing and a global cap ranked by the Harris
//! response (as ORB ranks FAST corners; thesis §4.1.1–4.1.2).
//!
//! All FAST corners get `response = harris_at(x, y)` (7×7 box window, k = 0.04). With a grid of
//! `cols × rows` cells and a cap of `max` keypoints, every cell first keeps its best
//! `max(1, floor(max / cells))` corners; the budget left (rounding, sparse cells) is then
//! filled with the best remaining corners anywhere. Without a grid the best `max`
//! corners are kept. Ranking ties go to the earlier (row-major) corner; output is row-major.

use super::fast::detect_fast;
use super::harris::harris_at;
use super::Keypoint;
use crate::{GrayImage, SlamError};

/// FAST detection and spreading settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FastConfig {
    /// FAST intensity threshold t.
    pub threshold: u8,
    /// 3×3 non-maximum suppression by FAST score.
    pub nms: bool,
    /// Global cap on the number of keypoints (ranked by Harris response); `None` = all.
    pub max_keypoints: Option<usize>,
    /// Grid `(cols, rows)` for bucketing; `None` = no bucketing.
    pub grid: Option<(usize, usize)>,
}

impl Default for FastConfig {
    fn default() -> Self {
        FastConfig {
            threshold: 20,
            nms: true,
            max_keypoints: Some(1000),
            grid: Some((8, 6)),
        }
    }
}

/// Orders indices by descending response, ties by index.
fn rank(kps: &[Keypoint], idx: &mut [usize]) {
    idx.sort_by(|&a, &b| kps[b].response.total_cmp(&kps[a].response).then(a.cmp(&b)));
}

/// FAST corners with Harris responses, bucketed and capped (see the module docs).
///
/// Errors: image smaller than 7×7; a grid with zero cells.
pub fn detect_fast_spread(img: &GrayImage, cfg: &FastConfig) -> Result<Vec<Keypoint>, SlamError> {
    detect_fast_spread_within(img, cfg, 0)
}

/// As [`detect_fast_spread`], but corners closer than `border` pixels to the image border are
/// discarded before ranking, so that the cap counts only usable keypoints (e.g. `border` = the
/// BRIEF half patch).
pub fn detect_fast_spread_within(
    img: &GrayImage,
    cfg: &FastConfig,
    border: usize,
) -> Result<Vec<Keypoint>, SlamError> {
    if let Some((gc, gr)) = cfg.grid {
        if gc == 0 || gr == 0 || gc.checked_mul(gr).is_none() {
            return Err(SlamError::InvalidParameter {
                name: "grid",
                reason: format!("{gc}x{gr} is not a valid grid"),
            });
        }
    }
    let mut kps = detect_fast(img, cfg.threshold, cfg.nms)?;
    if border > super::fast::FAST_BORDER {
        let (xm, ym) = ((img.width() - 1) as f64, (img.height() - 1) as f64);
        let b = border as f64;
        kps.retain(|k| k.x >= b && k.y >= b && k.x + b <= xm && k.y + b <= ym);
    }
    for kp in kps.iter_mut() {
        kp.response = harris_at(img, kp.x as usize, kp.y as usize);
    }
    let Some(max) = cfg.max_keypoints else {
        return Ok(kps);
    };
    if kps.len() <= max {
        return Ok(kps);
    }
    let mut keep = vec![false; kps.len()];
    let mut n_kept = 0;
    if let Some((gc, gr)) = cfg.grid {
        let cap = (max / (gc * gr)).max(1);
        let (w, h) = (img.width(), img.height());
        let mut cells: Vec<Vec<usize>> = vec![Vec::new(); gc * gr];
        for (i, kp) in kps.iter().enumerate() {
            let cx = (kp.x as usize * gc / w).min(gc - 1);
            let cy = (kp.y as usize * gr / h).min(gr - 1);
            cells[cy * gc + cx].push(i);
        }
        let mut chosen = Vec::new();
        for cell in cells.iter_mut() {
            rank(&kps, cell);
            chosen.extend(cell.iter().take(cap));
        }
        // More than max survivors (more cells than keypoints): keep the best max of them.
        rank(&kps, &mut chosen);
        for &i in chosen.iter().take(max) {
            keep[i] = true;
            n_kept += 1;
        }
    }
    if n_kept < max {
        let mut rest: Vec<usize> = (0..kps.len()).filter(|&i| !keep[i]).collect();
        rank(&kps, &mut rest);
        for &i in rest.iter().take(max - n_kept) {
            keep[i] = true;
        }
    }
    Ok(kps
        .into_iter()
        .zip(keep)
        .filter_map(|(k, s)| s.then_some(k))
        .collect())
}
