//! FAST-9 corner detection (thesis §4.1.2) with the semantics of OpenCV's
//! `FastFeatureDetector(threshold, nonmaxSuppression = true, TYPE_9_16)`.
//!
//! * Circle: the 16-pixel Bresenham circle of radius 3, in OpenCV's order starting below the
//!   centre, `(dx, dy) = (0, 3), (1, 3), (2, 2), …` (image frame: x right, y down).
//! * Corner test: pixel `p` with intensity `I` is a corner iff 9 contiguous circle pixels are all
//!   `> I + t` or all `< I − t` (strict).
//! * High-speed pre-test: the thesis tests the compass pixels 1, 5, 9, 13 (indices 0, 4, 8, 12
//!   here). For a 9-arc every pair of opposite circle pixels `(k, k + 8)` contains at least one
//!   arc pixel, so a candidate is rejected as soon as one opposite pair — first (0, 8), then
//!   (4, 12), then the others — has no pixel of the required class. This is exact pruning.
//! * Score (OpenCV `cornerScore<16>`): the largest threshold for which `p` is still a corner,
//!   i.e. `max(t, max over 9-arcs of min |I − I_k| in one class) − 1`.
//! * Non-maximum suppression: a corner is kept iff its score is strictly greater than the scores
//!   of all 8 neighbours (non-corners score 0). Pixels closer than 3 to the border are excluded.
//!
//! Output is in row-major order; `score` is the FAST score, `angle` and `response` are 0.

use super::Keypoint;
use crate::{GrayImage, SlamError};

/// Pixels closer than this to any image border are never corners.
pub const FAST_BORDER: usize = 3;
/// The smallest image side FAST accepts (one pixel plus the circle on both sides).
pub const FAST_MIN_SIDE: usize = 2 * FAST_BORDER + 1;

/// The 16 circle offsets `(dx, dy)` in OpenCV order.
pub const CIRCLE: [(i32, i32); 16] = [
    (0, 3),
    (1, 3),
    (2, 2),
    (3, 1),
    (3, 0),
    (3, -1),
    (2, -2),
    (1, -3),
    (0, -3),
    (-1, -3),
    (-2, -2),
    (-3, -1),
    (-3, 0),
    (-3, 1),
    (-2, 2),
    (-1, 3),
];

/// Linear offsets of the circle for a row stride, repeated so that `off[k]` for `k < 25` wraps.
fn offsets(stride: usize) -> [isize; 25] {
    let mut off = [0isize; 25];
    for (k, o) in off.iter_mut().enumerate() {
        let (dx, dy) = CIRCLE[k % 16];
        *o = dx as isize + dy as isize * stride as isize;
    }
    off
}

/// Checks the minimal size for FAST.
pub(crate) fn check_size(img: &GrayImage, min: usize) -> Result<(), SlamError> {
    if img.width() < min || img.height() < min {
        return Err(SlamError::ImageTooSmall {
            width: img.width(),
            height: img.height(),
            min,
        });
    }
    Ok(())
}

/// FAST score of pixel index `p` (OpenCV `cornerScore<16>`): `max(t, best arc minimum) − 1`.
///
/// # Safety
/// `p + off[k]` must be a valid index of `data` for all `k`.
#[inline]
unsafe fn corner_score(data: &[u8], p: usize, off: &[isize; 25], threshold: i32) -> i32 {
    #[cfg(target_arch = "x86_64")]
    {
        sse2::corner_score(data, p, off, threshold)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        corner_score_scalar(data, p, off, threshold)
    }
}

/// [`corner_score`] for tests.
///
/// # Safety
/// `p + off[k]` must be a valid index of `data` for all `k`.
#[cfg(test)]
pub(crate) unsafe fn corner_score_any(data: &[u8], p: usize, off: &[isize; 25], t: i32) -> i32 {
    corner_score(data, p, off, t)
}

/// Scalar [`corner_score`] (reference for the SIMD version).
///
/// # Safety
/// `p + off[k]` must be a valid index of `data` for all `k`.
#[inline]
#[cfg_attr(target_arch = "x86_64", allow(dead_code))]
pub(crate) unsafe fn corner_score_scalar(
    data: &[u8],
    p: usize,
    off: &[isize; 25],
    threshold: i32,
) -> i32 {
    let v = *data.get_unchecked(p) as i32;
    let mut d = [0i32; 25];
    for k in 0..25 {
        d[k] = v - *data.get_unchecked((p as isize + off[k]) as usize) as i32;
    }
    let mut a0 = threshold;
    let mut k = 0;
    while k < 16 {
        let mut a = d[k + 1].min(d[k + 2]).min(d[k + 3]);
        if a > a0 {
            a = a
                .min(d[k + 4])
                .min(d[k + 5])
                .min(d[k + 6])
                .min(d[k + 7])
                .min(d[k + 8]);
            a0 = a0.max(a.min(d[k]));
            a0 = a0.max(a.min(d[k + 9]));
        }
        k += 2;
    }
    let mut b0 = -a0;
    let mut k = 0;
    while k < 16 {
        let mut b = d[k + 1]
            .max(d[k + 2])
            .max(d[k + 3])
            .max(d[k + 4])
            .max(d[k + 5]);
        if b < b0 {
            b = b.max(d[k + 6]).max(d[k + 7]).max(d[k + 8]);
            b0 = b0.min(b.max(d[k]));
            b0 = b0.min(b.max(d[k + 9]));
        }
        k += 2;
    }
    -b0 - 1
}

/// FAST score of pixel (x, y) for threshold `t`, or `None` when (x, y) is not a corner or lies
/// within [`FAST_BORDER`] of the border.
pub fn fast_score(img: &GrayImage, x: usize, y: usize, threshold: u8) -> Option<u8> {
    let (w, h) = (img.width(), img.height());
    if x < FAST_BORDER || y < FAST_BORDER || x + FAST_BORDER >= w || y + FAST_BORDER >= h {
        return None;
    }
    let off = offsets(w);
    let data = img.data();
    let p = y * w + x;
    let v = data[p] as i32;
    let t = threshold as i32;
    let mut run_dark = 0;
    let mut run_bright = 0;
    let mut corner = false;
    for o in off.iter() {
        let c = data[(p as isize + o) as usize] as i32;
        run_dark = if c < v - t { run_dark + 1 } else { 0 };
        run_bright = if c > v + t { run_bright + 1 } else { 0 };
        if run_dark >= 9 || run_bright >= 9 {
            corner = true;
            break;
        }
    }
    if !corner {
        return None;
    }
    // SAFETY: (x, y) is at least FAST_BORDER from every border, so every circle pixel exists.
    Some(unsafe { corner_score(data, p, &off, t) } as u8)
}

/// FAST-9 corners with optional 3×3 non-maximum suppression (see the module docs), in
/// row-major order. With `nms = true` the corner set and scores equal OpenCV's
/// `FastFeatureDetector(threshold, true, TYPE_9_16)` (cross-checked exactly on textured, noise
/// and blocky images). With `nms = false` the set equals OpenCV's, and the score is still
/// computed (OpenCV reports 0 there).
///
/// Errors with [`SlamError::ImageTooSmall`] for images smaller than 7×7. A flat image gives no
/// corners.
pub fn detect_fast(img: &GrayImage, threshold: u8, nms: bool) -> Result<Vec<Keypoint>, SlamError> {
    detect_fast_impl(img, threshold, nms, true)
}

/// `simd = false` forces the scalar row scan (for tests; results are identical).
pub(crate) fn detect_fast_impl(
    img: &GrayImage,
    threshold: u8,
    nms: bool,
    simd: bool,
) -> Result<Vec<Keypoint>, SlamError> {
    check_size(img, FAST_MIN_SIDE)?;
    let (w, h) = (img.width(), img.height());
    let data = img.data();
    let off = offsets(w);
    let t = threshold as i32;
    // tab[d + 255]: 1 = darker (d < −t), 2 = brighter (d > t), where d = I_k − I.
    let mut tab = [0u8; 511];
    for (i, e) in tab.iter_mut().enumerate() {
        let d = i as i32 - 255;
        *e = if d < -t {
            1
        } else if d > t {
            2
        } else {
            0
        };
    }
    let mut scores = vec![0u8; 3 * w];
    let mut pos: [Vec<usize>; 3] = [Vec::new(), Vec::new(), Vec::new()];
    let mut out = Vec::new();
    for y in FAST_BORDER..h - 2 {
        let slot = (y - FAST_BORDER) % 3;
        scores[slot * w..(slot + 1) * w].fill(0);
        let mut cur = std::mem::take(&mut pos[slot]);
        cur.clear();
        if y < h - FAST_BORDER {
            let row_scores = &mut scores[slot * w..(slot + 1) * w];
            #[cfg(target_arch = "x86_64")]
            // SAFETY: as for detect_row; SSE2 is part of the x86_64 baseline.
            let x0 = if simd {
                unsafe { sse2::detect_row(data, w, y, &off, threshold, nms, row_scores, &mut cur) }
            } else {
                FAST_BORDER
            };
            #[cfg(not(target_arch = "x86_64"))]
            let x0 = {
                let _ = simd;
                FAST_BORDER
            };
            // SAFETY: y in [3, h − 3) and x in [3, w − 3) keep every circle pixel in bounds.
            unsafe { detect_row(data, w, y, x0, &off, &tab, t, nms, row_scores, &mut cur) };
        }
        pos[slot] = cur;
        if y == FAST_BORDER {
            continue;
        }
        // Emit row y − 1 using rows y − 2 (pprev), y − 1 (prev), y (curr).
        let prev_slot = (y - 1 - FAST_BORDER) % 3;
        let pprev_slot = (y + 1 - FAST_BORDER) % 3; // == (y − 2 − 3) mod 3; zero for y − 2 < 3
        let prev = &scores[prev_slot * w..(prev_slot + 1) * w];
        let pprev = &scores[pprev_slot * w..(pprev_slot + 1) * w];
        let curr = &scores[slot * w..(slot + 1) * w];
        for &x in pos[prev_slot].iter() {
            let s = prev[x];
            let keep = !nms
                || (s > prev[x + 1]
                    && s > prev[x - 1]
                    && s > pprev[x - 1]
                    && s > pprev[x]
                    && s > pprev[x + 1]
                    && s > curr[x - 1]
                    && s > curr[x]
                    && s > curr[x + 1]);
            if keep {
                let score = if nms {
                    s
                } else {
                    // SAFETY: x, y − 1 are corner positions found in bounds above.
                    unsafe { corner_score(data, (y - 1) * w + x, &off, t) as u8 }
                };
                out.push(Keypoint::new(x as f64, (y - 1) as f64, score as f32));
            }
        }
    }
    Ok(out)
}

/// Scans one row from `x0`: pre-test, full segment test and (with NMS) the score of every corner.
///
/// # Safety
/// `3 <= y < h − 3`, `data.len() == w * h`, `w >= 7`, `off` built for stride `w`.
#[allow(clippy::too_many_arguments)]
#[inline]
unsafe fn detect_row(
    data: &[u8],
    w: usize,
    y: usize,
    x0: usize,
    off: &[isize; 25],
    tab: &[u8; 511],
    t: i32,
    nms: bool,
    row_scores: &mut [u8],
    cur: &mut Vec<usize>,
) {
    let base = data.as_ptr();
    for x in x0..w - FAST_BORDER {
        let p = y * w + x;
        let c = base.add(p);
        let v = *c as usize;
        let tb = tab.as_ptr().add(255 - v);
        let at = |k: usize| *tb.offset(*c.offset(off[k]) as isize);
        let mut d = at(0) | at(8);
        if d == 0 {
            continue;
        }
        d &= at(4) | at(12);
        d &= at(2) | at(10);
        d &= at(6) | at(14);
        if d == 0 {
            continue;
        }
        d &= at(1) | at(9);
        d &= at(3) | at(11);
        d &= at(5) | at(13);
        d &= at(7) | at(15);
        if d == 0 {
            continue;
        }
        let vi = v as i32;
        let mut found = false;
        if d & 1 != 0 {
            let vt = vi - t;
            let mut count = 0;
            for &o in off.iter() {
                if (*c.offset(o) as i32) < vt {
                    count += 1;
                    if count > 8 {
                        found = true;
                        break;
                    }
                } else {
                    count = 0;
                }
            }
        }
        if !found && d & 2 != 0 {
            let vt = vi + t;
            let mut count = 0;
            for &o in off.iter() {
                if (*c.offset(o) as i32) > vt {
                    count += 1;
                    if count > 8 {
                        found = true;
                        break;
                    }
                } else {
                    count = 0;
                }
            }
        }
        if found {
            cur.push(x);
            if nms {
                *row_scores.get_unchecked_mut(x) = corner_score(data, p, off, t) as u8;
            }
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[path = "fast_sse2.rs"]
mod sse2;
