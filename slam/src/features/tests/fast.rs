use super::super::fast::{detect_fast, detect_fast_impl, fast_score, CIRCLE};
use super::super::spread::{detect_fast_spread, FastConfig};
use super::texture;
use crate::{GrayImage, SlamError};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Independent reference: 9 contiguous strict, score = largest b that still passes.
fn naive_is_corner(img: &GrayImage, x: usize, y: usize, t: i32) -> bool {
    let v = img.get(x, y) as i32;
    let c: Vec<i32> = CIRCLE
        .iter()
        .map(|&(dx, dy)| img.get((x as i32 + dx) as usize, (y as i32 + dy) as usize) as i32)
        .collect();
    (0..16)
        .any(|s| (0..9).all(|k| c[(s + k) % 16] > v + t) || (0..9).all(|k| c[(s + k) % 16] < v - t))
}

fn naive(img: &GrayImage, t: u8, nms: bool) -> Vec<(usize, usize, i32)> {
    let (w, h) = (img.width(), img.height());
    let mut score = vec![0i32; w * h];
    let mut corners = Vec::new();
    for y in 3..h - 3 {
        for x in 3..w - 3 {
            if naive_is_corner(img, x, y, t as i32) {
                let mut b = t as i32;
                while b < 255 && naive_is_corner(img, x, y, b + 1) {
                    b += 1;
                }
                score[y * w + x] = b;
                corners.push((x, y, b));
            }
        }
    }
    corners
        .into_iter()
        .filter(|&(x, y, s)| {
            !nms || (-1i32..=1).all(|dy| {
                (-1i32..=1).all(|dx| {
                    (dx == 0 && dy == 0)
                        || s > score[(y as i32 + dy) as usize * w + (x as i32 + dx) as usize]
                })
            })
        })
        .collect()
}

fn as_tuples(img: &GrayImage, t: u8, nms: bool) -> Vec<(usize, usize, i32)> {
    detect_fast(img, t, nms)
        .unwrap()
        .iter()
        .map(|k| (k.x as usize, k.y as usize, k.score as i32))
        .collect()
}

#[test]
fn constructed_corners_exact_set_and_scores() {
    // Background 50. Isolated bright pixels 200 at (10, 10) and (30, 12): every circle pixel is
    // darker by 150, so score = 150 − 1 = 149. Isolated dark pixel 0 at (50, 20): score 49.
    // A 200-square x 20..=29, y 30..=39 whose top-left pixel is 255: its 11 outside circle
    // pixels are darker by 205 -> score 204, strictly above its neighbours (149), so it survives
    // NMS; the other three square corners are 2×2 plateaus of equal score 149, so strict NMS
    // removes them (as OpenCV does).
    let mut img = GrayImage::filled(64, 48, 50);
    img.set(10, 10, 200);
    img.set(30, 12, 200);
    img.set(50, 20, 0);
    for y in 30..40 {
        for x in 20..30 {
            img.set(x, y, 200);
        }
    }
    img.set(20, 30, 255);
    let got = as_tuples(&img, 20, true);
    assert_eq!(
        got,
        vec![(10, 10, 149), (30, 12, 149), (50, 20, 49), (20, 30, 204)]
    );
    assert_eq!(fast_score(&img, 10, 10, 20), Some(149));
    assert_eq!(fast_score(&img, 11, 10, 20), None);
    // Above the contrast of the dark pixel it disappears; the score is threshold-independent.
    let got = as_tuples(&img, 50, true);
    assert_eq!(got, vec![(10, 10, 149), (30, 12, 149), (20, 30, 204)]);
    assert!(as_tuples(&img, 20, false).len() > got.len());
}

#[test]
fn nms_removes_the_weaker_neighbour() {
    let mut img = GrayImage::filled(30, 30, 50);
    img.set(10, 15, 200); // score 149
    img.set(11, 15, 180); // score 129, adjacent
    assert_eq!(
        as_tuples(&img, 10, false),
        vec![(10, 15, 149), (11, 15, 129)]
    );
    assert_eq!(as_tuples(&img, 10, true), vec![(10, 15, 149)]);
}

#[test]
fn flat_image_has_no_corners_and_small_image_errors() {
    assert!(detect_fast(&GrayImage::filled(40, 30, 90), 0, true)
        .unwrap()
        .is_empty());
    let e = detect_fast(&GrayImage::filled(6, 30, 9), 10, true);
    assert!(matches!(e, Err(SlamError::ImageTooSmall { min: 7, .. })));
    // 7×7 is the smallest valid image: only the centre can be a corner.
    let mut img = GrayImage::filled(7, 7, 10);
    img.set(3, 3, 100);
    assert_eq!(as_tuples(&img, 10, true), vec![(3, 3, 89)]);
}

#[test]
fn matches_brute_force_reference_on_random_images() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for trial in 0..6 {
        let (w, h) = (40 + trial * 7, 33 + trial * 3);
        let img = if trial % 2 == 0 {
            // Full range, including 0 and 255, to exercise the saturated bounds.
            GrayImage::from_fn(w, h, |_, _| match rng.random_range(0..10u32) {
                0 => 0,
                1 => 255,
                _ => rng.random_range(0..=255u32) as u8,
            })
        } else {
            // Blocky image: plateaus exercise the strict comparisons and NMS ties.
            let levels: Vec<u8> = (0..100)
                .map(|_| rng.random_range(0..=4u32) as u8 * 60)
                .collect();
            GrayImage::from_fn(w, h, |x, y| levels[(x / 3 + 10 * (y / 4)) % 100])
        };
        for t in [0u8, 5, 25, 80, 250] {
            for nms in [false, true] {
                let want = naive(&img, t, nms);
                assert_eq!(as_tuples(&img, t, nms), want, "trial {trial} t {t}");
                let scalar: Vec<_> = detect_fast_impl(&img, t, nms, false)
                    .unwrap()
                    .iter()
                    .map(|k| (k.x as usize, k.y as usize, k.score as i32))
                    .collect();
                assert_eq!(scalar, want, "scalar trial {trial} t {t}");
            }
        }
    }
    // SIMD and scalar scores agree on every corner (and on arbitrary pixels they both equal
    // max(t, best arc) − 1, which is what the scalar code computes).
    let noise = GrayImage::from_fn(60, 50, |_, _| rng.random_range(0..=255u32) as u8);
    let off: Vec<isize> = (0..25)
        .map(|k| CIRCLE[k % 16].0 as isize + CIRCLE[k % 16].1 as isize * 60)
        .collect();
    let off: [isize; 25] = off.try_into().unwrap();
    for y in 3..47 {
        for x in 3..57 {
            for t in [0i32, 7, 40] {
                // SAFETY: (x, y) is 3 pixels inside the 60×50 image.
                let (a, b) = unsafe {
                    (
                        super::super::fast::corner_score_scalar(noise.data(), y * 60 + x, &off, t),
                        super::super::fast::corner_score_any(noise.data(), y * 60 + x, &off, t),
                    )
                };
                assert_eq!(a, b, "({x}, {y}) t {t}");
            }
        }
    }
    let tex = texture(120, 90, 5);
    assert_eq!(as_tuples(&tex, 10, true), naive(&tex, 10, true));
}

#[test]
fn spreading_caps_and_buckets() {
    let img = texture(320, 240, 9);
    let all = detect_fast(&img, 10, true).unwrap();
    assert!(all.len() > 400, "{}", all.len());
    let cfg = FastConfig {
        threshold: 10,
        nms: true,
        max_keypoints: Some(200),
        grid: None,
    };
    let top = detect_fast_spread(&img, &cfg).unwrap();
    assert_eq!(top.len(), 200);
    let min_kept = top.iter().map(|k| k.response).fold(f32::MAX, f32::min);
    let mut resp: Vec<f32> = detect_fast_spread(
        &img,
        &FastConfig {
            max_keypoints: None,
            ..cfg
        },
    )
    .unwrap()
    .iter()
    .map(|k| k.response)
    .collect();
    resp.sort_by(|a, b| b.total_cmp(a));
    assert_eq!(min_kept, resp[199]);
    // Row-major order is preserved.
    assert!(top.windows(2).all(|p| (p[0].y, p[0].x) < (p[1].y, p[1].x)));
    let grid = FastConfig {
        grid: Some((4, 3)),
        ..cfg
    };
    let g = detect_fast_spread(&img, &grid).unwrap();
    assert_eq!(g.len(), 200);
    let mut per_cell = [0usize; 12];
    for k in &g {
        per_cell[(k.y as usize * 3 / 240) * 4 + k.x as usize * 4 / 320] += 1;
    }
    // Cap per cell = floor(200 / 12) = 16; the remaining budget goes to the best leftovers, so
    // every cell keeps at least min(available, 16).
    let mut avail = [0usize; 12];
    for k in &all {
        avail[(k.y as usize * 3 / 240) * 4 + k.x as usize * 4 / 320] += 1;
    }
    for c in 0..12 {
        assert!(per_cell[c] >= avail[c].min(16), "{per_cell:?} {avail:?}");
    }
    // The sparse cell gives all it has.
    let sparse = (0..12).min_by_key(|&c| avail[c]).unwrap();
    if avail[sparse] < 16 {
        assert_eq!(per_cell[sparse], avail[sparse]);
    }
    assert!(detect_fast_spread(
        &img,
        &FastConfig {
            grid: Some((0, 3)),
            ..cfg
        }
    )
    .is_err());
}
