//! The diamond matcher's raster driver and left–right check (see [`super`]): the left-reference
//! searches, and the right-reference searches that check them, either sharing one cost table
//! row by row (`max_dy = 0`) or as a full right pass first (`max_dy = 1`).

use super::super::candidate::PixelCost;
use super::super::checks::{accepted, refine, Minimum, Texture};
use super::super::disparity::{BlockMatchConfig, Disparity, Geometry};
use super::probe::Probe;
use super::rows::{Pass, Predictors, NONE};
use super::table::Searcher;
use super::Window;
use crate::image::GrayImage;

/// Diamond-search block matching (see the module docs); fills `out`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn match_diamond<const SQ: bool>(
    left: &GrayImage,
    right: &GrayImage,
    cfg: &BlockMatchConfig,
    g: &Geometry,
    tex: &Texture,
    max_dy: i32,
    out: &mut Disparity,
) {
    let nd = (g.dmax - g.dmin) as usize;
    let (r, w) = (g.r, g.w);
    let (ld, rd) = (left.data(), right.data());
    let mut s = Searcher::new(w, nd, g.dmin, max_dy);
    // The blocks of reference pixel (x, y) of the left (right_ref = false) or right image.
    let pixel = move |x: usize, y: usize, right_ref: bool| PixelCost::<SQ> {
        ld,
        rd,
        w,
        r,
        x,
        y,
        right_ref,
    };
    // Left reference: left block (x, y) against right block (x − d, y + dy).
    let band = Window {
        d_lo: g.dmin,
        d_hi: g.dmax,
        dy_max: max_dy,
    };
    let left_pass = Pass {
        span: (g.x_lo, g.x_hi),
        tex,
        r,
        window: |_| band,
        at: move |x, y| pixel(x, y, false),
    };
    // Right reference: every right pixel a left match can land on; window keeps the left block
    // (xr + d, yr − dy) inside the image.
    let right_span = (
        (g.x_lo as i64 - g.dmax as i64 + 1).max(r as i64) as usize,
        (g.x_hi as i64 - g.dmin as i64).min((w - r) as i64) as usize,
    );
    let right_window = |xr: usize| Window {
        d_lo: g.dmin.max(r as i32 - xr as i32),
        d_hi: g.dmax.min((w - r) as i32 - xr as i32),
        dy_max: max_dy,
    };
    let tex_r = cfg
        .lr_check
        .then(|| Texture::new(right, cfg.block, cfg.min_texture));
    let write = |out: &mut Disparity, x: usize, y: usize, f: &Minimum, value: f32| {
        let i = y * w + x;
        out.values[i] = value;
        out.valid[i] = true;
        out.cost[i] = cfg.cost.normalize(f.cost, cfg.block);
        out.dy[i] = f.dy as i8;
    };
    let mut lp = Predictors::new(w);
    let mut rp = Predictors::new(w);
    match &tex_r {
        Some(tex_r) if max_dy == 0 => {
            // Shared table, row by row: left searches, right searches, LR check.
            let mut left_row: Vec<(usize, Minimum, f32)> = Vec::with_capacity(w);
            let mut exact = vec![false; w];
            for y in g.y_lo..g.y_hi {
                left_row.clear();
                left_pass.search_row(&mut s, &mut lp, y, |x, f| {
                    let Some(v) = refine(cfg, f) else {
                        return false;
                    };
                    left_row.push((x, *f, v));
                    true
                });
                rp.next_row();
                let stamp = y as u32 + 1;
                // `exact[xr]`: whether `rp.cur[xr]` is the right search's result, or only the
                // centre its LDSP converged on (the result is then within ±1 of it).
                exact.fill(false);
                let mut last_r = NONE;
                for &(x, ref f, v) in &left_row {
                    let xr = (x as i64 - f.d as i64) as usize;
                    let known = rp.cur[xr].0;
                    let consistent = if known != NONE.0 && exact[xr] {
                        (known - f.d).abs() <= 1
                    } else if known != NONE.0 && known == f.d {
                        true
                    } else {
                        // Search xr from the left match and from the right matches above it.
                        if !tex_r.ok(xr, y, r) {
                            continue;
                        }
                        let win = right_window(xr);
                        let (mut starts, mut n) = ([NONE; 4], 0);
                        for p in [(f.d, 0), rp.prev[xr], rp.prev[xr + 1], last_r] {
                            if p != NONE && win.contains(p) && !starts[..n].contains(&p) {
                                starts[n] = p;
                                n += 1;
                            }
                        }
                        // Right pixel xr at disparity d = left pixel xr + d at d: same table
                        // column (the probe's).
                        let probe = Probe::<SQ, true>::new(&pixel(xr, y, true));
                        match s.converges_on(win, &starts[..n], stamp, f.d, &probe) {
                            Ok(()) => {
                                rp.cur[xr] = (f.d, 0);
                                last_r = rp.cur[xr];
                                true
                            }
                            Err(start) => {
                                let d_rl = s.resume::<SQ, true, false>(win, start, stamp, &probe).d;
                                rp.cur[xr] = (d_rl, 0);
                                last_r = rp.cur[xr];
                                exact[xr] = true;
                                (d_rl - f.d).abs() <= 1
                            }
                        }
                    };
                    if consistent {
                        write(out, x, y, f, v);
                    }
                }
            }
        }
        _ => {
            // Separate passes: right reference over the whole image first (own table), then the
            // left reference checking each match against it.
            let mut right_raw: Vec<Option<i32>> = Vec::new();
            if let Some(tex_r) = &tex_r {
                right_raw = vec![None; w * left.height()];
                let right_pass = Pass {
                    span: right_span,
                    tex: tex_r,
                    r,
                    window: right_window,
                    at: move |xr, yr| pixel(xr, yr, true),
                };
                for yr in g.y_lo..g.y_hi {
                    right_pass.search_row(&mut s, &mut rp, yr, |xr, f| {
                        right_raw[yr * w + xr] = Some(f.d);
                        accepted(cfg, f)
                    });
                }
                s.reset();
            }
            for y in g.y_lo..g.y_hi {
                left_pass.search_row(&mut s, &mut lp, y, |x, f| {
                    let Some(v) = refine(cfg, f) else {
                        return false;
                    };
                    if cfg.lr_check {
                        let xr = (x as i64 - f.d as i64) as usize;
                        let yr = (y as i64 + f.dy as i64) as usize;
                        if !matches!(right_raw[yr * w + xr], Some(d_rl) if (d_rl - f.d).abs() <= 1)
                        {
                            return false;
                        }
                    }
                    write(out, x, y, f, v);
                    true
                });
            }
        }
    }
    out.evaluations = s.evaluations;
    out.shifted = s.shifted;
}
