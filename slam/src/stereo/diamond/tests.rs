//! Diamond matcher tests on an exact rectified pair (a textured board at disparity 23 in front of
//! a background at 9, whole-pixel shifts): true disparities, agreement with the exhaustive
//! search, and the left–right check's early exit against the full search.

use super::probe::Probe;
use super::table::Searcher;
use super::Window;
use crate::image::GrayImage;
use crate::stereo::candidate::PixelCost;
use crate::stereo::disparity::BlockMatchConfig;
use crate::stereo::{match_blocks, Cost, Search};
use rand::{RngExt, SeedableRng};

const W: usize = 256;
const H: usize = 160;
/// Board (in front) and background disparities, pixels.
const D_BOARD: i32 = 23;
const D_BACK: i32 = 9;
/// Board columns and rows in the left image.
const BOARD: (usize, usize, usize, usize) = (110, 200, 40, 120);

/// Random texture smoothed by a 3×3 box (a realistic, fully textured surface).
fn texture(w: usize, h: usize, seed: u64) -> Vec<u8> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let raw: Vec<u32> = (0..w * h).map(|_| rng.random_range(0..256u32)).collect();
    let mut out = vec![0u8; w * h];
    for y in 0..h {
        for x in 0..w {
            let (mut s, mut n) = (0, 0);
            for yy in y.saturating_sub(1)..(y + 2).min(h) {
                for xx in x.saturating_sub(1)..(x + 2).min(w) {
                    s += raw[yy * w + xx];
                    n += 1;
                }
            }
            out[y * w + x] = (s / n) as u8;
        }
    }
    out
}

fn on_board(x: usize, y: usize) -> bool {
    (BOARD.0..BOARD.1).contains(&x) && (BOARD.2..BOARD.3).contains(&y)
}

/// An exact rectified pair: a board at disparity `D_BOARD` in front of a background at
/// `D_BACK`, both shifted by whole pixels (right pixel x − d shows left pixel x), so the
/// true disparity of every visible left pixel is known exactly. Also returns the truth.
fn pair() -> (GrayImage, GrayImage, Vec<i32>) {
    let pad = 64;
    let back = texture(W + pad, H, 1);
    let board = texture(W + pad, H, 2);
    let left = GrayImage::from_fn(W, H, |x, y| {
        if on_board(x, y) {
            board[y * (W + pad) + x]
        } else {
            back[y * (W + pad) + x]
        }
    });
    let right = GrayImage::from_fn(W, H, |xr, y| {
        let xb = xr + D_BOARD as usize;
        if on_board(xb, y) {
            board[y * (W + pad) + xb]
        } else {
            back[y * (W + pad) + xr + D_BACK as usize]
        }
    });
    let truth = (0..W * H)
        .map(|i| {
            if on_board(i % W, i / W) {
                D_BOARD
            } else {
                D_BACK
            }
        })
        .collect();
    (left, right, truth)
}

/// Pixels whose whole block sees one surface, not occluded in the right image, and whose
/// disparity range fits the image: there the exact truth must be recovered.
fn clean(x: usize, y: usize, r: usize, d_max: i32) -> bool {
    if x < r + d_max as usize || x + r >= W || y < r || y + r >= H {
        return false;
    }
    let board = on_board(x, y);
    let uniform = (y - r..=y + r).all(|yy| (x - r..=x + r).all(|xx| on_board(xx, yy) == board));
    // Background blocks whose right match lies (partly) behind the board are occluded.
    let occluded = !board
        && (y - r..=y + r).any(|yy| {
            (x - r..=x + r).any(|xx| on_board(xx - D_BACK as usize + D_BOARD as usize, yy))
        });
    uniform && !occluded
}

fn cfg(cost: Cost, search: Search, subpixel: bool) -> BlockMatchConfig {
    BlockMatchConfig {
        block: 9,
        min_disp: 0,
        max_disp: 32,
        cost,
        search,
        subpixel,
        ..BlockMatchConfig::default()
    }
}

/// Exact integer shifts: both searches recover the true integer disparity on ≥ 99 % of the
/// clean pixels (SAD, MAD, MSE); with sub-pixel refinement the error is stated and bounded.
#[test]
fn exact_pair_gives_true_disparity() {
    let (l, r, truth) = pair();
    for cost in [Cost::Sad, Cost::Mad, Cost::Mse] {
        for search in [Search::Exhaustive, Search::Diamond { max_dy: 0 }] {
            let c = cfg(cost, search, false);
            let d = match_blocks(&l, &r, &c).unwrap();
            let (mut n, mut hit, mut wrong) = (0usize, 0usize, 0usize);
            for y in 0..H {
                for x in 0..W {
                    if clean(x, y, 4, 32) {
                        n += 1;
                        match d.get(x, y) {
                            Some(v) if v == truth[y * W + x] as f32 => hit += 1,
                            Some(_) => wrong += 1,
                            None => {}
                        }
                    }
                }
            }
            println!(
                "{cost:?} {search:?}: {hit} right, {wrong} wrong, {} invalid of {n}",
                n - hit - wrong
            );
            let rate = hit as f64 / n as f64;
            assert!(n > 20_000, "{n} clean pixels");
            assert!(rate >= 0.99, "{cost:?} {search:?}: {rate} of {n}");
            // Sub-pixel: the parabola vertex of an exact integer shift lies near it.
            let d = match_blocks(&l, &r, &cfg(cost, search, true)).unwrap();
            let mut err: Vec<f32> = (0..W * H)
                .filter(|&i| clean(i % W, i / W, 4, 32) && d.valid[i])
                .map(|i| (d.values[i] - truth[i] as f32).abs())
                .collect();
            err.sort_by(f32::total_cmp);
            let (med, p95) = (err[err.len() / 2], err[err.len() * 95 / 100]);
            println!(
                "{cost:?} {search:?}: integer = truth on {:.2} % of {n}; sub-pixel |err| median {med:.3}, p95 {p95:.3} px",
                100.0 * rate
            );
            assert!(
                med <= 0.15 && p95 <= 0.35,
                "{cost:?} {search:?}: {med} {p95}"
            );
        }
    }
}

/// The diamond returns the exhaustive integer disparity on ≥ 98 % of the pixels valid in
/// both, keeps ≥ 95 % of the exhaustive valid pixels and costs far fewer candidates.
#[test]
fn diamond_agrees_with_exhaustive_on_an_occluding_board() {
    let (l, r, _) = pair();
    for cost in [Cost::Sad, Cost::Mad, Cost::Mse] {
        let ex = match_blocks(&l, &r, &cfg(cost, Search::Exhaustive, true)).unwrap();
        let di = match_blocks(&l, &r, &cfg(cost, Search::Diamond { max_dy: 0 }, true)).unwrap();
        let (mut both, mut same) = (0usize, 0usize);
        for i in 0..W * H {
            if ex.valid[i] && di.valid[i] {
                both += 1;
                same += (ex.values[i].round() == di.values[i].round()) as usize;
            }
        }
        let rate = same as f64 / both as f64;
        println!(
            "{cost:?}: agreement {:.2} % of {both}; valid {} vs {}; candidates {} vs {}",
            100.0 * rate,
            di.valid_count(),
            ex.valid_count(),
            di.evaluations,
            ex.evaluations
        );
        assert!(rate >= 0.98, "{cost:?}: {rate}");
        assert!(di.valid_count() as f64 >= 0.95 * ex.valid_count() as f64);
        assert!(di.evaluations * 5 < ex.evaluations);
    }
}

/// The LR check's early exit: when the search from `starts` keeps `d` as the LDSP centre,
/// the full search ends within ±1 of `d`; otherwise resuming gives the full search's result.
#[test]
fn early_exit_matches_the_full_search() {
    let (l, r, _) = pair();
    let (ld, rd) = (l.data(), r.data());
    let (nd, rad, y) = (32usize, 4usize, 60usize);
    let win = Window {
        d_lo: 0,
        d_hi: nd as i32,
        dy_max: 0,
    };
    let at = |x: usize| {
        move |_: (i32, i32)| PixelCost::<false> {
            ld,
            rd,
            w: W,
            r: rad,
            x,
            y,
            right_ref: false,
        }
    };
    let (mut exits, mut resumed) = (0, 0);
    for x in 40..W - rad {
        for d0 in [3, 9, 10, 17, 23, 25] {
            let mut a = Searcher::new(W, nd, 0, 0);
            let mut b = Searcher::new(W, nd, 0, 0);
            let full = b.run(win, &[(d0, 0)], y as u32 + 1, at(x));
            let probe = Probe::<false, false>::new(&at(x)((0, 0)));
            match a.converges_on(win, &[(d0, 0)], y as u32 + 1, d0, &probe) {
                Ok(()) => {
                    exits += 1;
                    assert!((full.d - d0).abs() <= 1, "x {x} d0 {d0}: {}", full.d);
                }
                Err(start) => {
                    resumed += 1;
                    assert_eq!(
                        a.resume::<false, false, false>(win, start, y as u32 + 1, &probe)
                            .d,
                        full.d
                    );
                }
            }
        }
    }
    assert!(exits > 100 && resumed > 100, "{exits} {resumed}");
}
