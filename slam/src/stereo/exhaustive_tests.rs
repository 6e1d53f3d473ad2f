//! Equality of the vectorisable kernels of [`super`] with the scalar scans they replaced.

use super::*;
use crate::stereo::checks::second_best;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The scan `argmin` replaced: first strictly smaller cost wins.
fn argmin_scan(costs: &[u32]) -> (usize, u32) {
    let mut best = (0, u32::MAX);
    for (k, &c) in costs.iter().enumerate() {
        if c < best.1 {
            best = (k, c);
        }
    }
    best
}

/// The filter `second_best` replaced.
fn second_best_scan(costs: &[u32], best: usize) -> u32 {
    costs
        .iter()
        .enumerate()
        .filter(|(k, _)| k.abs_diff(best) >= 2)
        .map(|(_, &c)| c)
        .min()
        .unwrap_or(u32::MAX)
}

/// Random costs in [0, hi) (small `hi`: many ties).
fn costs(rng: &mut ChaCha8Rng, n: usize, hi: u32) -> Vec<u32> {
    (0..n).map(|_| rng.random_range(0..hi)).collect()
}

#[test]
fn argmin_and_second_best_equal_the_scans() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for n in 1..80 {
        for hi in [2, 5, 1000, 20655] {
            let c = costs(&mut rng, n, hi);
            assert_eq!(argmin(&c), argmin_scan(&c), "{c:?}");
            for best in 0..n + 3 {
                assert_eq!(
                    second_best(&c, best),
                    second_best_scan(&c, best),
                    "{c:?} {best}"
                );
            }
        }
    }
}

#[test]
fn packed_right_minima_equal_the_pairwise_scan() {
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    for (nd, dmin, hi) in [
        (64, 0, 20655),
        (64, 0, 4),
        (16, 5, 3),
        (1, 3, 9),
        (37, -4, 100),
    ] {
        let (w, x_lo) = (200usize, 70usize);
        let dmax = dmin + nd as i32;
        let g = Geometry {
            w,
            r: 4,
            x_lo,
            x_hi: w - 10,
            y_lo: 4,
            y_hi: 10,
            dmin,
            dmax,
        };
        let ncols = g.x_hi - g.x_lo;
        let rowcost = costs(&mut rng, ncols * nd, hi);
        let bits = packed_key_bits(nd, 9, false);
        assert!(bits.is_some());
        let (mut keys, mut packed, mut pairs) = (vec![0; w], vec![0; w], vec![0; w]);
        right_minima(&rowcost, nd, &g, bits, &mut keys, &mut packed);
        right_minima(&rowcost, nd, &g, None, &mut keys, &mut pairs);
        // Every right pixel some evaluable left pixel reaches (x − d for x in range).
        let reached = (x_lo as i32 - dmax + 1) as usize..(g.x_hi as i32 - dmin) as usize;
        assert_eq!(
            packed[reached.clone()],
            pairs[reached],
            "nd {nd} dmin {dmin}"
        );
    }
}

#[test]
fn packed_keys_are_refused_when_costs_could_overflow() {
    assert_eq!(packed_key_bits(64, 9, false), Some(6));
    assert_eq!(packed_key_bits(64, 9, true), Some(6));
    assert_eq!(packed_key_bits(1, 9, true), Some(0));
    // 255² · 255² needs 32 bits alone.
    assert_eq!(packed_key_bits(64, 255, true), None);
    assert_eq!(packed_key_bits(64, 255, false), Some(6));
}

/// A random-texture pair: the right image is the left one shifted by 12 px (left half) and
/// 30 px (right half), plus noise, so that minima, ties, occlusions and LR failures all occur.
fn pair(rng: &mut ChaCha8Rng) -> (GrayImage, GrayImage) {
    let (w, h) = (160, 48);
    let tex: Vec<u8> = (0..(w + 80) * h)
        .map(|_| rng.random_range(0..=255))
        .collect();
    let left = GrayImage::from_fn(w, h, |x, y| tex[y * (w + 80) + x + 40]);
    let right = GrayImage::from_fn(w, h, |x, y| {
        let d = if x < w / 2 { 12 } else { 30 };
        let v = tex[y * (w + 80) + x + 40 + d] as i32 + rng.random_range(-3..=3);
        v.clamp(0, 255) as u8
    });
    (left, right)
}

#[test]
fn dispatched_search_equals_the_baseline_compilation() {
    use crate::stereo::block_match::validate;
    use crate::stereo::{BlockMatchConfig, Cost};
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for _ in 0..3 {
        let (l, r) = pair(&mut rng);
        for cost in [Cost::Sad, Cost::Mse] {
            for lr_check in [true, false] {
                let cfg = BlockMatchConfig {
                    cost,
                    lr_check,
                    max_disp: 48,
                    block: 7,
                    ..BlockMatchConfig::default()
                };
                let g = validate(&l, &r, &cfg).expect("valid pair");
                let tex = Texture::new(&l, cfg.block, cfg.min_texture);
                let (mut a, mut b) = (Disparity::empty(160, 48), Disparity::empty(160, 48));
                if cost.squared() {
                    exhaustive::<true>(&l, &r, &cfg, &g, &tex, &mut a);
                    exhaustive_body::<true>(&l, &r, &cfg, &g, &tex, &mut b);
                } else {
                    exhaustive::<false>(&l, &r, &cfg, &g, &tex, &mut a);
                    exhaustive_body::<false>(&l, &r, &cfg, &g, &tex, &mut b);
                }
                assert!(a.valid_count() > 1000, "{}", a.valid_count());
                assert_eq!(a, b, "{cost:?} lr {lr_check}");
            }
        }
    }
}

#[test]
fn u16_lanes_equal_u32_lanes() {
    use crate::stereo::block_match::validate;
    use crate::stereo::BlockMatchConfig;
    let mut rng = ChaCha8Rng::seed_from_u64(10);
    assert!(super::fits_u16(15, false) && !super::fits_u16(17, false) && !super::fits_u16(3, true));
    for block in [3, 9, 15] {
        let (l, r) = pair(&mut rng);
        for lr_check in [true, false] {
            let cfg = BlockMatchConfig {
                lr_check,
                max_disp: 40,
                block,
                ..BlockMatchConfig::default()
            };
            let g = validate(&l, &r, &cfg).expect("valid pair");
            let tex = Texture::new(&l, cfg.block, cfg.min_texture);
            let (mut a, mut b) = (Disparity::empty(160, 48), Disparity::empty(160, 48));
            exhaustive_lanes::<false, u16>(&l, &r, &cfg, &g, &tex, &mut a);
            exhaustive_lanes::<false, u32>(&l, &r, &cfg, &g, &tex, &mut b);
            assert!(a.valid_count() > 500, "{}", a.valid_count());
            assert_eq!(a, b, "block {block} lr {lr_check}");
        }
    }
}
