//! Unit tests of the feature front-end.

mod brief;
mod fast;
mod guided;
mod harris;
mod matching;
mod pipeline;
mod subpixel;

use crate::GrayImage;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Smooth random texture: bilinear value noise (cell 6 px) plus random filled discs.
pub(super) fn texture(w: usize, h: usize, seed: u64) -> GrayImage {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let cell = 6usize;
    let gw = w / cell + 2;
    let grid: Vec<f64> = (0..gw * (h / cell + 2))
        .map(|_| rng.random_range(-60.0..60.0))
        .collect();
    let mut buf: Vec<f64> = (0..w * h)
        .map(|i| {
            let (fx, fy) = ((i % w) as f64 / cell as f64, (i / w) as f64 / cell as f64);
            let (x0, y0) = (fx as usize, fy as usize);
            let (ax, ay) = (fx - x0 as f64, fy - y0 as f64);
            let g = |a: usize, b: usize| grid[b * gw + a];
            128.0
                + (g(x0, y0) * (1.0 - ax) + g(x0 + 1, y0) * ax) * (1.0 - ay)
                + (g(x0, y0 + 1) * (1.0 - ax) + g(x0 + 1, y0 + 1) * ax) * ay
        })
        .collect();
    for _ in 0..(w * h / 150) {
        let (cx, cy) = (
            rng.random_range(0.0..w as f64),
            rng.random_range(0.0..h as f64),
        );
        let (r, v) = (rng.random_range(2.0..9.0), rng.random_range(0.0..255.0));
        for (i, b) in buf.iter_mut().enumerate() {
            let (dx, dy) = ((i % w) as f64 - cx, (i / w) as f64 - cy);
            if dx * dx + dy * dy < r * r {
                *b = 0.4 * *b + 0.6 * v;
            }
        }
    }
    GrayImage::from_fn(w, h, |x, y| buf[y * w + x].clamp(0.0, 255.0).round() as u8)
}
