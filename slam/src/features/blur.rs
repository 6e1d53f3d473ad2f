//! Fast separable smoothing of 8-bit images (the pre-filter of BRIEF, thesis §4.1.3).
//!
//! Box or Gaussian kernel, applied as a vertical then a horizontal 1-D pass with integer
//! weights (the Gaussian is quantised to weights summing to 256 per pass; the box uses exact
//! unit weights) and one final rounding. Borders are reflected without repeating the edge pixel
//! (OpenCV's `BORDER_REFLECT_101`).

use crate::GrayImage;

/// The smoothing applied before the binary tests.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Smoothing {
    /// No smoothing.
    None,
    /// Box filter of side `2 radius + 1`.
    Box {
        /// Half-size.
        radius: usize,
    },
    /// Gaussian of standard deviation `sigma_px`, truncated at `radius`.
    Gaussian {
        /// Standard deviation in pixels.
        sigma_px: f64,
        /// Half-size.
        radius: usize,
    },
}

/// Reflect-101 index into `0..n`.
fn reflect(i: isize, n: usize) -> usize {
    let n = n as isize;
    if n == 1 {
        return 0;
    }
    let period = 2 * (n - 1);
    let mut m = i.rem_euclid(period);
    if m >= n {
        m = period - m;
    }
    m as usize
}

/// Integer 1-D weights and their sum.
fn weights(s: &Smoothing) -> Option<(Vec<u32>, u32)> {
    match *s {
        Smoothing::None => None,
        Smoothing::Box { radius } => Some((vec![1; 2 * radius + 1], 2 * radius as u32 + 1)),
        Smoothing::Gaussian { sigma_px, radius } => {
            let s2 = 2.0 * sigma_px.max(1e-3).powi(2);
            let f: Vec<f64> = (0..=2 * radius)
                .map(|i| {
                    let u = i as f64 - radius as f64;
                    (-u * u / s2).exp()
                })
                .collect();
            let total: f64 = f.iter().sum();
            let mut w: Vec<u32> = f
                .iter()
                .map(|v| (v / total * 256.0).round() as u32)
                .collect();
            let sum: u32 = w.iter().sum();
            // Put the rounding remainder on the centre tap so that the weights sum to 256.
            w[radius] = (w[radius] + 256).saturating_sub(sum);
            Some((w, 256))
        }
    }
}

/// Smooths an image; `Smoothing::None` (or radius 0) returns a copy.
pub fn smooth(img: &GrayImage, s: &Smoothing) -> GrayImage {
    let Some((k, ksum)) = weights(s) else {
        return img.clone();
    };
    let r = k.len() / 2;
    if r == 0 {
        return img.clone();
    }
    let (w, h) = (img.width(), img.height());
    let d = img.data();
    let inv = 1.0 / (ksum as f32 * ksum as f32);
    let mut out = vec![0u8; w * h];
    let mut acc = vec![0u32; w + 2 * r];
    for y in 0..h {
        // Vertical pass into the padded accumulator (centre part).
        let mid = &mut acc[r..r + w];
        mid.fill(0);
        for (j, &kw) in k.iter().enumerate() {
            let yy = reflect(y as isize + j as isize - r as isize, h);
            let row = &d[yy * w..(yy + 1) * w];
            for (a, &p) in mid.iter_mut().zip(row) {
                *a += kw * p as u32;
            }
        }
        for i in 0..r {
            acc[r - 1 - i] = acc[r + reflect(-(i as isize) - 1, w)];
            acc[r + w + i] = acc[r + reflect((w + i) as isize, w)];
        }
        // Horizontal pass.
        let o = &mut out[y * w..(y + 1) * w];
        for (x, ov) in o.iter_mut().enumerate() {
            let win = &acc[x..x + 2 * r + 1];
            let s: u32 = win.iter().zip(&k).map(|(a, b)| a * b).sum();
            *ov = (s as f32 * inv + 0.5) as u8;
        }
    }
    GrayImage::from_fn(w, h, |x, y| out[y * w + x])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reflect_101() {
        assert_eq!(reflect(-1, 5), 1);
        assert_eq!(reflect(-2, 5), 2);
        assert_eq!(reflect(5, 5), 3);
        assert_eq!(reflect(6, 5), 2);
        assert_eq!(reflect(3, 5), 3);
        assert_eq!(reflect(-7, 3), 1);
    }

    #[test]
    fn box_blur_matches_direct_average_and_keeps_constants() {
        let img = GrayImage::from_fn(23, 17, |x, y| ((x * 37 + y * 91) % 251) as u8);
        let r = 2usize;
        let b = smooth(&img, &Smoothing::Box { radius: r });
        for y in 0..17 {
            for x in 0..23 {
                let mut s = 0u32;
                for dy in -(r as isize)..=r as isize {
                    for dx in -(r as isize)..=r as isize {
                        let xx = reflect(x as isize + dx, 23);
                        let yy = reflect(y as isize + dy, 17);
                        s += img.get(xx, yy) as u32;
                    }
                }
                let want = (s as f64 / 25.0).round() as i32;
                assert!((b.get(x, y) as i32 - want).abs() <= 1, "({x},{y})");
            }
        }
        let flat = GrayImage::filled(9, 9, 77);
        let g = Smoothing::Gaussian {
            sigma_px: 2.0,
            radius: 3,
        };
        assert_eq!(smooth(&flat, &g), flat);
    }
}
